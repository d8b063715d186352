//! The messages of wire contract v1: command requests and replies, the status report, events and
//! the config and workspace answers. Every payload is a struct with named fields (so Python's
//! `msgpack` sees dicts); requests refuse unknown fields, because a typo must never fall back
//! silently to a default on a drilling robot.
//!
//! Phases travel as the controller's phase names (`snake_case` strings), so a client needs no
//! knowledge of the controller's internals and a new phase does not break old clients.

use serde::{Deserialize, Serialize};

use crate::fleet::{Need, Supply};
use crate::mission::{EventKind, FaultReason, GoalId, GoalOutcome, Phase, Verb};
pub use crate::reject::{RejectCode, Rejected};
use crate::{Consumables, RobotSpec, SensorFrame};

/// Version of the wire contract, carried in status and config.
pub const WIRE_VERSION: u32 = 1;

/// Parses a verb from its name (kept here too: the wire's callers look for it here).
pub use crate::mission::parse_verb;

/// The payload of a verb that takes no arguments: an empty map (or an empty payload).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct NoArgs {}

/// The reply to a command: accepted with a goal id (sent as an ok reply), or rejected (sent as
/// an error reply).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "result", rename_all = "snake_case")]
pub enum CommandReply {
    /// The command was accepted; a goal's progress follows on `events` and `status`.
    Accepted {
        /// The new goal's id, for commands that run over time (open, brace, drill, release);
        /// `None` for those that act at once (abort, estop, reset, cancel, holder, resupply).
        goal_id: Option<GoalId>,
        /// The verb accepted.
        verb: Verb,
    },
    /// The command was refused and nothing changed.
    Rejected {
        /// What kind of refusal.
        code: RejectCode,
        /// What exactly was wrong.
        reason: String,
    },
}

impl From<Rejected> for CommandReply {
    fn from(r: Rejected) -> Self {
        CommandReply::Rejected {
            code: r.code,
            reason: r.reason,
        }
    }
}

/// Where a goal stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum GoalState {
    /// Being carried out.
    Active,
    /// Reached its end.
    Succeeded,
    /// Ended early for safety, the robot in a safe state (drill halted at the limit).
    Halted,
    /// Ended by cancel, abort or estop.
    Cancelled,
    /// Ended by a fault.
    Failed,
}

impl GoalState {
    /// The state a goal ends in for a controller outcome.
    pub fn of_outcome(outcome: &GoalOutcome) -> Self {
        match outcome {
            GoalOutcome::Succeeded => GoalState::Succeeded,
            GoalOutcome::Halted { .. } => GoalState::Halted,
            GoalOutcome::Failed { .. } => GoalState::Failed,
            GoalOutcome::Cancelled => GoalState::Cancelled,
        }
    }

    /// The `snake_case` name used on the wire.
    pub const fn name(self) -> &'static str {
        match self {
            GoalState::Active => "active",
            GoalState::Succeeded => "succeeded",
            GoalState::Halted => "halted",
            GoalState::Cancelled => "cancelled",
            GoalState::Failed => "failed",
        }
    }

    /// True once the goal will not change any more.
    pub fn is_final(self) -> bool {
        self != GoalState::Active
    }
}

/// A goal and where it stands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GoalStatus {
    /// The goal's id.
    pub goal_id: GoalId,
    /// The verb that started it.
    pub verb: Verb,
    /// Where it stands.
    pub state: GoalState,
    /// How it ended, once it has.
    pub outcome: Option<GoalOutcome>,
    /// Why it ended, for people; empty while active.
    pub message: String,
}

impl GoalStatus {
    /// A goal just accepted.
    pub fn accepted(goal_id: GoalId, verb: Verb) -> Self {
        GoalStatus {
            goal_id,
            verb,
            state: GoalState::Active,
            outcome: None,
            message: String::new(),
        }
    }

