//! The deployment robot's wire: its verbs and their arguments (decoded by the contract's
//! rules), its status, and what it knows of the Stingers it handles.

use serde::{Deserialize, Serialize};
use stinger_proto::codec::{self, Format};
use stinger_proto::mission::{CancelArgs, GoalId, Phase};
use stinger_proto::wire::{NoArgs, RejectCode, Rejected, StatusReport, WORLD_HOLDER_ID};

use crate::robot::{args, parse_verb, refuse, PlacedPlan, RobotGoal};

/// The deployment robot's verbs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DeployerVerb {
    /// Drive to a station.
    Goto,
    /// Drive to a Stinger and grip it fully.
    Grip,
    /// Lift the gripped Stinger (stowed, bit still) onto the robot.
    Lift,
    /// Drive to a site, plan, place the carried Stinger and hold it.
    Place,
    /// Stop the running goal; the grip stays as it is.
    Abort,
    /// Stop every motion at once; the grip freezes.
    Estop,
    /// Leave `e_stop`.
    Reset,
    /// Cancel a running goal by id.
    Cancel,
}

impl DeployerVerb {
    /// Every verb.
    pub const ALL: [DeployerVerb; 8] = [
        DeployerVerb::Goto,
        DeployerVerb::Grip,
        DeployerVerb::Lift,
        DeployerVerb::Place,
        DeployerVerb::Abort,
        DeployerVerb::Estop,
        DeployerVerb::Reset,
        DeployerVerb::Cancel,
    ];

    /// The wire name (`cmd/{name}`).
    pub const fn name(self) -> &'static str {
        match self {
            DeployerVerb::Goto => "goto",
            DeployerVerb::Grip => "grip",
            DeployerVerb::Lift => "lift",
            DeployerVerb::Place => "place",
            DeployerVerb::Abort => "abort",
            DeployerVerb::Estop => "estop",
            DeployerVerb::Reset => "reset",
            DeployerVerb::Cancel => "cancel",
        }
    }

    /// The verb of a name, or `unknown_verb` naming the allowed ones.
    pub fn parse(name: &str) -> Result<DeployerVerb, Rejected> {
        parse_verb(name, &Self::ALL, Self::name)
    }
}

/// Arguments of `goto`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct GotoArgs {
    /// Where to, metres along the tunnel (0 to the mine's length).
    pub station_m: f64,
}

/// Arguments of `grip`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct GripArgs {
    /// The Stinger's id.
    pub stinger: String,
}

/// Arguments of `place`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct PlaceArgs {
    /// The mine's drill site id.
    pub site: String,
    /// The hole to plan for, metres (0 < depth <= [`MAX_HOLE_DEPTH_M`]); absent: the site's
    /// own. The planner judges that the rock gap plus this hole fits the drill's stroke, so a
    /// campaign sends the hole it will drill.
    #[serde(default)]
    pub depth_m: Option<f64>,
    /// The thrust to plan for, newtons (0 < thrust <= [`MAX_HOLE_THRUST_N`]); absent: the site's.
    #[serde(default)]
    pub thrust_n: Option<f64>,
    /// A pattern of holes drilled from the one brace: each hole's alignment from the body's up
    /// axis, radians, positive towards the left (at most [`MAX_HOLES`]); empty: one hole on the
    /// up axis. The planner checks each from the planned brace (`PlacedPlan::holes`).
    #[serde(default)]
    pub holes_rad: Vec<f64>,
}

/// Most holes a site's pattern may ask for (the campaign file's limit).
pub const MAX_HOLES: usize = 8;

/// Deepest hole a `place` may ask for, metres (the campaign file's limit).
pub const MAX_HOLE_DEPTH_M: f64 = 0.3;
/// Largest thrust a `place` may ask for, newtons (the campaign file's limit).
pub const MAX_HOLE_THRUST_N: f64 = 5000.0;

impl PlaceArgs {
    /// A place at `site` with the site's own hole.
    pub fn at(site: &str) -> Self {
        Self {
            site: site.to_string(),
            depth_m: None,
            thrust_n: None,
            holes_rad: Vec::new(),
        }
    }

