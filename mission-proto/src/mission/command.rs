//! Commands, their arguments and verbs, and why one is refused.

use serde::{Deserialize, Serialize};

use super::{GoalId, Phase};

/// Arguments of `open`: side joint angle targets, or the configured ones when absent.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct OpenArgs {
    /// Target angle of each side joint, indexed by `Side`; `None` uses the configuration.
    #[serde(default)]
    pub side_angle_target_rad: Option<[f64; 2]>,
}

/// Arguments of `brace`: as `open` (used when bracing from `Stowed`, which opens first), and
/// the drill thrust this brace can take.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct BraceArgs {
    /// Target angle of each side joint, indexed by `Side`; `None` uses the configuration.
    #[serde(default)]
    pub side_angle_target_rad: Option<[f64; 2]>,
    /// The drill thrust this brace can take (the planner's statics, > 0): drilling is regulated
    /// below it until the next brace; `None` keeps the agent's configured capacity (or lets the
    /// controller estimate it from the measured leg forces).
    #[serde(default)]
    pub thrust_capacity_n: Option<f64>,
}

/// Arguments of `drill`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct DrillArgs {
    /// Depth to drill into the rock.
    pub depth_m: f64,
    /// Axial thrust to hold on the bit while drilling.
    pub thrust_n: f64,
    /// Alignment joint angle from the up axis; `None` keeps the drill on the up axis.
    #[serde(default)]
    pub align_rad: Option<f64>,
}

/// Arguments of `cancel`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct CancelArgs {
    /// The goal to cancel.
    pub goal_id: GoalId,
}

/// A command to the controller, as a person, a script or another robot sends it. The fleet's
/// reports to the robot (`holder`, `resupply`: [`crate::fleet::HolderArgs`],
/// [`crate::fleet::ResupplyArgs`]) are verbs on the wire but not commands of this enum: they
/// carry names, so they go through their own calls (`codec::VerbRequest`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "verb", content = "args")]
pub enum Command {
    /// Open the side legs to their target angles.
    Open(OpenArgs),
    /// Brace against the rock (opens first from `Stowed`).
    Brace(BraceArgs),
    /// Drill a hole from `Braced`, returning to `Braced`.
    Drill(DrillArgs),
    /// Retract the legs and fold the side legs, back to `Stowed`.
    Release,
    /// Stop the running goal and settle in a safe phase.
    Abort,
    /// Emergency stop: every motor stopped at once.
    Estop,
    /// Leave `EStop` or `Fault` (only once the fault's cause is gone).
    Reset,
    /// Cancel a running goal by id.
    Cancel(CancelArgs),
}

impl Command {
    /// The command's verb.
    pub const fn verb(&self) -> Verb {
        match self {
            Command::Open(_) => Verb::Open,
            Command::Brace(_) => Verb::Brace,
            Command::Drill(_) => Verb::Drill,
            Command::Release => Verb::Release,
            Command::Abort => Verb::Abort,
            Command::Estop => Verb::Estop,
            Command::Reset => Verb::Reset,
            Command::Cancel(_) => Verb::Cancel,
        }
    }
}

/// Machine-readable class of a refused command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum RejectionCode {
    /// The command is not valid in the current phase.
    WrongPhase,
    /// An argument is outside its allowed range.
    InvalidArgument,
    /// `reset` was sent while the fault's cause is still present.
    FaultPersists,
    /// `cancel` named a goal that is not running.
    UnknownGoal,
    /// `release` while a leg is out or loaded and no holder reports a full grip: retracting
    /// would drop the robot.
    NotHeld,
    /// A zone stop holds the robot (`reset` waits for the zone's clear).
    ZoneStopped,
}

/// Why a command was refused; nothing changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Rejection {
    /// Machine-readable class.
    pub code: RejectionCode,
    /// The phase the controller was in.
    pub phase: Phase,
    /// Human-readable reason, naming the phase, field or value concerned.
    pub reason: String,
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "refused in phase {}: {}", self.phase, self.reason)
    }
}

impl std::error::Error for Rejection {}

/// The verb of a command, as used in key expressions (`cmd/{verb}`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Verb {
    /// `open`.
    Open,
    /// `brace`.
    Brace,
    /// `drill`.
    Drill,
    /// `release`.
    Release,
    /// `abort`.
    Abort,
    /// `estop`.
    Estop,
    /// `reset`.
    Reset,
    /// `cancel`.
    Cancel,
    /// `holder`: the holder (deployment robot) reports how much of the robot it carries.
    Holder,
    /// `resupply`: a support robot announces a refill or swap.
    Resupply,
}

impl Verb {
    /// Every verb.
    pub const ALL: [Verb; 10] = [
        Verb::Open,
        Verb::Brace,
        Verb::Drill,
        Verb::Release,
        Verb::Abort,
        Verb::Estop,
        Verb::Reset,
        Verb::Cancel,
        Verb::Holder,
        Verb::Resupply,
    ];

    /// The snake_case name.
    pub const fn name(self) -> &'static str {
        match self {
            Verb::Open => "open",
            Verb::Brace => "brace",
            Verb::Drill => "drill",
            Verb::Release => "release",
            Verb::Abort => "abort",
            Verb::Estop => "estop",
            Verb::Reset => "reset",
            Verb::Cancel => "cancel",
            Verb::Holder => "holder",
            Verb::Resupply => "resupply",
        }
    }
}

/// Parses a verb from its name, naming the allowed ones when it is not a verb.
pub fn parse_verb(name: &str) -> Result<Verb, String> {
    Verb::ALL
        .into_iter()
        .find(|v| v.name() == name)
        .ok_or_else(|| {
            let names: Vec<_> = Verb::ALL.iter().map(|v| v.name()).collect();
            format!("unknown verb {name:?}; allowed {}", names.join(", "))
        })
}

impl std::fmt::Display for Verb {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
