//! `stingerctl fleet`'s processes: the Stinger agents (simulator backend, remote holder, the
//! depot scenario), the deployment and support robots, each its own program and Zenoh
//! participant, all on loopback through this process's router (scouting off, a free port).
//! Every child is stopped on drop: SIGINT (a clean stop), then killed after a grace period.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use stinger_proto::fleet::{Role, RoleKeys};
use zenoh::sample::SampleKind;

/// The programs of a fleet.
#[derive(Debug, Clone)]
pub struct Programs {
    /// `stinger-agent`.
    pub agent: PathBuf,
    /// `deployment-robot`.
    pub deployer: PathBuf,
    /// `support-robot`.
    pub support: PathBuf,
}

impl Programs {
    /// The programs beside this one (`cargo build` puts every binary of the workspace in the
    /// same folder); an error names the missing one and the command that builds it.
    pub fn beside_current_exe() -> Result<Programs> {
        let exe = std::env::current_exe().context("where is this program?")?;
        Programs::in_dir(exe.parent().unwrap_or(Path::new(".")))
    }

    /// The programs in `dir`, each checked.
    pub fn in_dir(dir: &Path) -> Result<Programs> {
        let find = |name: &str, package: &str| -> Result<PathBuf> {
            let p = dir.join(name);
            if p.is_file() {
                Ok(p)
            } else {
                bail!(
                    "{} not found beside stingerctl: build it first (cargo build -p {package} --bin {name}, \
                     or cargo build --workspace --bins)",
                    p.display()
                )
            }
        };
        Ok(Programs {
            agent: find("stinger-agent", "stinger-agent")?,
            deployer: find("deployment-robot", "stinger-robots")?,
            support: find("support-robot", "stinger-robots")?,
        })
    }
}

/// The program `name` of `package` beside this one. Run by `cargo run` (cargo sets `CARGO`),
/// it is built first with the same profile, so a changed source never runs as a stale binary;
/// run directly, it must already be there (the error says how to build it).
pub fn program_built(name: &str, package: &str) -> Result<PathBuf> {
    let exe = std::env::current_exe().context("where is this program?")?;
    let dir = exe.parent().unwrap_or(Path::new(".")).to_path_buf();
    if let Some(cargo) = std::env::var_os("CARGO") {
        let profile = match dir.file_name().and_then(|d| d.to_str()) {
            Some("debug") | None => "dev".to_string(),
            Some(other) => other.to_string(),
        };
        eprintln!("building {name} (cargo build -p {package} --bin {name} --profile {profile})");
        let status = Command::new(cargo)
            .args([
                "build",
                "--quiet",
                "-p",
                package,
                "--bin",
                name,
                "--profile",
                &profile,
            ])
            .stdin(Stdio::null())
            .status()
            .with_context(|| format!("running cargo to build {name}"))?;
        if !status.success() {
            bail!("cargo build -p {package} --bin {name} failed ({status})");
        }
    }
    let p = dir.join(name);
    if !p.is_file() {
        bail!(
            "{} not found beside this program: build it first (cargo build -p {package} --bin {name})",
            p.display()
        );
    }
    Ok(p)
}

/// One child process of the fleet.
pub struct Proc {
    /// Its role and id, for messages.
    pub name: String,
    child: Child,
}

impl Proc {
    /// Spawns `program` with `args`; its output goes to this process's stderr.
    pub fn spawn(name: &str, program: &Path, args: &[String], quiet: bool) -> Result<Proc> {
        let child = Command::new(program)
            .args(args)
            .stdin(Stdio::null())
            .stdout(if quiet {
                Stdio::null()
            } else {
                Stdio::inherit()
            })
            .stderr(if quiet {
                Stdio::null()
            } else {
                Stdio::inherit()
            })
            .spawn()
            .with_context(|| format!("starting {name} ({})", program.display()))?;
        Ok(Proc {
            name: name.to_string(),
            child,
        })
    }

