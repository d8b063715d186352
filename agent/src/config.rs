//! [`AgentConfig`]: everything the agent is started with. Every flag of `stinger-agent` has a key
//! of the same name (dashes as underscores) in the TOML file given with `--config`; flags win
//! over the file, the file over the defaults. Unknown keys are refused.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use stinger_proto::keys::{self, KeyError};

/// Why a configuration was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AgentConfigError {
    /// The TOML file could not be read or parsed (syntax, wrong type, unknown key).
    #[error("agent config {path}: {detail}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        detail: String,
    },
    /// The id or the namespace is not a valid key chunk.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// A number is outside its allowed range.
    #[error("agent config: {field} = {value} is out of range; allowed {allowed}")]
    OutOfRange {
        /// The key.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// A value is not one of the allowed words.
    #[error("agent config: {field} = {value:?} is not allowed; allowed {allowed}")]
    BadValue {
        /// The key.
        field: &'static str,
        /// The value given.
        value: String,
        /// The allowed values.
        allowed: &'static str,
    },
}

/// The fastest wall-clock tick of the control loop; faster control rates batch steps per tick.
pub const MAX_TICK_HZ: f64 = 250.0;

/// Which robot the agent drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum BackendKind {
    /// The internal dynamics simulator.
    #[default]
    Sim,
    /// The Arduino over USB serial (protocol v1, `docs/serial-protocol.md`).
    Serial,
}

impl BackendKind {
    /// The name used in flags, files and status.
    pub const fn name(self) -> &'static str {
        match self {
            BackendKind::Sim => "sim",
            BackendKind::Serial => "serial",
        }
    }
}

/// Who reports the robot's holder (the deployment robot's grip) to the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum HolderMode {
    /// The backend's own: on the simulator, the simulated world's grip follows the
    /// controller's requests by itself (a robot alone, the README mission); a serial robot has
    /// none.
    #[default]
    World,
    /// A deployment robot over `cmd/holder` (the fleet): the controller's report is the latest
    /// one it sent, the simulated world's grip changes only through `sim/.../grip`, and
    /// `release` is refused `not_held` unless it reports a full grip.
    Remote,
}

impl HolderMode {
    /// The name used in flags and files.
    pub const fn name(self) -> &'static str {
        match self {
            HolderMode::World => "world",
            HolderMode::Remote => "remote",
        }
    }
}

/// The hand-over's holder time-out with a remote holder where the controller configuration
/// keeps the default (3 s): a report crosses the network twice (event out, `sim/grip` and
/// `cmd/holder` back), a few milliseconds of wall clock that are tenths of a second of mission
/// time at `--time-scale` 50, and a real arm takes its time to ease.
pub const REMOTE_HOLDER_TIMEOUT_S: f64 = 30.0;

/// The agent's configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentConfig {
    /// The robot's id (a key chunk).
    pub id: String,
    /// The fleet namespace.
    pub namespace: String,
    /// Simulator or serial.
    pub backend: BackendKind,
    /// The simulator's scenario: a built-in name or a file; `None` is the paper scenario.
    pub scenario: Option<String>,
    /// The serial backend's port, e.g. `/dev/ttyACM0`.
    pub port: Option<String>,
    /// The serial backend's baud rate (8N1).
    pub baud: u32,
    /// The serial backend declares the link lost after this long without telemetry, ms (the
    /// robot sends 200 Hz; a firmware simulated on a shared machine may stall longer).
    pub link_timeout_ms: u32,
    /// Seed of the simulator's noise.
    pub seed: u64,
    /// Zenoh mode: `peer`, `client` or `router`.
    pub mode: String,
    /// Endpoints to listen on.
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// A Zenoh json5 configuration file (secure mode, access control).
    pub zenoh_config: Option<PathBuf>,
    /// Turn off multicast scouting and gossip (explicit endpoints only).
    pub no_scouting: bool,
    /// Control rate, in backend time (the simulator steps once per control step). The wall-clock
    /// tick runs at this rate up to 250 Hz; faster loops, and time scales above 1, run several
    /// control steps per tick.
    pub loop_hz: f64,
    /// The simulator runs this many times faster than real time.
    pub time_scale: f64,
    /// Status publication rate, wall clock.
    pub status_hz: f64,
    /// Events kept for late joiners.
    pub event_history: usize,
    /// Queries a second each queryable answers before it sheds the rest `busy`
    /// (`docs/zenoh-interface.md`, "Shedding").
    pub queries_per_s: f64,
    /// Robot description (TOML), `None` for the paper's robot.
    pub robot_spec: Option<PathBuf>,
    /// Controller thresholds (TOML), `None` for the defaults.
    pub controller_config: Option<PathBuf>,
    /// Who reports the holder: `world` (the backend's own) or `remote` (`cmd/holder`).
    pub holder: HolderMode,
}

impl Default for AgentConfig {
    fn default() -> Self {
        Self {
            id: keys::DEFAULT_ROBOT_ID.into(),
            namespace: keys::DEFAULT_NAMESPACE.into(),
            backend: BackendKind::Sim,
            scenario: None,
            port: None,
            baud: stinger_proto::serial::DEFAULT_BAUD,
            link_timeout_ms: 100,
            seed: 1,
            mode: "peer".into(),
            listen: Vec::new(),
            connect: Vec::new(),
            zenoh_config: None,
            no_scouting: false,
            loop_hz: 1000.0,
            time_scale: 1.0,
            status_hz: 10.0,
            event_history: 256,
            queries_per_s: stinger_node::shed::QUERIES_PER_S,
            robot_spec: None,
            controller_config: None,
            holder: HolderMode::World,
        }
    }
}

