//! `stingerctl certs`: a fleet CA, a certificate, a password and a Zenoh configuration per
//! subject, written to one directory:
//!
//! ```text
//! DIR/ca.pem  ca.key            the fleet CA (keep ca.key off the robots)
//! DIR/passwords.txt             usrpwd dictionary, for the nodes that listen
//! DIR/{cn}/cert.pem key.pem     one per subject (cn: stinger-s1, observer-viewer, ...)
//! DIR/{cn}/zenoh.json5          its --zenoh-config
//! DIR/request.json              what they were made for (subjects, endpoints), for --reuse
//! ```

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use rand::distributions::{Alphanumeric, DistString};

use super::acl::access_control;
use super::configs::{zenoh_config, Files, Topology};
use super::pki::Authority;
use super::{Role, Subject};

/// `stingerctl certs`: make the fleet's certificates and Zenoh configurations (secure mode,
/// docs/security.md).
#[derive(clap::Args, Debug, Clone)]
pub struct CertsArgs {
    /// The directory to write (created; refused if it holds a CA already, unless --force).
    /// It holds the fleet CA's private key (`ca.key`) unless `--discard-ca-key`: keep it off
    /// the robots and out of any repository (the default is under the ignored `out/`).
    #[arg(long, default_value = "out/certs")]
    pub out: PathBuf,
    /// The fleet namespace the access-control policy covers.
    #[arg(long, default_value = stinger_proto::keys::DEFAULT_NAMESPACE)]
    pub namespace: String,
    /// A Stinger robot id (repeatable): may publish and answer under {ns}/stinger/{id} only.
    #[arg(long = "stinger", value_name = "ID")]
    pub stingers: Vec<String>,
    /// Also Stingers s1 to sN: the ids `stinger-agent --id-from-container s` gives the
    /// replicas of a compose service.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=500))]
    pub stinger_count: Option<u32>,
    /// A deployment robot id (repeatable): its own keys, a Stinger's cmd/holder/{id}, the sim keys.
    #[arg(long = "deployer", value_name = "ID")]
    pub deployers: Vec<String>,
    /// A support robot id (repeatable): its own keys, a Stinger's cmd/resupply, sim refill.
    #[arg(long = "support", value_name = "ID")]
    pub supports: Vec<String>,
    /// An observer's name (repeatable): reads status, telemetry, events, config, workspace.
    #[arg(long = "observer", value_name = "NAME")]
    pub observers: Vec<String>,
    /// A mission operator's or tool's name (repeatable): reads, and commands every robot.
    #[arg(long = "mission", value_name = "NAME")]
    pub missions: Vec<String>,
    /// A router's name: the router is the hub (everyone connects to it, robots too).
    #[arg(long, value_name = "NAME")]
    pub router: Option<String>,
    /// What the listening nodes listen on (robots, or the router).
    #[arg(long, default_value = "quic/127.0.0.1:7447")]
    pub listen: String,
    /// What the other nodes connect to.
    #[arg(long, default_value = "quic/127.0.0.1:7447")]
    pub connect: String,
    /// A host name or address the certificates are valid for (repeatable; localhost,
    /// 127.0.0.1 and ::1 always are). Connecting checks it against the endpoint's host.
    #[arg(long = "san", value_name = "HOST")]
    pub sans: Vec<String>,
    /// Days the certificates are valid.
    #[arg(long, default_value_t = 365)]
    pub days: u32,
    /// Overwrite a directory that holds a CA already.
    #[arg(long, conflicts_with = "reuse")]
    pub force: bool,
    /// Write no ca.key: nothing can sign a new subject later (a fleet whose every machine
    /// mounts the directory, as the compose fleet's volume; other subjects need a new CA).
    #[arg(long)]
    pub discard_ca_key: bool,
    /// Keep a directory that holds certificates made for the same subjects, endpoints and
    /// hosts (a fleet started again); refused if they were made for others.
    #[arg(long)]
    pub reuse: bool,
}

impl CertsArgs {
    /// The subjects, checked (valid names, no duplicates, at least one robot).
    pub fn subjects(&self) -> anyhow::Result<Vec<Subject>> {
        let mut subjects = Vec::new();
        let mut stingers = self.stingers.clone();
        stingers.extend((1..=self.stinger_count.unwrap_or(0)).map(|k| format!("s{k}")));
        for (role, names) in [
            (Role::Stinger, &stingers),
            (Role::Deployer, &self.deployers),
            (Role::Support, &self.supports),
            (Role::Observer, &self.observers),
            (Role::Mission, &self.missions),
        ] {
            for name in names {
                subjects.push(
                    Subject::new(role, name)
                        .with_context(|| format!("--{} {name:?}", role.name()))?,
                );
            }
        }
        if let Some(name) = &self.router {
            subjects.push(Subject::new(Role::Router, name).context("--router")?);
        }
        let mut names: Vec<String> = subjects.iter().map(Subject::common_name).collect();
        names.sort();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            anyhow::bail!("subject {} is given twice", w[0]);
        }
        if !subjects.iter().any(|s| s.role.is_robot()) {
            anyhow::bail!("no robot: give at least one --stinger, --deployer or --support");
        }
        Ok(subjects)
    }
}

