//! The `stinger-agent` command line: flags over a TOML file over defaults, the backend, the
//! controller, the Zenoh session, and the signals that end it all cleanly.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use stinger_client::{Mode, ZenohOptions};
use stinger_proto::RobotSpec;

use crate::config::{AgentConfig, BackendKind};
use crate::service::Agent;
use stinger_control::backend::Backend;
use stinger_control::controller::{Controller, ControllerConfig};

/// The Stinger mission agent: runs the controller over a backend and serves it on Zenoh.
#[derive(Parser, Debug, Default, Clone)]
#[command(name = "stinger-agent", version, about)]
pub struct Args {
    /// A TOML file with any of the settings below (same names, dashes as underscores).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The robot's id.
    #[arg(long)]
    pub id: Option<String>,
    /// The fleet namespace [default: fleet].
    #[arg(long)]
    pub namespace: Option<String>,
    /// `sim` or `serial` [default: sim].
    #[arg(long)]
    pub backend: Option<String>,
    /// The simulator's scenario, a built-in name or a TOML file [default: paper].
    #[arg(long)]
    pub scenario: Option<String>,
    /// Seed of the simulator's noise.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Serial port of the robot's Arduino, for `--backend serial` (e.g. /dev/ttyACM0).
    #[arg(long)]
    pub port: Option<String>,
    /// Baud rate of the serial port [default: 115200].
    #[arg(long)]
    pub baud: Option<u32>,
    /// Zenoh mode: peer, client or router [default: peer].
    #[arg(long)]
    pub mode: Option<String>,
    /// Endpoint to listen on (repeatable), e.g. tcp/0.0.0.0:7447.
    #[arg(long)]
    pub listen: Vec<String>,
    /// Endpoint to connect to (repeatable).
    #[arg(long)]
    pub connect: Vec<String>,
    /// A Zenoh json5 configuration file (TLS, access control).
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Turn off multicast scouting and gossip.
    #[arg(long)]
    pub no_scouting: bool,
    /// Control rate in backend time [default: 100].
    #[arg(long)]
    pub loop_hz: Option<f64>,
    /// Run the simulator this many times faster than real time [default: 1].
    #[arg(long)]
    pub time_scale: Option<f64>,
    /// Status publication rate [default: 10].
    #[arg(long)]
    pub status_hz: Option<f64>,
    /// Events kept for late joiners [default: 256].
    #[arg(long)]
    pub event_history: Option<usize>,
    /// Robot description (TOML).
    #[arg(long)]
    pub robot_spec: Option<PathBuf>,
    /// Controller thresholds (TOML).
    #[arg(long)]
    pub controller_config: Option<PathBuf>,
}

impl Args {
    /// The configuration: the file's (if any) with every given flag on top, validated.
    pub fn resolve(&self) -> anyhow::Result<AgentConfig> {
        let mut c = match &self.config {
            Some(path) => AgentConfig::from_file(path)?,
            None => AgentConfig::default(),
        };
        macro_rules! take {
            ($($field:ident),*) => { $( if let Some(v) = &self.$field { c.$field = v.clone(); } )* };
        }
        take!(
            id,
            namespace,
            seed,
            baud,
            mode,
            loop_hz,
            time_scale,
            status_hz,
            event_history
        );
        if let Some(b) = &self.backend {
            c.backend = match b.as_str() {
                "sim" => BackendKind::Sim,
                "serial" => BackendKind::Serial,
                other => anyhow::bail!("--backend {other:?} is not a backend; allowed sim, serial"),
            };
        }
        if self.scenario.is_some() {
            c.scenario = self.scenario.clone();
        }
        if self.port.is_some() {
            c.port = self.port.clone();
        }
        if self.zenoh_config.is_some() {
            c.zenoh_config = self.zenoh_config.clone();
        }
        if self.robot_spec.is_some() {
            c.robot_spec = self.robot_spec.clone();
        }
        if self.controller_config.is_some() {
            c.controller_config = self.controller_config.clone();
        }
        if !self.listen.is_empty() {
            c.listen = self.listen.clone();
        }
        if !self.connect.is_empty() {
            c.connect = self.connect.clone();
        }
        c.no_scouting |= self.no_scouting;
        c.validate()?;
        Ok(c)
    }
}

