//! The compose fleet of `deploy/compose.yml` on real containers, for the tests of
//! `tests/tests/compose_*.rs`: one compose project per test (its own name, network and host
//! ports), brought down with its containers and network when the test ends, pass or fail.
//!
//! The image is `deploy/build-images`'s (`STINGER_IMAGE`, default `stinger:local`). Without a
//! Docker engine, a compose command or the image, a test skips saying why; in CI (`CI` set) it
//! fails instead, so CI is never green with the containers unrun.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use std::collections::BTreeMap;

use stinger_campaign::launch::Programs;
use stinger_campaign::{run_campaign, start_fleet, LaunchOptions, RunOptions};
use stinger_client::{Fleet, Mode, Robot, ZenohOptions};
use stinger_fleet::campaign::{CampaignReport, SiteOutcome};
use stinger_proto::mission::Phase;

use crate::python::in_ci;

/// One compose fleet at a time on this machine: each is a handful of containers running
/// simulators at a high time scale, and two cores are shared by all of them.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The image the tests run.
pub fn image() -> String {
    std::env::var("STINGER_IMAGE").unwrap_or_else(|_| "stinger:local".into())
}

/// The workspace's root (where `deploy/` is).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(PathBuf::from)
        .unwrap_or_default()
}

/// The compose command of this machine: the `docker compose` plugin, or `docker-compose`.
fn compose_program() -> Option<Vec<String>> {
    let works = |argv: &[&str]| {
        Command::new(argv[0])
            .args(&argv[1..])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if works(&["docker", "compose", "version"]) {
        Some(vec!["docker".into(), "compose".into()])
    } else if works(&["docker-compose", "version"]) {
        Some(vec!["docker-compose".into()])
    } else {
        None
    }
}

/// Why the containers cannot run here, if they cannot.
fn missing() -> Option<String> {
    let engine = Command::new("docker")
        .args(["info", "--format", "{{.ServerVersion}}"])
        .output();
    match engine {
        Ok(o) if o.status.success() => {}
        Ok(o) => {
            return Some(format!(
                "the Docker engine does not answer: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ))
        }
        Err(e) => return Some(format!("no docker command: {e}")),
    }
    if compose_program().is_none() {
        return Some("neither `docker compose` nor `docker-compose` works".into());
    }
    let image = image();
    let found = Command::new("docker")
        .args(["image", "inspect", &image])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !found {
        return Some(format!(
            "no image {image}: build it with deploy/build-images (then run the tests again)"
        ));
    }
    None
}

/// `Some(guard)` when the containers can run (one fleet at a time); `None` when they cannot and
/// this is not CI (the test says why and returns). Panics in CI.
pub fn can_run(test: &str) -> Option<MutexGuard<'static, ()>> {
    if let Some(why) = missing() {
        assert!(
            !in_ci(),
            "{test}: the containers cannot run ({why}); CI must run them"
        );
        eprintln!("{test}: SKIPPED, the containers cannot run: {why}");
        return None;
    }
    Some(ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner()))
}

/// A running compose project of `deploy/compose.yml`.
pub struct ComposeFleet {
    /// The project's name (containers are `{project}_{service}_{k}`).
    pub project: String,
    compose: Vec<String>,
    env: Vec<(String, String)>,
    secure: bool,
    mesh: bool,
    /// The host port of the router's Zenoh listener (on 127.0.0.1).
    pub zenoh_port: u16,
    /// The host port of the router's REST plugin (on 127.0.0.1).
    pub rest_port: u16,
}

/// What a fleet is started with.
#[derive(Debug, Clone)]
pub struct FleetSpec {
    /// Stingers (`--scale stinger=N`).
    pub stingers: usize,
    /// The robots' time scale.
    pub time_scale: f64,
    /// Services to start (`up -d` of these; their dependencies come with them).
    pub services: Vec<&'static str>,
    /// Secure mode: `deploy/compose.secure.yml` over the plain file.
    pub secure: bool,
    /// A mesh of three routers: `deploy/compose.mesh.yml` over the plain file.
    pub mesh: bool,
}

impl Default for FleetSpec {
    fn default() -> Self {
        Self {
            stingers: 2,
            time_scale: 50.0,
            services: vec!["router", "stinger", "deployer", "support"],
            secure: false,
            mesh: false,
        }
    }
}

impl ComposeFleet {
    /// Brings a fleet up (`up -d`: compose starts each service once those it depends on are
    /// healthy) and waits until every container of it is healthy.
    pub fn up(name: &str, spec: &FleetSpec) -> anyhow::Result<Self> {
        let compose = compose_program().ok_or_else(|| anyhow::anyhow!("no compose command"))?;
        let zenoh_port = crate::free_port();
        let rest_port = crate::free_port();
        let project = format!("stt{}{}", name.replace(['-', '_'], ""), std::process::id());
        let env = vec![
            ("STINGER_IMAGE".to_string(), image()),
            ("STINGER_ZENOH_PORT".to_string(), zenoh_port.to_string()),
            ("STINGER_REST_PORT".to_string(), rest_port.to_string()),
            ("STINGER_COUNT".to_string(), spec.stingers.to_string()),
            (
                "STINGER_TIME_SCALE".to_string(),
                spec.time_scale.to_string(),
            ),
        ];
        let fleet = Self {
            project,
            compose,
            env,
            secure: spec.secure,
            mesh: spec.mesh,
            zenoh_port,
            rest_port,
        };
        let mut args = vec!["up", "-d", "--scale"];
        let scale = format!("stinger={}", spec.stingers);
        args.push(&scale);
        args.extend(spec.services.iter().copied());
        fleet.run(&args)?;
        fleet.wait_healthy(Duration::from_secs(60 + 3 * spec.stingers as u64))?;
        Ok(fleet)
    }

    /// The compose command with this project's file, name and environment.
    pub fn command(&self, args: &[&str]) -> Command {
        let mut c = Command::new(&self.compose[0]);
        c.args(&self.compose[1..])
            .arg("-f")
            .arg(root().join("deploy/compose.yml"));
        if self.secure {
            c.arg("-f").arg(root().join("deploy/compose.secure.yml"));
        }
        if self.mesh {
            c.arg("-f").arg(root().join("deploy/compose.mesh.yml"));
        }
        c.args(["-p", &self.project])
            .args(args)
            .current_dir(root().join("deploy"))
            .envs(self.env.iter().map(|(k, v)| (k.as_str(), v.as_str())))
            .stdin(Stdio::null());
        c
    }

    /// Runs a compose command; its output, or an error with its stderr.
    pub fn run(&self, args: &[&str]) -> anyhow::Result<Output> {
        let out = self.command(args).output()?;
        anyhow::ensure!(
            out.status.success(),
            "compose {}: {}\n{}",
            args.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        Ok(out)
    }

    /// The containers of `service`, by replica number (`stinger` 1 first).
    pub fn containers(&self, service: &str) -> anyhow::Result<Vec<String>> {
        let out = self.run(&["ps", "-q", service])?;
        let ids: Vec<String> = String::from_utf8_lossy(&out.stdout)
            .split_whitespace()
            .map(str::to_string)
            .collect();
        let mut named = Vec::new();
        for id in ids {
            let name = docker(&["inspect", "--format", "{{.Name}}", &id])?;
            let name = name.trim().trim_start_matches('/').to_string();
            let n = stinger_node::container::replica_number_of(&name).unwrap_or(0);
            named.push((n, name));
        }
        named.sort();
        Ok(named.into_iter().map(|(_, n)| n).collect())
    }

    /// Replica `k` of `service` (`stinger`, 1 -> Stinger `s1`).
    pub fn container(&self, service: &str, k: usize) -> anyhow::Result<String> {
        self.containers(service)?
            .into_iter()
            .find(|n| stinger_node::container::replica_number_of(n) == Some(k as u32))
            .ok_or_else(|| anyhow::anyhow!("no container {k} of {service}"))
    }

    /// The project's network (`{project}_fleet`).
    pub fn network(&self) -> String {
        format!("{}_fleet", self.project)
    }

    /// The mesh's cable between its routers (`{project}_backbone`, `deploy/compose.mesh.yml`).
    pub fn backbone(&self) -> String {
        format!("{}_backbone", self.project)
    }

    /// Waits until every container of the project reports healthy.
    pub fn wait_healthy(&self, timeout: Duration) -> anyhow::Result<()> {
        let deadline = Instant::now() + timeout;
        loop {
            let out = self.run(&["ps", "-q"])?;
            let ids: Vec<String> = String::from_utf8_lossy(&out.stdout)
                .split_whitespace()
                .map(str::to_string)
                .collect();
            let mut waiting = Vec::new();
            for id in &ids {
                let h = docker(&[
                    "inspect",
                    "--format",
                    "{{.Name}} {{if .State.Health}}{{.State.Health.Status}}{{else}}none{{end}} {{.State.Status}} {{.State.ExitCode}}",
                    id,
                ])?;
                let words: Vec<&str> = h.split_whitespace().collect();
                // A one-shot service without a health check (secure mode's `certs`) is done
                // when it has exited 0; a long-running one without (the `recorder`) when it
                // runs.
                let done = words.get(1..4) == Some(&["none", "exited", "0"][..])
                    || words.get(1..3) == Some(&["none", "running"][..]);
                if words.get(1) != Some(&"healthy") && !done {
                    waiting.push(h.trim().to_string());
                }
            }
            if !ids.is_empty() && waiting.is_empty() {
                return Ok(());
            }
            if Instant::now() > deadline {
                anyhow::bail!(
                    "containers not healthy after {:.0} s: {}\n{}",
                    timeout.as_secs_f64(),
                    waiting.join("; "),
                    self.logs()
                );
            }
            std::thread::sleep(Duration::from_millis(500));
        }
    }

    /// Every container's log (for a failure's message).
    pub fn logs(&self) -> String {
        match self
            .command(&["logs", "--no-color", "--tail", "40"])
            .output()
        {
            Ok(o) => String::from_utf8_lossy(&o.stdout).into_owned(),
            Err(e) => format!("(no logs: {e})"),
        }
    }

    /// The Zenoh configuration the campaign service commands with: the plain fleet's, the
    /// mesh's gallery 1 robots' (every router, gallery 1's first), or in secure mode the
    /// campaign runner's own subject (`mission-campaign`).
    pub fn mission_config(&self) -> &'static str {
        if self.secure {
            "/certs/mission-campaign/zenoh.json5"
        } else if self.mesh {
            "/etc/stinger/mesh/gallery-1.json5"
        } else {
            "/etc/stinger/robot.json5"
        }
    }

    /// `stingerctl` with `args` in a container of the `campaign` service (`run --rm`: on the
    /// fleet's network, with its mounts). Piped.
    pub fn stingerctl(&self, args: &[&str]) -> Command {
        // `--profile` is a flag of compose itself, before the subcommand.
        let mut full = vec![
            "--profile",
            "campaign",
            "run",
            "--rm",
            "-T",
            "campaign",
            "stingerctl",
        ];
        full.extend(args);
        let mut c = self.command(&full);
        c.stdout(Stdio::piped()).stderr(Stdio::piped());
        c
    }

    /// `stingerctl campaign` in the `campaign` service's container (`run --rm`), JSON report
    /// on stdout, with `args` after it (the file defaults to the sample campaign). Piped.
    pub fn campaign_command(&self, args: &[&str]) -> Command {
        let mut full = vec![
            "campaign",
            "--zenoh-config",
            self.mission_config(),
            "--json",
        ];
        if !args.contains(&"--file") {
            full.extend(["--file", "/fleet/campaigns/koutzi-sample.toml"]);
        }
        full.extend(args);
        self.stingerctl(&full)
    }

    /// The report a campaign command printed.
    pub fn report_of(&self, out: &Output) -> anyhow::Result<CampaignReport> {
        let text = String::from_utf8_lossy(&out.stdout);
        let start = text.find('{').ok_or_else(|| {
            anyhow::anyhow!(
                "the campaign printed no report ({}): {}\n{}",
                out.status,
                String::from_utf8_lossy(&out.stderr),
                self.logs()
            )
        })?;
        Ok(serde_json::from_str(&text[start..])?)
    }

    /// Runs a campaign to its end ([`Self::campaign_command`]); its report and output.
    pub fn campaign(&self, args: &[&str]) -> anyhow::Result<(CampaignReport, Output)> {
        let out = self.campaign_command(args).output()?;
        Ok((self.report_of(&out)?, out))
    }

    /// A client session from the host, through the router's published port.
    pub async fn session(&self, namespace: &str) -> anyhow::Result<Fleet> {
        let options =
            ZenohOptions::loopback(Mode::Client, vec![], vec![crate::loopback(self.zenoh_port)]);
        Ok(Fleet::connect(&options, namespace).await?)
    }
}

impl Drop for ComposeFleet {
    fn drop(&mut self) {
        if std::thread::panicking() || std::env::var_os("STINGER_COMPOSE_LOGS").is_some() {
            eprintln!("--- compose logs of {} ---\n{}", self.project, self.logs());
        }
        let down = self
            .command(&[
                "--profile",
                "campaign",
                "down",
                "-v",
                "--remove-orphans",
                "-t",
                "2",
            ])
            .output();
        if let Ok(o) = down {
            if !o.status.success() {
                eprintln!(
                    "compose down {}: {}",
                    self.project,
                    String::from_utf8_lossy(&o.stderr)
                );
            }
        }
    }
}

/// The fleet robots' programs beside a test (this crate's `*-under-test` binaries, the same
/// code as the image's), as `stingerctl fleet`'s launcher takes them. A macro: `env!` of the
/// binaries' paths is known only to the integration test that expands it.
#[macro_export]
macro_rules! programs_under_test {
    () => {
        stinger_campaign::launch::Programs {
            agent: env!("CARGO_BIN_EXE_stinger-agent-under-test").into(),
            deployer: env!("CARGO_BIN_EXE_deployment-robot-under-test").into(),
            support: env!("CARGO_BIN_EXE_support-robot-under-test").into(),
        }
    };
}

/// Per site: the outcome's word, and a skipped site's reason.
pub fn outcomes(r: &CampaignReport) -> BTreeMap<String, (String, Option<String>)> {
    r.sites
        .iter()
        .map(|s| {
            let reason = match &s.outcome {
                SiteOutcome::Skipped { reason } => Some(reason.clone()),
                _ => None,
            };
            (s.site.clone(), (s.outcome.word().to_string(), reason))
        })
        .collect()
}

/// What [`fleet_with_campaign`] gives: the fleet, the runtime its host session lives on, the
/// session and the campaign's process.
pub type CampaignInFleet = (
    ComposeFleet,
    tokio::runtime::Runtime,
    Fleet,
    std::process::Child,
);

/// A compose fleet up as `spec` says, a host session on it, and a campaign (`stingerctl campaign`
/// with `args`) running in its container: the fleet, the runtime the session lives on, the
/// session and the campaign's process.
pub fn fleet_with_campaign(name: &str, spec: &FleetSpec, args: &[&str]) -> CampaignInFleet {
    let fleet = ComposeFleet::up(name, spec).expect("the fleet comes up");
    let rt = tokio();
    let session = rt.block_on(fleet.session("fleet")).expect("a host session");
    let campaign = fleet
        .campaign_command(args)
        .spawn()
        .expect("the campaign starts");
    (fleet, rt, session, campaign)
}

/// A two-worker runtime for a test's async parts.
pub fn tokio() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("a tokio runtime")
}

