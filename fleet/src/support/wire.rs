//! The support robot's wire: its verbs and their arguments, its status, its stock, and what it
//! reads of each Stinger's status.

use serde::{Deserialize, Serialize};
use stinger_proto::codec::{self, Format};
use stinger_proto::fleet::{Need, Supply};
use stinger_proto::mission::{CancelArgs, GoalId};
use stinger_proto::wire::{NoArgs, Rejected};

use crate::robot::{args, parse_verb, RobotGoal};

/// The support robot's verbs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SupportVerb {
    /// Queue a refill or swap for a Stinger.
    Serve,
    /// Cancel the running job and every queued one.
    Abort,
    /// Stop at once; every job cancelled.
    Estop,
    /// Leave `e_stop`.
    Reset,
    /// Cancel one job (running or queued) by goal id.
    Cancel,
}

impl SupportVerb {
    /// Every verb.
    pub const ALL: [SupportVerb; 5] = [
        SupportVerb::Serve,
        SupportVerb::Abort,
        SupportVerb::Estop,
        SupportVerb::Reset,
        SupportVerb::Cancel,
    ];

    /// The wire name.
    pub const fn name(self) -> &'static str {
        match self {
            SupportVerb::Serve => "serve",
            SupportVerb::Abort => "abort",
            SupportVerb::Estop => "estop",
            SupportVerb::Reset => "reset",
            SupportVerb::Cancel => "cancel",
        }
    }

    /// The verb of a name, or `unknown_verb` naming the allowed ones.
    pub fn parse(name: &str) -> Result<SupportVerb, Rejected> {
        parse_verb(name, &Self::ALL, Self::name)
    }
}

/// Arguments of `serve`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ServeArgs {
    /// The Stinger's id.
    pub stinger: String,
    /// What to refill or swap (at least one).
    pub supplies: Vec<Supply>,
}

/// A command to the support robot.
#[derive(Debug, Clone, PartialEq)]
pub enum SupportCommand {
    /// `serve`.
    Serve(ServeArgs),
    /// `abort`.
    Abort,
    /// `estop`.
    Estop,
    /// `reset`.
    Reset,
    /// `cancel`.
    Cancel(CancelArgs),
}

impl SupportCommand {
    /// Its verb.
    pub fn verb(&self) -> SupportVerb {
        match self {
            SupportCommand::Serve(_) => SupportVerb::Serve,
            SupportCommand::Abort => SupportVerb::Abort,
            SupportCommand::Estop => SupportVerb::Estop,
            SupportCommand::Reset => SupportVerb::Reset,
            SupportCommand::Cancel(_) => SupportVerb::Cancel,
        }
    }

    /// Decodes the payload of `verb` (`estop` reads none).
    pub fn decode(verb: SupportVerb, bytes: &[u8], format: Format) -> Result<Self, Rejected> {
        Ok(match verb {
            SupportVerb::Serve => SupportCommand::Serve(args(bytes, format)?),
            SupportVerb::Cancel => SupportCommand::Cancel(args(bytes, format)?),
            SupportVerb::Estop => SupportCommand::Estop,
            SupportVerb::Abort | SupportVerb::Reset => {
                args::<NoArgs>(bytes, format)?;
                if verb == SupportVerb::Abort {
                    SupportCommand::Abort
                } else {
                    SupportCommand::Reset
                }
            }
        })
    }

    /// The payload a client sends on `cmd/{verb}`.
    pub fn encode(&self, format: Format) -> Result<Vec<u8>, codec::CodecError> {
        match self {
            SupportCommand::Serve(a) => codec::encode(a, format),
            SupportCommand::Cancel(a) => codec::encode(a, format),
            _ => codec::encode(&NoArgs {}, format),
        }
    }
}

/// What the support robot carries: whole units of each supply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Stock {
    /// Charged batteries.
    pub battery: u32,
    /// Drilling fluid refills.
    pub fluid: u32,
    /// Drill bits.
    pub bit: u32,
}

impl Default for Stock {
    fn default() -> Self {
        Stock {
            battery: 4,
            fluid: 4,
            bit: 4,
        }
    }
}

impl Stock {
    /// Units of `supply` left.
    pub fn of(&self, supply: Supply) -> u32 {
        match supply {
            Supply::Battery => self.battery,
            Supply::Fluid => self.fluid,
            Supply::Bit => self.bit,
            // Not carried: a deployment robot's grip.
            Supply::Hold => 0,
        }
    }

    /// Takes one unit of `supply`; false when none is left.
    pub fn take(&mut self, supply: Supply) -> bool {
        let n = match supply {
            Supply::Battery => &mut self.battery,
            Supply::Fluid => &mut self.fluid,
            Supply::Bit => &mut self.bit,
            Supply::Hold => return false,
        };
        if *n == 0 {
            return false;
        }
        *n -= 1;
        true
    }
}

/// A job queued or being served.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Job {
    /// Its goal id.
    pub goal_id: GoalId,
    /// The Stinger.
    pub stinger: String,
    /// What it brings.
    pub supplies: Vec<Supply>,
    /// Raised by the Stinger's status (true) or asked with `serve` (false).
    pub auto: bool,
}

/// What the support robot reads of one Stinger's status.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StingerNeeds {
    /// Its id.
    pub stinger: String,
    /// Where it stands, if known.
    pub station_m: Option<f64>,
    /// What it lacks (`status.needs`).
    pub needs: Vec<Need>,
}

/// The support robot's status (`{ns}/support/{id}/status`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SupportStatus {
    /// Wire contract version.
    pub wire_version: u32,
    /// Its id.
    pub robot_id: String,
    /// Publication counter.
    pub seq: u64,
    /// Model time, seconds.
    pub time_s: f64,
    /// `idle`, `driving`, `restocking`, `waiting`, `resupplying`, `e_stop`.
    pub state: String,
    /// Model time the state began.
    pub state_since_s: f64,
    /// The goal last accepted or ended.
    pub goal: Option<RobotGoal>,
    /// The mine it works in.
    pub mine: String,
    /// Position along the tunnel, metres.
    pub station_m: f64,
    /// Signed speed, m/s.
    pub speed_mps: f64,
    /// Where it drives to.
    pub target_station_m: Option<f64>,
    /// The lane zones it holds (`docs/fleet.md`, "Zone leases"; empty when it reserves none).
    #[serde(default)]
    pub zones_held: Vec<String>,
    /// True while it waits for the zones of its way before it starts.
    #[serde(default)]
    pub waiting_for_way: bool,
    /// Battery energy left, Wh.
    pub battery_wh: f64,
    /// The same as a share of full.
    pub battery_fraction: f64,
    /// Metres driven.
    pub odometer_m: f64,
    /// What it carries.
    pub stock: Stock,
    /// The job being served.
    pub serving: Option<Job>,
    /// Jobs waiting, in order of arrival.
    pub queue: Vec<Job>,
    /// Jobs served to the end.
    pub served: u64,
    /// Whether it serves the needs in Stingers' status by itself.
    pub auto_serve: bool,
    /// The zone stop that made the robot's stop, until its `reset` (`None`: none; its shell's).
    #[serde(default)]
    pub zone_stop: Option<stinger_proto::zone::Fence>,
}
