//! The `stinger-agent` command line: flags over a TOML file over defaults, the backend, the
//! controller, the Zenoh session, and the signals that end it all cleanly.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::parser::ValueSource;
use clap::{CommandFactory, FromArgMatches, Parser};
use stinger_client::{Mode, ZenohFlags, ZenohOptions};
use stinger_node::program::{open_robot_session, run_program, signalled};
use stinger_proto::RobotSpec;

use crate::config::{AgentConfig, BackendKind, HolderMode, REMOTE_HOLDER_TIMEOUT_S};
use crate::service::Agent;
use stinger_control::backend::Backend;
use stinger_control::controller::{Controller, ControllerConfig, HandOverConfig};
use stinger_control::placement::Placed;
use stinger_control::sim_backend::SimBackend;

/// The defaults every flag shows and falls back to: the configuration's own.
fn defaults() -> AgentConfig {
    AgentConfig::default()
}

/// The Stinger mission agent: runs the controller over a backend and serves it on Zenoh.
///
/// Parse it with [`Args::from_command_line`], which records which flags were given: only those
/// override a `--config` file.
#[derive(Parser, Debug, Clone)]
#[command(name = "stinger-agent", version, about)]
pub struct Args {
    /// A TOML file with any of the settings below (same names, dashes as underscores).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The robot's id.
    #[arg(long, default_value_t = defaults().id)]
    pub id: String,
    /// Take the id from the container: PREFIX and its replica number (`s` -> `s3` in replica 3
    /// of `docker compose up --scale stinger=N`); the seed too, unless given. `{id}` in
    /// `--zenoh-config` becomes the id (each robot its own certificate).
    #[arg(long, value_name = "PREFIX", conflicts_with = "id")]
    pub id_from_container: Option<String>,
    /// The fleet namespace.
    #[arg(long, default_value_t = defaults().namespace)]
    pub namespace: String,
    /// Which robot: the simulator or the Arduino over serial.
    #[arg(long, value_enum, default_value_t = defaults().backend)]
    pub backend: BackendKind,
    /// The simulator's scenario: a TOML file, or a built-in name.
    #[arg(long, default_value = stinger_sim::DEFAULT_SCENARIO)]
    pub scenario: String,
    /// Seed of the simulator's noise.
    #[arg(long, default_value_t = defaults().seed)]
    pub seed: u64,
    /// Serial port of the robot's Arduino, for `--backend serial` (e.g. /dev/ttyACM0).
    #[arg(long)]
    pub port: Option<String>,
    /// Baud rate of the serial port.
    #[arg(long, default_value_t = defaults().baud)]
    pub baud: u32,
    /// With `--backend serial`: the link counts as lost after this many ms without telemetry
    /// (the motors then stop and the controller faults `link_lost`).
    #[arg(long, default_value_t = defaults().link_timeout_ms)]
    pub link_timeout_ms: u32,
    /// How to join the Zenoh network.
    #[command(flatten)]
    pub zenoh: ZenohFlags,
    /// Control rate in backend time.
    #[arg(long, default_value_t = defaults().loop_hz)]
    pub loop_hz: f64,
    /// Run the simulator this many times faster than real time.
    #[arg(long, default_value_t = defaults().time_scale)]
    pub time_scale: f64,
    /// Status publication rate.
    #[arg(long, default_value_t = defaults().status_hz)]
    pub status_hz: f64,
    /// Events kept for late joiners.
    #[arg(long, default_value_t = defaults().event_history)]
    pub event_history: usize,
    /// Queries a second each queryable (status, config, workspace, events) answers; the rest
    /// are shed with the error `busy` and counted (`link.queries_shed`). Commands are never shed.
    #[arg(long, default_value_t = defaults().queries_per_s)]
    pub queries_per_s: f64,
    /// Robot description (TOML).
    #[arg(long)]
    pub robot_spec: Option<PathBuf>,
    /// Controller thresholds (TOML).
    #[arg(long)]
    pub controller_config: Option<PathBuf>,
    /// Who reports the holder (the deployment robot's grip): `world`, the backend's own (the
    /// simulated world's grip follows the controller by itself); `remote`, a deployment robot
    /// over `cmd/holder` (the fleet; the world's grip then changes only on `sim/.../grip`,
    /// and `release` needs a reported full grip).
    #[arg(long, value_enum, default_value_t = defaults().holder)]
    pub holder: HolderMode,
    /// The ids of the flags given on the command line.
    #[arg(skip)]
    given: Vec<String>,
}