/// The Zenoh options of an agent configuration.
pub fn zenoh_options(c: &AgentConfig) -> anyhow::Result<ZenohOptions> {
    Ok(ZenohOptions {
        mode: c.mode.parse::<Mode>().map_err(anyhow::Error::msg)?,
        listen: c.listen.clone(),
        connect: c.connect.clone(),
        config_file: c.zenoh_config.clone(),
        no_scouting: c.no_scouting,
    })
}

/// The robot description of a configuration.
pub fn robot_spec_for(c: &AgentConfig) -> anyhow::Result<RobotSpec> {
    Ok(match &c.robot_spec {
        Some(path) => RobotSpec::from_toml_str(&std::fs::read_to_string(path)?)?,
        None => RobotSpec::default(),
    })
}

/// The robot description and the controller of a configuration.
pub fn controller_for(c: &AgentConfig) -> anyhow::Result<Controller> {
    let spec = robot_spec_for(c)?;
    let config = match &c.controller_config {
        Some(path) => ControllerConfig::from_toml_str(&std::fs::read_to_string(path)?, &spec)?,
        // The same defaults for every backend: what differs (a quantised, quiet load cell on
        // serial) the backend declares on configure (`SensorTraits`).
        None => ControllerConfig::default(),
    };
    Ok(Controller::new(config, spec)?)
}

/// The backend of a configuration.
pub fn backend_for(c: &AgentConfig) -> anyhow::Result<Box<dyn Backend + Send>> {
    match c.backend {
        BackendKind::Sim => sim_backend_for(c),
        BackendKind::Serial => {
            let port = c.port.clone().unwrap_or_default();
            let config = crate::serial_backend::SerialConfig {
                baud: c.baud,
                ..crate::serial_backend::SerialConfig::new(port)
            };
            Ok(Box::new(crate::serial_backend::SerialBackend::new(
                config,
                robot_spec_for(c)?,
            )))
        }
    }
}

/// Starts an agent for a resolved configuration (the library entry point tests and tools use
/// to run an agent in-process).
pub async fn serve(c: &AgentConfig) -> anyhow::Result<Agent> {
    let controller = controller_for(c)?;
    let backend = backend_for(c)?;
    let session = zenoh_options(c)?
        .open()
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(Agent::start(c, session, controller, backend).await?)
}

async fn signalled() -> &'static str {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => tokio::select! {
                _ = tokio::signal::ctrl_c() => "SIGINT",
                _ = term.recv() => "SIGTERM",
            },
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
                "SIGINT"
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
        "SIGINT"
    }
}

async fn run_async(args: Args) -> anyhow::Result<()> {
    let config = args.resolve()?;
    let agent = serve(&config).await?;
    eprintln!(
        "stinger-agent {} serving {} (time scale {}, loop {} Hz)",
        config.id,
        agent.keys().liveliness(),
        config.time_scale,
        config.loop_hz
    );
    let why = signalled().await;
    eprintln!("stinger-agent {}: {why}, shutting down", config.id);
    let last = agent.shutdown(why).await?;
    eprintln!(
        "stinger-agent {}: stopped in phase {}",
        config.id, last.phase
    );
    Ok(())
}

/// The whole program: parse, run until a signal, shut down; exit 0 on a clean stop.
pub fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let args = Args::parse();
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            return ExitCode::from(2);
        }
    };
    match runtime.block_on(run_async(args)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// The simulator's scenario of a configuration: a built-in name, else a TOML file.
pub fn scenario_for(c: &AgentConfig) -> anyhow::Result<stinger_sim::Scenario> {
    let name = c.scenario.as_deref().unwrap_or("paper");
    let scenario = match stinger_sim::Scenario::builtin(name) {
        Ok(s) => s,
        Err(builtin_err) => {
            let path = std::path::Path::new(name);
            if !path.exists() {
                anyhow::bail!("{builtin_err}; or give a scenario file");
            }
            stinger_sim::load_scenario(path)?
        }
    };
    Ok(scenario.with_seed(c.seed))
}

fn sim_backend_for(c: &AgentConfig) -> anyhow::Result<Box<dyn Backend + Send>> {
    let backend =
        stinger_control::sim_backend::SimBackend::new(&scenario_for(c)?, 1.0 / c.loop_hz)?;
    Ok(Box::new(backend))
}