    /// Refuses a hole out of range, naming the field and the range.
    pub fn check(&self) -> Result<(), Rejected> {
        let open_above_zero = |field: &str, v: Option<f64>, hi: f64| match v {
            Some(x) if !(x.is_finite() && x > 0.0 && x <= hi) => Err(refuse(
                RejectCode::OutOfRange,
                format!("{field} = {x} is out of range; allowed (0, {hi}]"),
            )),
            _ => Ok(()),
        };
        open_above_zero("depth_m", self.depth_m, MAX_HOLE_DEPTH_M)?;
        open_above_zero("thrust_n", self.thrust_n, MAX_HOLE_THRUST_N)?;
        if self.holes_rad.len() > MAX_HOLES {
            return Err(refuse(
                RejectCode::OutOfRange,
                format!(
                    "holes_rad has {} holes; allowed at most {MAX_HOLES}",
                    self.holes_rad.len()
                ),
            ));
        }
        let half_turn = std::f64::consts::FRAC_PI_2;
        for (i, a) in self.holes_rad.iter().enumerate() {
            if !(a.is_finite() && a.abs() <= half_turn) {
                return Err(refuse(
                    RejectCode::OutOfRange,
                    format!(
                        "holes_rad[{i}] = {a} is out of range; allowed -{half_turn:.4} ..= \
                         {half_turn:.4} (the Stinger's own alignment range is checked by the planner)"
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A command to the deployment robot.
#[derive(Debug, Clone, PartialEq)]
pub enum DeployerCommand {
    /// `goto`.
    Goto(GotoArgs),
    /// `grip`.
    Grip(GripArgs),
    /// `lift`.
    Lift,
    /// `place`.
    Place(PlaceArgs),
    /// `abort`.
    Abort,
    /// `estop`.
    Estop,
    /// `reset`.
    Reset,
    /// `cancel`.
    Cancel(CancelArgs),
}

impl DeployerCommand {
    /// Its verb.
    pub fn verb(&self) -> DeployerVerb {
        match self {
            DeployerCommand::Goto(_) => DeployerVerb::Goto,
            DeployerCommand::Grip(_) => DeployerVerb::Grip,
            DeployerCommand::Lift => DeployerVerb::Lift,
            DeployerCommand::Place(_) => DeployerVerb::Place,
            DeployerCommand::Abort => DeployerVerb::Abort,
            DeployerCommand::Estop => DeployerVerb::Estop,
            DeployerCommand::Reset => DeployerVerb::Reset,
            DeployerCommand::Cancel(_) => DeployerVerb::Cancel,
        }
    }

    /// Decodes the payload of `verb` (`estop` reads none, as a Stinger's).
    pub fn decode(verb: DeployerVerb, bytes: &[u8], format: Format) -> Result<Self, Rejected> {
        Ok(match verb {
            DeployerVerb::Goto => DeployerCommand::Goto(args(bytes, format)?),
            DeployerVerb::Grip => DeployerCommand::Grip(args(bytes, format)?),
            DeployerVerb::Place => DeployerCommand::Place(args(bytes, format)?),
            DeployerVerb::Cancel => DeployerCommand::Cancel(args(bytes, format)?),
            DeployerVerb::Estop => DeployerCommand::Estop,
            DeployerVerb::Lift | DeployerVerb::Abort | DeployerVerb::Reset => {
                args::<NoArgs>(bytes, format)?;
                match verb {
                    DeployerVerb::Lift => DeployerCommand::Lift,
                    DeployerVerb::Abort => DeployerCommand::Abort,
                    _ => DeployerCommand::Reset,
                }
            }
        })
    }

    /// The payload a client sends on `cmd/{verb}`.
    pub fn encode(&self, format: Format) -> Result<Vec<u8>, codec::CodecError> {
        match self {
            DeployerCommand::Goto(a) => codec::encode(a, format),
            DeployerCommand::Grip(a) => codec::encode(a, format),
            DeployerCommand::Place(a) => codec::encode(a, format),
            DeployerCommand::Cancel(a) => codec::encode(a, format),
            _ => codec::encode(&NoArgs {}, format),
        }
    }
}

/// A leg force above this counts as loaded: the Stinger's contact threshold.
pub const LOADED_LEG_N: f64 = 10.0;

/// What the deployment robot reads of a Stinger from its status before it grips or lifts it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StingerView {
    /// Its id.
    pub stinger: String,
    /// Its phase.
    pub phase: Phase,
    /// Its most loaded leg, newtons.
    pub max_leg_force_n: f64,
    /// Whether its bit spins.
    pub drill_spinning: bool,
    /// Where it stands along the tunnel, if a holder placed it (`status.station_m`).
    pub station_m: Option<f64>,
    /// The deployment robot that holds it now, if one does (`status.holder`: the holder the
    /// Stinger is bound to, which alone may report its grip, even at load 0 mid-hand-over or
    /// stale, until it lets go or leaves the network).
    #[serde(default)]
    pub held_by: Option<String>,
}

impl StingerView {
    /// The view of a status report (`station_m` is the Stinger's own, where it reports one).
    pub fn of(status: &StatusReport, station_m: Option<f64>) -> StingerView {
        StingerView {
            stinger: status.robot_id.clone(),
            phase: status.phase,
            max_leg_force_n: status
                .forces
                .leg_force_n
                .iter()
                .copied()
                .fold(0.0, f64::max),
            drill_spinning: status.drill_spinning,
            station_m,
            held_by: status
                .holder
                .as_ref()
                .filter(|h| h.holder_id != WORLD_HOLDER_ID)
                .map(|h| h.holder_id.clone()),
        }
    }

    /// Why it may not be lifted, if it may not: a leg out or loaded, or the bit turning.
    pub fn loaded(&self) -> Option<String> {
        if self.phase != Phase::Stowed {
            Some(format!(
                "{} is {} (legs out); lift only a stowed Stinger",
                self.stinger, self.phase
            ))
        } else if self.max_leg_force_n > LOADED_LEG_N {
            Some(format!(
                "{} has a leg loaded ({:.0} N > {LOADED_LEG_N} N)",
                self.stinger, self.max_leg_force_n
            ))
        } else if self.drill_spinning {
            Some(format!("{}'s drill is spinning", self.stinger))
        } else {
            None
        }
    }
}

/// The Stinger the deployment robot holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Holding {
    /// Its id.
    pub stinger: String,
    /// Lifted onto the robot (carried), or held in place in the tunnel.
    pub lifted: bool,
    /// Share of its weight the grip carries.
    pub load_fraction: f64,
    /// Where it was gripped or placed, metres.
    pub station_m: f64,
}

/// The deployment robot's status (`{ns}/deployer/{id}/status`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DeployerStatus {
    /// Wire contract version.
    pub wire_version: u32,
    /// Its id.
    pub robot_id: String,
    /// Publication counter.
    pub seq: u64,
    /// Model time, seconds.
    pub time_s: f64,
    /// `idle`, `driving`, `gripping`, `lifting`, `placing`, `holding`, `e_stop`.
    pub state: String,
    /// Model time the state began.
    pub state_since_s: f64,
    /// The current goal, or the last one.
    pub goal: Option<RobotGoal>,
    /// The mine it works in.
    pub mine: String,
    /// The digest of that mine's contents ([`crate::mine::Mine::digest`]): a campaign refuses
    /// to start against a deployer whose mine differs from its own.
    #[serde(default)]
    pub mine_digest: String,
    /// The arm it plans its placements with (absent from an older robot: the default arm).
    #[serde(default)]
    // A planner type: its schema is left open (the planner crate derives none).
    #[cfg_attr(feature = "schema", schemars(with = "serde_json::Value"))]
    pub arm: stinger_plan::DeployerArm,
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
    /// The Stinger it grips, if any.
    pub holding: Option<Holding>,
    /// The plan of its last placement.
    pub plan: Option<PlacedPlan>,
    /// The id of the running goal, if one runs.
    pub running_goal: Option<GoalId>,
    /// The zone stop that made the robot's stop, until its `reset` (`None`: none; its shell's).
    #[serde(default)]
    pub zone_stop: Option<stinger_proto::zone::Fence>,
}
