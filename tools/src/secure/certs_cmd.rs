//! `stingerctl certs`: a fleet CA, a certificate, a password and a Zenoh configuration per
//! subject, written to one directory:
//!
//! ```text
//! DIR/ca.pem  ca.key            the fleet CA (keep ca.key off the robots)
//! DIR/passwords.txt             usrpwd dictionary, for the nodes that listen
//! DIR/{cn}/cert.pem key.pem     one per subject (cn: stinger-s1, observer-viewer, ...)
//! DIR/{cn}/zenoh.json5          its --zenoh-config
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
    #[arg(long)]
    pub out: PathBuf,
    /// The fleet namespace the access-control policy covers.
    #[arg(long, default_value = stinger_proto::keys::DEFAULT_NAMESPACE)]
    pub namespace: String,
    /// A Stinger robot id (repeatable): may publish and answer under {ns}/stinger/{id} only.
    #[arg(long = "stinger", value_name = "ID")]
    pub stingers: Vec<String>,
    /// A deployment robot id (repeatable): its own keys, a Stinger's cmd/holder, the sim keys.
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
    #[arg(long, default_value = "tls/127.0.0.1:7447")]
    pub listen: String,
    /// What the other nodes connect to.
    #[arg(long, default_value = "tls/127.0.0.1:7447")]
    pub connect: String,
    /// A host name or address the certificates are valid for (repeatable; localhost,
    /// 127.0.0.1 and ::1 always are). Connecting checks it against the endpoint's host.
    #[arg(long = "san", value_name = "HOST")]
    pub sans: Vec<String>,
    /// Days the certificates are valid.
    #[arg(long, default_value_t = 365)]
    pub days: u32,
    /// Overwrite a directory that holds a CA already.
    #[arg(long)]
    pub force: bool,
}

impl CertsArgs {
    /// The subjects, checked (valid names, no duplicates, at least one robot).
    pub fn subjects(&self) -> anyhow::Result<Vec<Subject>> {
        let mut subjects = Vec::new();
        for (role, names) in [
            (Role::Stinger, &self.stingers),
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
    if dir.join("ca.pem").exists() && !args.force {
        anyhow::bail!(
            "{} holds a CA already (its certificates would stop working): --force to replace it",
            dir.display()
        );
    }
    let mut hosts: Vec<String> = ["localhost", "127.0.0.1", "::1"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    hosts.extend(args.sans.iter().cloned());
    hosts.sort();
    hosts.dedup();

    let ca = Authority::new(&format!("Stinger fleet CA ({})", args.namespace), args.days)?;
    let ca_pem = ca.issued();
    let ca_cert = dir.join("ca.pem");
    std::fs::write(&ca_cert, &ca_pem.cert_pem)?;
    write_private(&dir.join("ca.key"), &ca_pem.key_pem)?;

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
    Ok(Written { dir, configs })
}

/// Runs `certs`.
pub fn run(args: CertsArgs) -> anyhow::Result<ExitCode> {
    let written = generate(&args)?;
    println!(
        "fleet CA: {}/ca.pem (keep ca.key off the robots)",
        written.dir.display()
    );
    for (cn, file) in &written.configs {
        println!("{cn:<24} --zenoh-config {}", file.display());
    }
    Ok(ExitCode::SUCCESS)
}