    /// A goal that ended with `outcome` (what the robot's status says of it from then on).
    pub fn finished(goal_id: GoalId, verb: Verb, outcome: GoalOutcome) -> Self {
        GoalStatus {
            goal_id,
            verb,
            state: GoalState::of_outcome(&outcome),
            outcome: Some(outcome),
            message: outcome.to_string(),
        }
    }
}

/// Joint positions.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Joints {
    /// Each leg's length, indexed central, left, right.
    pub leg_length_m: [f64; 3],
    /// Side joint angles, indexed left, right.
    pub side_angle_rad: [f64; 2],
    /// Drill alignment joint angle.
    pub drill_align_rad: f64,
    /// Drill extension.
    pub drill_extension_m: f64,
}

/// Forces measured at the tips and the bit.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Forces {
    /// Axial force at each leg tip, compression positive, indexed central, left, right.
    pub leg_force_n: [f64; 3],
    /// Axial force on the bit.
    pub bit_force_n: f64,
}

/// Health of the agent's link to its backend and of its control loop.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LinkHealth {
    /// Backend kind (`sim`, `serial`).
    pub backend: String,
    /// Whether the backend answers.
    pub connected: bool,
    /// Control steps run since start.
    pub steps: u64,
    /// Wall-clock ticks that started late by more than one period.
    pub overruns: u64,
    /// Wall-clock period of the control ticks over the last second: median.
    pub period_p50_s: f64,
    /// 99th percentile of the same.
    pub period_p99_s: f64,
    /// Longest of the same.
    pub period_max_s: f64,
    /// What crossed the backend's wire (all zero for the simulator).
    #[serde(default)]
    pub counters: LinkCounters,
    /// Times the control loop woke to run ticks: every tick at full rate, once per rest
    /// period at rest (docs/zenoh-interface.md, "At rest").
    #[serde(default)]
    pub wakes: u64,
    /// The loop's last wake found the robot at rest (it wakes at the rest rate).
    #[serde(default)]
    pub resting: bool,
    /// Queries the robot shed under load (answered `busy`), since start.
    #[serde(default)]
    pub queries_shed: u64,
}

/// Counts of what crossed a backend's link (the serial line), for `status`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LinkCounters {
    /// Valid frames received.
    pub frames: u64,
    /// Frames dropped for a bad CRC, framing or layout, never acted upon.
    pub bad_frames: u64,
    /// Frames missing by their sequence numbers.
    pub seq_gaps: u64,
    /// Times the link was re-established.
    pub reconnects: u64,
}

/// The robot's state as `status` publishes it and answers it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StatusReport {
    /// Wire contract version.
    pub wire_version: u32,
    /// The robot's id.
    pub robot_id: String,
    /// Publication counter.
    pub seq: u64,
    /// Backend time.
    pub time_s: f64,
    /// The controller's phase.
    pub phase: Phase,
    /// Backend time the phase was entered.
    pub phase_since_s: f64,
    /// The current goal, or the last one once it ended.
    pub goal: Option<GoalStatus>,
    /// Joint positions.
    pub joints: Joints,
    /// Leg and bit forces.
    pub forces: Forces,
    /// Depth drilled in this hole.
    pub drill_depth_m: f64,
    /// Whether the bit spins.
    pub drill_spinning: bool,
    /// Active faults (empty when healthy).
    pub faults: Vec<FaultReason>,
    /// The same faults, for people.
    pub fault_text: Vec<String>,
    /// Backend link and control loop health.
    pub link: LinkHealth,
    /// Battery, fluid and bit wear, where the robot reports them (`None`: no sensor does).
    #[serde(default)]
    pub consumables: Option<Consumables>,
    /// The latest holder report (`None`: no holder has reported).
    #[serde(default)]
    pub holder: Option<HolderStatus>,
    /// Where along the tunnel the holder last placed the robot, metres (`None`: not said).
    #[serde(default)]
    pub station_m: Option<f64>,
    /// The consumables below their thresholds now (each raised once as `need_raised`).
    #[serde(default)]
    pub needs: Vec<Need>,
    /// The zone stop that made the robot's stop, from the stop until its `reset` (refused
    /// while the zone is stopped); `None` otherwise, and for a stop that was there before.
    #[serde(default)]
    pub zone_stop: Option<crate::zone::Fence>,
}