fn range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<(), AgentConfigError> {
    stinger_proto::range::within(value, lo, hi).map_err(|_| AgentConfigError::OutOfRange {
        field,
        value,
        allowed,
    })
}

impl AgentConfig {
    /// Reads a configuration from TOML text (missing keys take the defaults) and validates it.
    pub fn from_toml_str(text: &str, path: &str) -> Result<Self, AgentConfigError> {
        let config: AgentConfig = toml::from_str(text).map_err(|e| AgentConfigError::File {
            path: path.to_string(),
            detail: e.to_string(),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and validates a TOML file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, AgentConfigError> {
        let shown = path.display().to_string();
        let text =
            stinger_sim::input::read_bounded(path, stinger_sim::input::MAX_CONFIG_FILE_BYTES)
                .map_err(|e| AgentConfigError::File {
                    path: shown.clone(),
                    detail: e.to_string(),
                })?;
        Self::from_toml_str(&text, &shown)
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), AgentConfigError> {
        keys::validate_id(&self.id)?;
        keys::validate_namespace(&self.namespace)?;
        if !matches!(self.mode.as_str(), "peer" | "client" | "router") {
            return Err(AgentConfigError::BadValue {
                field: "mode",
                value: self.mode.clone(),
                allowed: "peer, client, router",
            });
        }
        // The simulator's contact model takes steps of at most 10 ms.
        range("loop_hz", self.loop_hz, 100.0, 10_000.0, "[100, 10000]")?;
        range("time_scale", self.time_scale, 0.01, 1000.0, "[0.01, 1000]")?;
        range("status_hz", self.status_hz, 0.1, 100.0, "[0.1, 100]")?;
        range(
            "baud",
            f64::from(self.baud),
            1200.0,
            4_000_000.0,
            "[1200, 4000000]",
        )?;
        range(
            "link_timeout_ms",
            f64::from(self.link_timeout_ms),
            20.0,
            5000.0,
            "[20, 5000]",
        )?;
        if self.backend == BackendKind::Serial {
            if self.port.as_deref().is_none_or(str::is_empty) {
                return Err(AgentConfigError::BadValue {
                    field: "port",
                    value: String::new(),
                    allowed: "a serial port path for --backend serial, e.g. /dev/ttyACM0",
                });
            }
            // The robot's own clock paces a serial robot; only the simulator can run faster.
            if self.time_scale != 1.0 {
                return Err(AgentConfigError::OutOfRange {
                    field: "time_scale",
                    value: self.time_scale,
                    allowed: "1 with --backend serial (the robot's clock paces it)",
                });
            }
        }
        range(
            "event_history",
            self.event_history as f64,
            1.0,
            100_000.0,
            "[1, 100000]",
        )?;
        range(
            "queries_per_s",
            self.queries_per_s,
            1.0,
            100_000.0,
            "[1, 100000]",
        )?;
        Ok(())
    }

    /// Wall-clock ticks per second of the control loop.
    pub fn tick_hz(&self) -> f64 {
        self.loop_hz.min(MAX_TICK_HZ)
    }

    /// Control steps per wall-clock tick (fractional steps carry over to the next tick).
    pub fn steps_per_tick(&self) -> f64 {
        self.loop_hz * self.time_scale / self.tick_hz()
    }

    /// How often the loop wakes while the robot rests (the simulator only, at the status rate:
    /// the status cell then changes as often as it is published; `None` on hardware, whose
    /// frames and watchdog want every poll).
    pub fn rest_hz(&self) -> Option<f64> {
        (self.backend == BackendKind::Sim).then_some(self.status_hz)
    }

    /// How the live loop paces the stepper: the simulator on the wall clock (scaled), the
    /// hardware once per poll, its frames bringing their own time.
    pub fn pacing(&self) -> stinger_control::Pacing {
        match self.backend {
            BackendKind::Sim => stinger_control::Pacing::WallClock {
                tick_hz: self.tick_hz(),
                steps_per_tick: self.steps_per_tick(),
            },
            BackendKind::Serial => stinger_control::Pacing::PerFrame {
                poll_hz: self.tick_hz(),
            },
        }
    }
}

impl From<AgentConfigError> for stinger_node::ServiceError {
    fn from(e: AgentConfigError) -> Self {
        stinger_node::ServiceError::Config(e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_keys_match_flags_and_typos_are_refused() {
        let c = AgentConfig::from_toml_str(
            "id = \"s7\"\nnamespace = \"mine/a\"\ntime_scale = 20.0\nconnect = [\"tcp/127.0.0.1:7447\"]\n",
            "t.toml",
        )
        .unwrap();
        assert_eq!(c.id, "s7");
        assert_eq!(c.time_scale, 20.0);
        assert_eq!(c.loop_hz, AgentConfig::default().loop_hz);
        assert_eq!(c.holder, HolderMode::World);
        let c = AgentConfig::from_toml_str("holder = \"remote\"\n", "t.toml").unwrap();
        assert_eq!(c.holder, HolderMode::Remote);
        let e = AgentConfig::from_toml_str("holder = \"arm\"\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("arm"), "{e}");
        let e = AgentConfig::from_toml_str("time_scael = 2.0\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("time_scael"), "{e}");
    }

    #[test]
    fn out_of_range_values_name_field_value_and_range() {
        let e = AgentConfig::from_toml_str("loop_hz = 0.0\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("loop_hz = 0"), "{e}");
        assert!(e.to_string().contains("[100, 10000]"), "{e}");
        let e = AgentConfig::from_toml_str("id = \"a/b\"\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("a/b"), "{e}");
        let e = AgentConfig::from_toml_str("mode = \"mesh\"\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("mesh"), "{e}");
    }
}