impl Args {
    /// Parses a command line (the program's name first), remembering which flags it gave.
    pub fn from_command_line<I, T>(args: I) -> Result<Self, clap::Error>
    where
        I: IntoIterator<Item = T>,
        T: Into<std::ffi::OsString> + Clone,
    {
        let matches = Self::command().try_get_matches_from(args)?;
        let mut parsed = Self::from_arg_matches(&matches)?;
        parsed.given = matches
            .ids()
            .filter(|id| matches.value_source(id.as_str()) == Some(ValueSource::CommandLine))
            .map(|id| id.as_str().to_string())
            .collect();
        Ok(parsed)
    }

    fn given(&self, id: &str) -> bool {
        self.given.iter().any(|g| g == id)
    }

    /// The configuration: the file's (if any) with every given flag on top, validated.
    pub fn resolve(&self) -> anyhow::Result<AgentConfig> {
        let mut c = match &self.config {
            Some(path) => AgentConfig::from_file(path)?,
            None => AgentConfig::default(),
        };
        macro_rules! take {
            ($($field:ident),*) => {
                $( if self.given(stringify!($field)) { c.$field = self.$field.clone(); } )*
            };
        }
        take!(
            id,
            namespace,
            seed,
            baud,
            link_timeout_ms,
            loop_hz,
            time_scale,
            status_hz,
            event_history,
            queries_per_s
        );
        if let Some(prefix) = &self.id_from_container {
            let (id, replica) = stinger_node::container::replica_id(prefix)?;
            c.id = id;
            if !self.given("seed") {
                c.seed = u64::from(replica);
            }
        }
        if self.given("backend") {
            c.backend = self.backend;
        }
        if self.given("scenario") {
            c.scenario = Some(self.scenario.clone());
        }
        if self.given("holder") {
            c.holder = self.holder;
        }
        if self.port.is_some() {
            c.port = self.port.clone();
        }
        if self.robot_spec.is_some() {
            c.robot_spec = self.robot_spec.clone();
        }
        if self.controller_config.is_some() {
            c.controller_config = self.controller_config.clone();
        }
        let z = &self.zenoh;
        if self.given("mode") {
            c.mode = z.mode.name().to_string();
        }
        if let Some(path) = &z.zenoh_config {
            c.zenoh_config = Some(PathBuf::from(path.to_string_lossy().replace("{id}", &c.id)));
        }
        if !z.listen.is_empty() {
            c.listen = z.listen.clone();
        }
        if !z.connect.is_empty() {
            c.connect = z.connect.clone();
        }
        c.no_scouting |= z.no_scouting;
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

/// A configuration file a flag names, bounded like every input file.
fn read_config(path: &std::path::Path) -> anyhow::Result<String> {
    Ok(stinger_sim::input::read_bounded(
        path,
        stinger_sim::input::MAX_CONFIG_FILE_BYTES,
    )?)
}

/// The robot description of a configuration.
pub fn robot_spec_for(c: &AgentConfig) -> anyhow::Result<RobotSpec> {
    Ok(match &c.robot_spec {
        Some(path) => RobotSpec::from_toml_str(&read_config(path)?)?,
        None => RobotSpec::default(),
    })
}

/// The robot description and the controller of a configuration.
pub fn controller_for(c: &AgentConfig) -> anyhow::Result<Controller> {
    controller_placed(c, None)
}

/// The controller of a configuration, bracing with a plan's side angles and holding its
/// thrust capacity when the simulator's scenario was placed by the planner.
pub fn controller_placed(c: &AgentConfig, placed: Option<&Placed>) -> anyhow::Result<Controller> {
    let spec = robot_spec_for(c)?;
    let mut config = match &c.controller_config {
        Some(path) => ControllerConfig::from_toml_str(&read_config(path)?, &spec)?,
        // The same defaults for every backend: what differs (a quantised, quiet load cell on
        // serial) the backend declares on configure (`SensorTraits`).
        None => ControllerConfig::default(),
    };
    // A client's `brace` with no angles uses the configuration's: in plan mode, the plan's.
    if let Some(angles) = placed.and_then(|p| p.brace_args().side_angle_target_rad) {
        config.open_angle_rad = angles;
    }
    let default_timeout_s = HandOverConfig::default().holder_timeout_s;
    if c.holder == HolderMode::Remote && config.handover.holder_timeout_s == default_timeout_s {
        // Two network round trips per easing step (see REMOTE_HOLDER_TIMEOUT_S); a time-out
        // the controller configuration sets is kept.
        config.handover.holder_timeout_s = REMOTE_HOLDER_TIMEOUT_S;
    }
    let mut controller = Controller::new(config, spec)?;
    controller.set_thrust_capacity_n(placed.and_then(Placed::thrust_capacity_n))?;
    controller.set_holder_required(c.holder == HolderMode::Remote);
    Ok(controller)
}

/// The backend of a configuration's holder mode: with a remote holder, its own holder (the
/// simulated world's grip) no longer follows the controller.
fn with_holder(c: &AgentConfig, backend: Box<dyn Backend + Send>) -> Box<dyn Backend + Send> {
    match c.holder {
        HolderMode::World => backend,
        HolderMode::Remote => Box::new(stinger_control::remote_holder::RemoteHolder::new(backend)),
    }
}

/// The backend of a configuration (wrapped for a remote holder).
pub fn backend_for(c: &AgentConfig) -> anyhow::Result<Box<dyn Backend + Send>> {
    Ok(with_holder(c, bare_backend_for(c)?))
}

fn bare_backend_for(c: &AgentConfig) -> anyhow::Result<Box<dyn Backend + Send>> {
    match c.backend {
        BackendKind::Sim => sim_backend_for(c),
        BackendKind::Serial => {
            let port = c.port.clone().unwrap_or_default();
            let config = stinger_serial::backend::SerialConfig {
                baud: c.baud,
                link_timeout: std::time::Duration::from_millis(u64::from(c.link_timeout_ms)),
                ..stinger_serial::backend::SerialConfig::new(port)
            };
            Ok(Box::new(stinger_serial::backend::SerialBackend::new(
                config,
                robot_spec_for(c)?,
            )))
        }
    }
}

/// Starts an agent for a resolved configuration (the library entry point tests and tools use
/// to run an agent in-process).
pub async fn serve(c: &AgentConfig) -> anyhow::Result<Agent> {
    serve_with(c, None).await
}

/// What a program may put around the simulator backend before the agent drives it: the
/// end-to-end tests' own agent program (`stinger-tests`' `stinger-agent-under-test`) wraps it
/// to inject a fault into the simulated world; `stinger-agent` passes none.
pub type SimHook = Box<dyn FnOnce(SimBackend) -> Box<dyn Backend + Send> + Send>;

/// [`serve`], the simulator backend passed through `hook` first (ignored on serial).
pub async fn serve_with(c: &AgentConfig, hook: Option<SimHook>) -> anyhow::Result<Agent> {
    let (controller, backend) = match c.backend {
        BackendKind::Sim => {
            let placed = placed_for(c)?;
            let sim = sim_backend(c, &placed)?;
            let sim: Box<dyn Backend + Send> = match hook {
                Some(wrap) => wrap(sim),
                None => Box::new(sim),
            };
            (controller_placed(c, Some(&placed))?, with_holder(c, sim))
        }
        BackendKind::Serial => (controller_for(c)?, backend_for(c)?),
    };
    let session = open_session(c).await?;
    Ok(Agent::start(c, session, controller, backend).await?)
}

/// Opens the agent's session ([`open_robot_session`] with the configuration's Zenoh options).
pub async fn open_session(c: &AgentConfig) -> anyhow::Result<zenoh::Session> {
    open_robot_session(&zenoh_options(c)?, &c.id).await
}

async fn run_async(args: Args, hook: Option<SimHook>) -> anyhow::Result<()> {
    let config = args.resolve()?;
    let agent = serve_with(&config, hook).await?;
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
    main_with(std::env::args_os().collect(), None)
}

/// [`main`] over a given command line (the program's name first), the simulator backend passed
/// through `hook` ([`serve_with`]).
pub fn main_with(command_line: Vec<std::ffi::OsString>, hook: Option<SimHook>) -> ExitCode {
    run_program(|| async move {
        let args = match Args::from_command_line(command_line) {
            Ok(a) => a,
            Err(e) => e.exit(),
        };
        run_async(args, hook).await
    })
}

/// The simulator's scenario of a configuration: a file, else a built-in name
/// (`stinger_sim::resolve_scenario`).
pub fn scenario_for(c: &AgentConfig) -> anyhow::Result<stinger_sim::Scenario> {
    let name = c
        .scenario
        .as_deref()
        .unwrap_or(stinger_sim::DEFAULT_SCENARIO);
    Ok(stinger_sim::resolve_scenario(name)?.with_seed(c.seed))
}

/// The simulator's scenario placed (`[placement] mode = "plan"`: by the bracing planner, for
/// its default hole); an infeasible plan is an error with the planner's reason: nothing starts.
pub fn placed_for(c: &AgentConfig) -> anyhow::Result<Placed> {
    Ok(stinger_control::placement::resolve(&scenario_for(c)?)?)
}

fn sim_backend(c: &AgentConfig, placed: &Placed) -> anyhow::Result<SimBackend> {
    Ok(SimBackend::new(&placed.scenario, 1.0 / c.loop_hz)?)
}

fn sim_backend_for(c: &AgentConfig) -> anyhow::Result<Box<dyn Backend + Send>> {
    Ok(Box::new(sim_backend(c, &placed_for(c)?)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Args {
        Args::from_command_line(std::iter::once("stinger-agent").chain(args.iter().copied()))
            .unwrap()
    }

    #[test]
    fn a_planned_simulator_scenario_sets_the_brace_angles_and_thrust_capacity() {
        let example = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../sim-backend/scenarios/koutzi-plan.toml"
        );
        let c = parse(&["--scenario", example]).resolve().unwrap();
        let placed = placed_for(&c).unwrap();
        let plan = placed.plan.clone().unwrap();
        let controller = controller_placed(&c, Some(&placed)).unwrap();
        assert_eq!(controller.thrust_capacity_n(), Some(plan.thrust_capacity_n));
        assert_eq!(controller.config().open_angle_rad, plan.side_angles_rad);
        assert!(backend_for(&c).is_ok());
        // A section where no brace exists: nothing starts, the planner's reason says why.
        let dir = std::env::temp_dir().join(format!("stinger-cli-plan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("too-wide.toml");
        std::fs::write(
            &file,
            "name = \"too-wide\"\n[tunnel]\nshape = \"rectangle\"\nwidth_m = 5.0\nheight_m = 2.5\n[placement]\nmode = \"plan\"\n",
        )
        .unwrap();
        let c = parse(&["--scenario", file.to_str().unwrap()])
            .resolve()
            .unwrap();
        let e = backend_for(&c).err().expect("no backend without a brace");
        let why = e.to_string();
        assert!(why.contains("no brace"), "{why}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn no_flags_resolve_to_the_config_defaults() {
        assert_eq!(parse(&[]).resolve().unwrap(), AgentConfig::default());
    }

    #[test]
    fn a_remote_holder_is_required_for_release_and_waits_longer() {
        let world = parse(&[]).resolve().unwrap();
        let controller = controller_for(&world).unwrap();
        assert!(!controller.holder_required());
        assert_eq!(
            controller.config().handover.holder_timeout_s,
            HandOverConfig::default().holder_timeout_s
        );
        let mut backend = backend_for(&world).unwrap();
        assert!(!backend.take_holder_report(Default::default()));
        let remote = parse(&["--holder", "remote"]).resolve().unwrap();
        assert_eq!(remote.holder, HolderMode::Remote);
        let controller = controller_for(&remote).unwrap();
        assert!(controller.holder_required());
        assert_eq!(
            controller.config().handover.holder_timeout_s,
            REMOTE_HOLDER_TIMEOUT_S
        );
        let mut backend = backend_for(&remote).unwrap();
        assert!(backend.take_holder_report(Default::default()));
        assert!(backend.sim_world().is_some());
        // A time-out the controller configuration sets is kept.
        let dir = std::env::temp_dir().join(format!("stinger-cli-holder-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("controller.toml");
        std::fs::write(&file, "[handover]\nholder_timeout_s = 7.0\n").unwrap();
        let given = parse(&[
            "--holder",
            "remote",
            "--controller-config",
            file.to_str().unwrap(),
        ])
        .resolve()
        .unwrap();
        let controller = controller_for(&given).unwrap();
        assert_eq!(controller.config().handover.holder_timeout_s, 7.0);
        std::fs::remove_dir_all(&dir).ok();
        let e = Args::from_command_line(["stinger-agent", "--holder", "arm"]).unwrap_err();
        assert!(e.to_string().contains("world, remote"), "{e}");
        let e = Args::from_command_line(["stinger-agent", "--backend", "ros"]).unwrap_err();
        assert!(e.to_string().contains("sim, serial"), "{e}");
    }

    #[test]
    fn help_shows_the_defaults_the_agent_runs_with() {
        let help = Args::command().render_help().to_string();
        let d = AgentConfig::default();
        for (flag, value) in [
            ("--loop-hz", d.loop_hz.to_string()),
            ("--time-scale", d.time_scale.to_string()),
            ("--status-hz", d.status_hz.to_string()),
            ("--event-history", d.event_history.to_string()),
            ("--queries-per-s", d.queries_per_s.to_string()),
            ("--baud", d.baud.to_string()),
            ("--link-timeout-ms", d.link_timeout_ms.to_string()),
            ("--namespace", d.namespace.clone()),
            ("--backend", d.backend.name().to_string()),
            ("--mode", d.mode.clone()),
            ("--scenario", stinger_sim::DEFAULT_SCENARIO.to_string()),
            ("--holder", d.holder.name().to_string()),
        ] {
            // The flag's own line and its help's continuation lines, up to the next flag.
            let line: String = help
                .lines()
                .skip_while(|l| !l.trim_start().starts_with(flag))
                .enumerate()
                .take_while(|(i, l)| *i == 0 || !l.trim_start().starts_with('-'))
                .map(|(_, l)| l)
                .collect();
            assert!(
                line.contains(&format!("[default: {value}]")),
                "{flag}: help says {line:?}, the agent runs with {value}"
            );
        }
    }

    #[test]
    fn only_given_flags_override_the_file() {
        let dir = std::env::temp_dir().join(format!("stinger-cli-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("agent.toml");
        std::fs::write(
            &file,
            "loop_hz = 500.0\nstatus_hz = 2.0\nmode = \"client\"\n",
        )
        .unwrap();
        let path = file.to_str().unwrap();
        let c = parse(&["--config", path, "--status-hz", "10"])
            .resolve()
            .unwrap();
        assert_eq!(
            c.loop_hz, 500.0,
            "an absent flag must keep the file's value"
        );
        assert_eq!(c.mode, "client");
        assert_eq!(c.status_hz, 10.0, "a given flag wins, even at its default");
        let c = parse(&["--config", path, "--mode", "peer"])
            .resolve()
            .unwrap();
        assert_eq!(c.mode, "peer");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