/// The holder the robot last heard from, in `status.holder`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct HolderStatus {
    /// Who reported: the deployment robot's id, or `world` where the simulated world's grip is
    /// the holder (`--holder world`).
    pub holder_id: String,
    /// Share of the robot's load it carries, 0 (let go) to 1 (full grip).
    pub load_fraction: f64,
    /// How far it felt the body move since it gripped or began easing, metres.
    pub moved_m: f64,
    /// Mission time (`time_s`) the report was received.
    pub received_s: f64,
    /// Wall-clock seconds since then (a link's freshness is wall time, whatever the time scale).
    pub age_s: f64,
    /// Older than [`crate::fleet::HOLDER_STALE_AFTER_S`]: it counts as no grip (`release` is
    /// refused `not_held`, a hand-over waiting on it faults).
    #[serde(default)]
    pub stale: bool,
}

/// The holder id status reports where the simulated world's grip is the holder.
pub const WORLD_HOLDER_ID: &str = "world";

impl StatusReport {
    /// Joints and forces of a sensor frame.
    pub fn measurements(frame: &SensorFrame) -> (Joints, Forces) {
        (
            Joints {
                leg_length_m: frame.leg_length_m,
                side_angle_rad: frame.side_angle_rad,
                drill_align_rad: frame.drill.align_angle_rad,
                drill_extension_m: frame.drill.extension_m,
            },
            Forces {
                leg_force_n: frame.leg_force_n,
                bit_force_n: frame.drill.bit_force_n,
            },
        )
    }
}

/// An event of the agent itself (not of the controller).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum AgentEvent {
    /// A zone order heard, or a stopped zone come into (who sent it, whether it stops the
    /// robot).
    Zone(crate::zone::ZoneEvent),
    /// The agent came up: the first event.
    Started {
        /// The robot's id.
        robot_id: String,
    },
    /// The agent is shutting down: the last event.
    Stopping {
        /// Why (signal, request).
        reason: String,
    },
    /// A holder reported over `cmd/holder` with a new holder id or load fraction (a report
    /// that only updates the motion felt is no event).
    HolderReported {
        /// Who.
        holder_id: String,
        /// Share of the load it carries now.
        load_fraction: f64,
        /// How far it felt the body move.
        moved_m: f64,
    },
    /// The holder that last reported over `cmd/holder` is gone from the network (its liveliness
    /// token went away): its last report no longer counts (no `release` on it; a hand-over
    /// waiting for it faults when its time-out passes).
    HolderLost {
        /// Who.
        holder_id: String,
    },
    /// A holder report refused because another holder is bound (a Stinger has one holder).
    HolderRefused {
        /// Who reported.
        holder_id: String,
        /// The holder bound to the robot.
        bound_id: String,
        /// The share it said it carries.
        load_fraction: f64,
    },
    /// The bound holder's last report is older than [`crate::fleet::HOLDER_STALE_AFTER_S`]:
    /// it counts as no grip until a fresh one comes.
    HolderStale {
        /// Who.
        holder_id: String,
        /// Wall-clock seconds since its last report.
        age_s: f64,
    },
    /// A support robot announced a refill or swap over `cmd/resupply`.
    Resupplied {
        /// The support robot's id.
        by: String,
        /// What it refilled or swapped.
        supplies: Vec<Supply>,
    },
}

/// What an event on `events` reports: a controller event or an agent event; both carry their
/// `kind` tag, so a reader only looks at `event.kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(untagged)]
pub enum EventBody {
    /// From the controller (phase changes, contacts, goals, faults).
    Controller(EventKind),
    /// From the agent (start, stop, what other robots report to it).
    Agent(AgentEvent),
}