    /// Spawns `program` with `args`, its output (stdout and stderr) appended to the file `log`.
    pub fn spawn_logging(name: &str, program: &Path, args: &[String], log: &Path) -> Result<Proc> {
        if let Some(dir) = log.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("creating {} for {name}'s log", dir.display()))?;
        }
        let file = std::fs::File::create(log)
            .with_context(|| format!("creating {name}'s log {}", log.display()))?;
        let child = Command::new(program)
            .args(args)
            .stdin(Stdio::null())
            .stdout(file.try_clone()?)
            .stderr(file)
            .spawn()
            .with_context(|| format!("starting {name} ({})", program.display()))?;
        Ok(Proc {
            name: name.to_string(),
            child,
        })
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Whether it still runs.
    pub fn running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// Sends a signal by name (`INT`, `TERM`, `KILL`).
    pub fn signal(&self, name: &str) {
        let _ = Command::new("kill")
            .args([format!("-{name}"), self.child.id().to_string()])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
    }

    /// SIGINT, up to `grace` for it to end, then SIGKILL; reaps it either way. True when it
    /// ended by itself.
    pub fn stop(&mut self, grace: Duration) -> bool {
        if !self.running() {
            let _ = self.child.wait();
            return true;
        }
        self.signal("INT");
        let deadline = Instant::now() + grace;
        while Instant::now() < deadline {
            if !self.running() {
                let _ = self.child.wait();
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        false
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.stop(Duration::from_secs(5));
    }
}

/// A fleet of child processes; stops them all (in parallel) when dropped.
#[derive(Default)]
pub struct Processes {
    /// The children, in start order.
    pub procs: Vec<Proc>,
}

impl Processes {
    /// The child named `name` (`stinger/s1`).
    pub fn get_mut(&mut self, name: &str) -> Option<&mut Proc> {
        self.procs.iter_mut().find(|p| p.name == name)
    }

    /// Stops every child: SIGINT to all, then each given up to `grace` before it is killed.
    pub fn stop_all(&mut self, grace: Duration) {
        for p in &mut self.procs {
            if p.running() {
                p.signal("INT");
            }
        }
        for p in &mut self.procs {
            p.stop(grace);
        }
    }
}

impl Drop for Processes {
    fn drop(&mut self) {
        self.stop_all(Duration::from_secs(5));
    }
}

/// Waits until the liveliness token of every robot in `robots` (role, id) is there: the robots
/// declare their token last, so a robot seen is ready for commands.
pub async fn wait_for_tokens(
    session: &zenoh::Session,
    namespace: &str,
    robots: &[(Role, String)],
    timeout: Duration,
    procs: &mut Processes,
) -> Result<()> {
    let mut wanted = Vec::new();
    for (role, id) in robots {
        wanted.push(RoleKeys::new(namespace, *role, id)?.liveliness());
    }
    let sub = session
        .liveliness()
        .declare_subscriber(format!("{namespace}/**"))
        .history(true)
        .await
        .map_err(|e| anyhow::anyhow!("liveliness subscriber: {e}"))?;
    let deadline = Instant::now() + timeout;
    while !wanted.is_empty() {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            bail!(
                "robots did not come up within {:.0} s: {}",
                timeout.as_secs_f64(),
                wanted.join(", ")
            );
        }
        // A child that died will never announce itself: say so now, not at the time-out.
        if let Some(dead) = procs
            .procs
            .iter_mut()
            .find_map(|p| (!p.running()).then_some(p))
        {
            bail!(
                "{} exited during start-up (see its messages above)",
                dead.name
            );
        }
        match tokio::time::timeout(left.min(Duration::from_millis(250)), sub.recv_async()).await {
            Ok(Ok(s)) if s.kind() == SampleKind::Put => {
                let key = s.key_expr().as_str().to_string();
                wanted.retain(|w| *w != key);
            }
            Ok(Ok(_)) => {}
            Ok(Err(_)) => bail!("liveliness subscription closed"),
            Err(_) => {}
        }
    }
    Ok(())
}
