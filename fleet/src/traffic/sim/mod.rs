//! [`simulate`]: a campaign's traffic as discrete events. Deployers carry Stingers from the
//! depot (or from the site where they are braced) to sites, hold them through the hand-over and
//! leave them braced; support robots drive to Stingers that raised a need; every move follows
//! the rules of [`super::rules`] (in [`Mode::Traffic`]) or none (in [`Mode::Free`], the
//! no-traffic reference). Durations are inputs ([`SimTimes`]); travel is [`super::trip::Trip`].
//!
//! The schedule knows braced Stingers block the lane: on each side of the depot the farthest
//! site left is drilled first, so a Stinger is never set down between the depot and a site
//! still to drill; a Stinger is moved only from where a deployer reaches it; a placement waits
//! while another robot is beyond it or a Stinger beyond it waits for its support robot.
//!
//! - `world`: the state and the event loop; `acts`: what each act leads to, and the dispatch
//!   of idle robots; `choose`: which work a free robot takes; `moves`: a drive granted and
//!   tracked; `record`: reservations and waits
//!   as held, and the report.

mod acts;
mod choose;
mod moves;
mod record;
mod world;

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::campaign::{Assignment, Campaign, SiteRef};
use crate::drive::DriveSpec;
use crate::mine::Mine;

/// Whether the rules apply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Zones, reservations, blocks: the one-lane drift.
    Traffic,
    /// Robots pass each other and braced Stingers anywhere (the reference: the same schedule
    /// without traffic).
    Free,
}

/// How long each act takes, seconds (inputs, not measured: the deployer's and support
/// robot's defaults where they have one, assumed figures for the Stinger's brace and drill).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimTimes {
    /// The deployer closes its gripper (its `grip_s`, 2).
    pub grip_s: f64,
    /// A braced Stinger retracts into the grip (assumed 30).
    pub release_s: f64,
    /// The deployer lifts it on board (its `lift_s`, 3).
    pub lift_s: f64,
    /// The deployer sets it down at a site (its `set_down_s`, 3).
    pub set_down_s: f64,
    /// Open, brace and hand-over, the deployer holding (assumed 60).
    pub brace_s: f64,
    /// Drilling a site's holes, the Stinger on its own (assumed 240).
    pub drill_s: f64,
    /// The support robot swaps a supply (its `swap_s`, 10).
    pub swap_s: f64,
}

impl Default for SimTimes {
    fn default() -> Self {
        SimTimes {
            grip_s: 2.0,
            release_s: 30.0,
            lift_s: 3.0,
            set_down_s: 3.0,
            brace_s: 60.0,
            drill_s: 240.0,
            swap_s: 10.0,
        }
    }
}

/// What the simulation is asked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimSpec {
    /// Rules or none.
    pub mode: Mode,
    /// Every mobile robot's drive (the fleet's default: 0.5 m/s, 0.5 m/s^2).
    pub drive: DriveSpec,
    /// Durations.
    pub times: SimTimes,
    /// How far from a Stinger a robot stands to work at it, towards the depot, metres (1).
    pub standoff_m: f64,
    /// Closest two Stingers are braced, metres (1.5).
    pub spacing_m: f64,
    /// A Stinger raises a need every this many sites drilled (0: never; only with support
    /// robots).
    pub needs_every_sites: u32,
    /// The most events before the run is given up (a guard, reported as an error).
    pub max_events: usize,
}

impl Default for SimSpec {
    fn default() -> Self {
        SimSpec {
            mode: Mode::Traffic,
            drive: DriveSpec::default(),
            times: SimTimes::default(),
            standoff_m: 1.0,
            spacing_m: 1.5,
            needs_every_sites: 2,
            max_events: 1_000_000,
        }
    }
}

/// The robots and sites a simulation runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimFleet {
    /// Stingers, all at the depot at the start.
    pub stingers: Vec<String>,
    /// Deployment robots, at the depot.
    pub deployers: Vec<String>,
    /// Support robots, at the depot.
    pub support: Vec<String>,
    /// The sites, in the campaign's order.
    pub sites: Vec<SiteRef>,
    /// Who drills which site.
    pub assignment: Assignment,
}

impl SimFleet {
    /// The robots and sites of a campaign.
    pub fn of_campaign(c: &Campaign) -> SimFleet {
        SimFleet {
            stingers: c.robots.stingers.clone(),
            deployers: c.robots.deployers.clone(),
            support: c.robots.support.clone(),
            sites: c.sites.clone(),
            assignment: c.assignment.clone(),
        }
    }
}

/// From `time_s` the robot is at `station_m` in `place` (a zone's or refuge's name); between
/// two points it drives straight from one to the other, within one place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TrackPoint {
    /// Seconds.
    pub time_s: f64,
    /// Metres.
    pub station_m: f64,
    /// The zone or refuge.
    pub place: String,
}

/// A reservation held: a zone, or a place in a refuge (`"{refuge} place"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct HoldSpan {
    /// Who held it.
    pub robot: String,
    /// What.
    pub resource: String,
    /// From, seconds.
    pub from_s: f64,
    /// To, seconds.
    pub to_s: f64,
}

/// A wait for a grant, with its reason.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WaitSpan {
    /// Who waited.
    pub robot: String,
    /// Where, metres.
    pub station_m: f64,
    /// From, seconds.
    pub from_s: f64,
    /// To, seconds.
    pub to_s: f64,
    /// Why (the reason when the wait began).
    pub reason: String,
}