/// What `certs` wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The directory.
    pub dir: PathBuf,
    /// Each subject's common name and its configuration file.
    pub configs: Vec<(String, PathBuf)>,
}

fn write_private(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o600))?;
    }
    Ok(())
}

/// What a directory's certificates were made for: its subjects, endpoints, hosts and lifetime.
/// Two runs asking the same can share the certificates (`--reuse`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Request {
    namespace: String,
    subjects: Vec<String>,
    listen: String,
    connect: String,
    hosts: Vec<String>,
    days: u32,
}

impl Request {
    /// What differs from `other` (asked), field by field, in words.
    fn differences(&self, other: &Request) -> String {
        let fields = |r: &Request| match serde_json::to_value(r) {
            Ok(serde_json::Value::Object(m)) => m,
            _ => serde_json::Map::new(),
        };
        let asked = fields(other);
        fields(self)
            .into_iter()
            .filter(|(k, v)| asked.get(k) != Some(v))
            .map(|(k, v)| {
                let was = asked.get(&k).map(ToString::to_string).unwrap_or_default();
                format!("{k} {v} (asked {was})")
            })
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// The configurations a directory made for `request` holds, when `--reuse` may keep it.
fn reused(dir: &Path, request: &Request) -> anyhow::Result<Written> {
    let path = dir.join("request.json");
    let made: Request = std::fs::read_to_string(&path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .ok_or_else(|| {
            anyhow::anyhow!(
                "{} holds a CA but no readable request.json (made by an older stingerctl): \
                 remove the directory, or --force to replace it",
                dir.display()
            )
        })?;
    if &made != request {
        anyhow::bail!(
            "{} holds certificates made for other subjects or endpoints: {}. Remove the \
             directory (in the compose fleet: `down -v`), or --force to replace them",
            dir.display(),
            made.differences(request)
        );
    }
    let mut configs = Vec::new();
    for cn in &made.subjects {
        let file = dir.join(cn).join("zenoh.json5");
        anyhow::ensure!(
            file.exists(),
            "{} holds a CA but {} is missing: --force to make them again",
            dir.display(),
            file.display()
        );
        configs.push((cn.clone(), file));
    }
    Ok(Written {
        dir: dir.to_path_buf(),
        configs,
    })
}

/// Writes the CA, and per subject its certificate, key and configuration; returns where.
pub fn generate(args: &CertsArgs) -> anyhow::Result<Written> {
    stinger_proto::keys::validate_namespace(&args.namespace)?;
    let subjects = args.subjects()?;
    if !(1..=3650).contains(&args.days) {
        anyhow::bail!("--days {} is out of range; allowed 1 to 3650", args.days);
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let dir = args.out.canonicalize()?;
    let mut hosts: Vec<String> = ["localhost", "127.0.0.1", "::1"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    hosts.extend(args.sans.iter().cloned());
    hosts.sort();
    hosts.dedup();
    let mut names: Vec<String> = subjects.iter().map(Subject::common_name).collect();
    names.sort();
    let request = Request {
        namespace: args.namespace.clone(),
        subjects: names,
        listen: args.listen.clone(),
        connect: args.connect.clone(),
        hosts: hosts.clone(),
        days: args.days,
    };
    if dir.join("ca.pem").exists() {
        if args.reuse {
            return reused(&dir, &request);
        }
        if !args.force {
            anyhow::bail!(
                "{} holds a CA already (its certificates would stop working): --force to \
                 replace it, or --reuse to keep it when made for the same subjects",
                dir.display()
            );
        }
    }

    // Gone until this run has written everything: a run cut short (or a --force that fails
    // half way) leaves no record that --reuse would take for a finished directory.
    let record = dir.join("request.json");
    if record.exists() {
        std::fs::remove_file(&record).with_context(|| format!("removing {}", record.display()))?;
    }
    let ca = Authority::new(&format!("Stinger fleet CA ({})", args.namespace), args.days)?;
    let ca_pem = ca.issued();
    let ca_cert = dir.join("ca.pem");
    std::fs::write(&ca_cert, &ca_pem.cert_pem)?;
    let ca_key = dir.join("ca.key");
    if args.discard_ca_key {
        // A key left by an earlier --force run would still sign for the old CA's name.
        let _ = std::fs::remove_file(&ca_key);
    } else {
        write_private(&ca_key, &ca_pem.key_pem)?;
    }

    let acl = access_control(&args.namespace, &subjects);
    let topology = Topology {
        listen: args.listen.clone(),
        connect: args.connect.clone(),
        router: args.router.is_some(),
    };
    let passwords_path = dir.join("passwords.txt");
    let mut rng = rand::thread_rng();
    let passwords: Vec<(Subject, String)> = subjects
        .into_iter()
        .map(|s| (s, Alphanumeric.sample_string(&mut rng, 32)))
        .collect();
    let dictionary: String = passwords
        .iter()
        .map(|(s, p)| format!("{}:{p}\n", s.common_name()))
        .collect();
    write_private(&passwords_path, &dictionary)?;

    let mut configs = Vec::new();
    for (subject, password) in &passwords {
        let cn = subject.common_name();
        let sub_dir = dir.join(&cn);
        std::fs::create_dir_all(&sub_dir)?;
        let issued = ca.issue(&cn, &hosts, args.days)?;
        let (cert, key) = (sub_dir.join("cert.pem"), sub_dir.join("key.pem"));
        std::fs::write(&cert, &issued.cert_pem)?;
        write_private(&key, &issued.key_pem)?;
        let files = Files {
            ca_cert: &ca_cert,
            cert: &cert,
            key: &key,
            passwords: &passwords_path,
        };
        let config = zenoh_config(subject, password, &files, &topology, &acl);
        let text = format!(
            "// Zenoh configuration of {cn} ({} role), written by `stingerctl certs`.\n\
             // Secure mode: docs/security.md. It holds this subject's password: keep it private.\n{}\n",
            subject.role.name(),
            serde_json::to_string_pretty(&config)?
        );
        let file = sub_dir.join("zenoh.json5");
        write_private(&file, &text)?;
        configs.push((cn, file));
    }
    std::fs::write(&record, serde_json::to_string_pretty(&request)?)?;
    Ok(Written { dir, configs })
}

/// Runs `certs`.
pub fn run(args: CertsArgs) -> anyhow::Result<ExitCode> {
    let written = generate(&args)?;
    let key = if args.discard_ca_key {
        "its key discarded"
    } else {
        "keep ca.key off the robots"
    };
    println!("fleet CA: {}/ca.pem ({key})", written.dir.display());
    for (cn, file) in &written.configs {
        println!("{cn:<24} --zenoh-config {}", file.display());
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(out: &Path, count: u32) -> CertsArgs {
        CertsArgs {
            out: out.to_path_buf(),
            namespace: stinger_proto::keys::DEFAULT_NAMESPACE.into(),
            stingers: vec![],
            stinger_count: Some(count),
            deployers: vec!["d1".into()],
            supports: vec![],
            observers: vec![],
            missions: vec!["ops".into()],
            router: Some("hub".into()),
            listen: "quic/0.0.0.0:7447".into(),
            connect: "quic/router:7447".into(),
            sans: vec!["router".into()],
            days: 2,
            force: false,
            reuse: true,
            discard_ca_key: true,
        }
    }

    #[test]
    fn reuse_keeps_the_same_fleets_certificates_and_refuses_another_fleets() {
        let dir = std::env::temp_dir().join(format!("stinger-certs-reuse-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let first = generate(&args(&dir, 2)).unwrap();
        let names: Vec<&str> = first.configs.iter().map(|(cn, _)| cn.as_str()).collect();
        for cn in [
            "stinger-s1",
            "stinger-s2",
            "deployer-d1",
            "mission-ops",
            "router-hub",
        ] {
            assert!(names.contains(&cn), "{names:?}");
        }
        let ca = std::fs::read_to_string(dir.join("ca.pem")).unwrap();
        let password = std::fs::read_to_string(dir.join("passwords.txt")).unwrap();
        assert!(
            !dir.join("ca.key").exists(),
            "--discard-ca-key wrote the CA's key"
        );

        let again = generate(&args(&dir, 2)).unwrap();
        assert_eq!(again.configs.len(), first.configs.len());
        assert_eq!(std::fs::read_to_string(dir.join("ca.pem")).unwrap(), ca);
        assert_eq!(
            std::fs::read_to_string(dir.join("passwords.txt")).unwrap(),
            password
        );

        // A third Stinger is not in the old policy: refused, saying what differs.
        let err = generate(&args(&dir, 3)).unwrap_err().to_string();
        assert!(
            err.contains("subjects") && err.contains("stinger-s3") && err.contains("down -v"),
            "{err}"
        );
        assert!(!err.contains("namespace"), "only what differs: {err}");
        assert_eq!(std::fs::read_to_string(dir.join("ca.pem")).unwrap(), ca);
        assert!(!dir.join("stinger-s3").exists());

        // Without --reuse or --force an existing CA is never replaced.
        let plain = CertsArgs {
            reuse: false,
            ..args(&dir, 2)
        };
        assert!(generate(&plain)
            .unwrap_err()
            .to_string()
            .contains("--reuse"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