/// One event on `events`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct EventMessage {
    /// The event's place in the run, from 0 without gaps (numbered by the controller, the agent's
    /// own events included), so a subscriber sees what it missed.
    pub seq: u64,
    /// Backend time.
    pub time_s: f64,
    /// The phase after the event.
    pub phase: Phase,
    /// Leg forces when the event happened, indexed central, left, right.
    pub leg_force_n: [f64; 3],
    /// What happened.
    pub event: EventBody,
    /// The same, for people.
    pub text: String,
}

impl EventMessage {
    /// The goal this event ends, with its outcome, if it ends one.
    pub fn finished_goal(&self) -> Option<(GoalId, GoalOutcome)> {
        match self.event {
            EventBody::Controller(EventKind::GoalFinished {
                goal_id, outcome, ..
            }) => Some((goal_id, outcome)),
            _ => None,
        }
    }

    /// The status of the goal this event ends, if it ends one.
    pub fn finished_goal_status(&self) -> Option<GoalStatus> {
        match self.event {
            EventBody::Controller(EventKind::GoalFinished {
                goal_id,
                verb,
                outcome,
            }) => Some(GoalStatus::finished(goal_id, verb, outcome)),
            _ => None,
        }
    }
}

/// One telemetry sample: a sensor frame with the robot's id and the phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TelemetrySample {
    /// Control step counter.
    pub step: u64,
    /// The controller's phase.
    pub phase: Phase,
    /// The sensor frame.
    pub frame: SensorFrame,
}

/// The answer of `config`: who the agent is and which limits are active.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ConfigReport {
    /// Wire contract version.
    pub wire_version: u32,
    /// The robot's id.
    pub robot_id: String,
    /// The namespace.
    pub namespace: String,
    /// Backend kind.
    pub backend: String,
    /// Control rate in backend time.
    pub loop_hz: f64,
    /// How many times faster than real time the simulator runs.
    pub time_scale: f64,
    /// Status publication rate, wall clock.
    pub status_hz: f64,
    /// Telemetry publishes one control step in this many.
    pub telemetry_decimation: u32,
    /// The robot description and limits.
    pub spec: RobotSpec,
    /// The controller's thresholds, speeds and time-outs, as the controller names them.
    pub controller: serde_json::Value,
}

/// The request of `workspace`: anchors to analyse, or none for the current ones. The answer is
/// a [`crate::Workspace`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct WorkspaceRequest {
    /// Anchor points of the central, left and right legs in the world frame.
    pub anchors_m: Option<[[f64; 2]; 3]>,
    /// Tolerance of the point/curve/area classification (default 1 mm).
    pub tol_m: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode_as, encode, Format};

    #[test]
    fn verbs_parse_and_unknown_ones_name_the_allowed() {
        for v in Verb::ALL {
            assert_eq!(parse_verb(v.name()), Ok(v));
        }
        let err = parse_verb("dance").unwrap_err();
        assert!(err.contains("dance") && err.contains("brace"), "{err}");
    }

    #[test]
    fn controller_and_agent_events_share_one_stream() {
        for event in [
            EventBody::Controller(EventKind::PhaseChanged {
                from: Phase::Open,
                to: Phase::InitialBracing,
            }),
            EventBody::Agent(AgentEvent::Started {
                robot_id: "s1".into(),
            }),
        ] {
            let m = EventMessage {
                seq: 1,
                time_s: 2.0,
                phase: Phase::InitialBracing,
                leg_force_n: [0.0; 3],
                event,
                text: String::new(),
            };
            for f in [Format::MsgPack, Format::Json] {
                let back: EventMessage = decode_as(&encode(&m, f).unwrap(), f).unwrap();
                assert_eq!(back, m);
            }
        }
    }
}