/// A Stinger braced across the lane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct BlockSpan {
    /// The Stinger.
    pub stinger: String,
    /// Where, metres.
    pub station_m: f64,
    /// From its set-down, seconds.
    pub from_s: f64,
    /// To the end of its lift; `None`: still braced at the end.
    pub to_s: Option<f64>,
}

/// How a site ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SiteEnd {
    /// Drilled.
    Drilled,
    /// Never reached, and why.
    NotReached {
        /// Why.
        reason: String,
    },
}

/// One site's run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SiteRun {
    /// The site.
    pub site: String,
    /// Where, metres.
    pub station_m: f64,
    /// The Stinger that drilled it.
    pub stinger: Option<String>,
    /// The deployer that placed it.
    pub deployer: Option<String>,
    /// When the Stinger was set down, seconds.
    pub placed_s: Option<f64>,
    /// When its drilling ended, seconds.
    pub drilled_s: Option<f64>,
    /// How it ended.
    pub outcome: SiteEnd,
}

/// A need a support robot served (or not).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NeedRun {
    /// The Stinger.
    pub stinger: String,
    /// Raised, seconds.
    pub raised_s: f64,
    /// Served, seconds, by whom.
    pub served: Option<(f64, String)>,
    /// Why it was not served, if it was not.
    pub unserved: Option<String>,
}

/// What a simulation yields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimReport {
    /// Rules or none.
    pub mode: Mode,
    /// When the last thing ended, seconds.
    pub end_s: f64,
    /// Each mobile robot's track.
    pub tracks: BTreeMap<String, Vec<TrackPoint>>,
    /// The reservations as held.
    pub holds: Vec<HoldSpan>,
    /// The waits for grants.
    pub waits: Vec<WaitSpan>,
    /// The braced Stingers.
    pub blocks: Vec<BlockSpan>,
    /// Each site, in the campaign's order.
    pub sites: Vec<SiteRun>,
    /// The needs raised.
    pub needs: Vec<NeedRun>,
    /// Robots left waiting when nothing else could happen (a deadlock: never expected).
    pub deadlock: Vec<String>,
    /// Events processed.
    pub events: usize,
}

impl SimReport {
    /// Total seconds each robot waited for grants.
    pub fn waited_s(&self) -> BTreeMap<String, f64> {
        let mut out = BTreeMap::new();
        for w in &self.waits {
            *out.entry(w.robot.clone()).or_insert(0.0) += w.to_s - w.from_s;
        }
        out
    }
}

/// Why a simulation could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// An input is out of range.
    #[error("traffic simulation: {field} = {value} is not allowed; {allowed}")]
    Invalid {
        /// The field.
        field: String,
        /// Its value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// The run went past `max_events`.
    #[error("traffic simulation: more than {0} events; given up")]
    TooLong(usize),
}

fn check_spec(spec: &SimSpec, fleet: &SimFleet, mine: &Mine) -> Result<(), SimError> {
    let bad = |field: &str, value: String, allowed: &str| SimError::Invalid {
        field: field.into(),
        value,
        allowed: allowed.into(),
    };
    spec.drive
        .validate()
        .map_err(|e| bad("drive", e, "DriveSpec's ranges"))?;
    let t = &spec.times;
    for (name, v) in [
        ("times.grip_s", t.grip_s),
        ("times.release_s", t.release_s),
        ("times.lift_s", t.lift_s),
        ("times.set_down_s", t.set_down_s),
        ("times.brace_s", t.brace_s),
        ("times.drill_s", t.drill_s),
        ("times.swap_s", t.swap_s),
    ] {
        if !(v.is_finite() && (0.0..=1e6).contains(&v)) {
            return Err(bad(name, v.to_string(), "[0, 1e6] seconds"));
        }
    }
    if !(spec.standoff_m.is_finite() && (0.1..=10.0).contains(&spec.standoff_m)) {
        return Err(bad(
            "standoff_m",
            spec.standoff_m.to_string(),
            "[0.1, 10] m",
        ));
    }
    if !(spec.spacing_m.is_finite() && (0.0..=100.0).contains(&spec.spacing_m)) {
        return Err(bad("spacing_m", spec.spacing_m.to_string(), "[0, 100] m"));
    }
    for (i, s) in fleet.sites.iter().enumerate() {
        if !(s.station_m.is_finite() && (0.0..=mine.length_m).contains(&s.station_m)) {
            return Err(bad(
                &format!("sites[{i}].station_m"),
                s.station_m.to_string(),
                &format!("[0, {}] m (the drift)", mine.length_m),
            ));
        }
    }
    if fleet.stingers.is_empty() || fleet.deployers.is_empty() {
        return Err(bad(
            "fleet",
            format!(
                "{} stingers, {} deployers",
                fleet.stingers.len(),
                fleet.deployers.len()
            ),
            "at least one Stinger and one deployer",
        ));
    }
    Ok(())
}

/// Runs `fleet`'s campaign in `mine` by `spec`: every robot at the depot at time 0.
pub fn simulate(mine: &Mine, fleet: &SimFleet, spec: &SimSpec) -> Result<SimReport, SimError> {
    check_spec(spec, fleet, mine)?;
    let mut w = world::World::new(mine, fleet, spec);
    w.run()?;
    Ok(w.into_report())
}