/// The sample campaign run on the host by `stingerctl fleet`'s launcher and runner, with the
/// robots' `programs` (a test's `*-under-test` binaries: the same code as the image's).
pub fn host_campaign(programs: Programs) -> CampaignReport {
    let file = root().join("fleet/campaigns/koutzi-sample.toml");
    let (campaign, mine) = stinger_campaign::load(&file).expect("the sample campaign");
    tokio().block_on(async {
        let options = LaunchOptions {
            programs,
            time_scale: campaign.time_scale,
            robot_logs: false,
            agent_args: vec![],
            secure: None,
        };
        let mut local = start_fleet(&campaign, &options)
            .await
            .expect("the host fleet starts");
        let report = run_campaign(
            &local.fleet,
            &campaign,
            mine.depot_station_m,
            RunOptions::default(),
        )
        .await
        .expect("the host campaign runs");
        local.procs.stop_all(Duration::from_secs(5));
        report
    })
}

/// Runs `docker` with `args`; its stdout, or an error with its stderr.
pub fn docker(args: &[&str]) -> anyhow::Result<String> {
    let out = Command::new("docker").args(args).output()?;
    anyhow::ensure!(
        out.status.success(),
        "docker {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr).trim()
    );
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Waits until one of `ids` reports `phase`; that one's id.
pub async fn until_phase(fleet: &Fleet, ids: &[&str], phase: Phase, timeout: Duration) -> String {
    let deadline = Instant::now() + timeout;
    let mut robots: Vec<Robot> = Vec::new();
    for id in ids {
        robots.push(
            fleet
                .wait_for_robot(id, Duration::from_secs(20))
                .await
                .unwrap_or_else(|e| panic!("{id} is not there: {e}"))
                .with_timeout(Duration::from_secs(2)),
        );
    }
    while Instant::now() < deadline {
        for r in &robots {
            if r.status().await.is_ok_and(|s| s.phase == phase) {
                return r.id().to_string();
            }
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    panic!("none of {ids:?} reached {phase} within {timeout:?}");
}

/// The first of s1, s2 to drill, and its container.
pub fn first_drilling(
    fleet: &ComposeFleet,
    rt: &tokio::runtime::Runtime,
    session: &Fleet,
) -> (String, String) {
    let id = rt.block_on(until_phase(
        session,
        &["s1", "s2"],
        Phase::Drilling,
        Duration::from_secs(240),
    ));
    let replica: usize = id[1..].parse().expect("s{k}");
    let container = fleet.container("stinger", replica).expect("its container");
    (id, container)
}
