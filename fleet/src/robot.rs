//! What the deployment and support robots have in common on the wire (`docs/fleet.md`): goals
//! with ids and outcomes, the command reply, numbered events, and the [`Journal`] that numbers
//! them. The conventions are the Stinger's (`docs/zenoh-interface.md`): events from `seq` 0 with
//! `started` first and `stopping` last, `goal_accepted` and `goal_finished` with the outcome,
//! refusals as [`Rejected`] with the Stinger's codes.

use serde::{Deserialize, Serialize};
use stinger_plan::{DeployerArm, Reason};
use stinger_proto::fleet::{Need, Supply};
use stinger_proto::mission::GoalId;
use stinger_proto::wire::{GoalState, RejectCode, Rejected};
use stinger_proto::BodyPose;

pub use stinger_proto::fleet::RobotReply;

/// The plan a deployment robot placed a Stinger with (in `place`'s outcome, its `placed`
/// event and its status): what the campaign braces and drills with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct PlacedPlan {
    /// The drill site.
    pub site: String,
    /// Its station, metres.
    pub station_m: f64,
    /// The section's name.
    pub section: String,
    /// Body pose in the section's frame.
    pub pose: BodyPose,
    /// Side angles to brace with (`BraceArgs.side_angle_target_rad`), by `Side`.
    pub side_angles_rad: [f64; 2],
    /// Drill thrust the brace takes (`BraceArgs.thrust_capacity_n`).
    pub thrust_capacity_n: f64,
    /// The site's hole depth, metres.
    pub depth_m: f64,
    /// The site's drill thrust, newtons.
    pub thrust_n: f64,
    /// The pattern's holes (`place`'s `holes_rad`), each checked by the planner from this brace;
    /// empty: the one hole on the up axis, at `thrust_capacity_n`.
    #[serde(default)]
    pub holes: Vec<HolePlan>,
    /// The arm the plan was made for (absent from an older robot).
    #[serde(default)]
    // A planner type: its schema is left open (the planner crate derives none).
    #[cfg_attr(feature = "schema", schemars(with = "serde_json::Value"))]
    pub arm: Option<DeployerArm>,
    /// How far that arm reaches to hold the body at the pose, shoulder to body point, metres
    /// (at most its reach less the planner's `margins.arm_reach_m`).
    #[serde(default)]
    pub arm_reach_used_m: Option<f64>,
}

/// One hole of a site's pattern as the planner judged it from the placed brace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct HolePlan {
    /// Alignment from the body's up axis, radians.
    pub align_rad: f64,
    /// The thrust the brace takes for this hole (its own line's statics and load path).
    pub thrust_capacity_n: Option<f64>,
    /// Why the planner refuses it (then it is not drilled).
    pub refused: Option<String>,
}

impl HolePlan {
    /// A hole judged by `stinger_plan::check_hole`.
    pub fn judged(
        align_rad: f64,
        r: Result<stinger_plan::Plan, stinger_plan::HoleRefused>,
    ) -> Self {
        match r {
            Ok(p) => HolePlan {
                align_rad,
                thrust_capacity_n: Some(p.thrust_capacity_n),
                refused: None,
            },
            Err(e) => HolePlan {
                align_rad,
                thrust_capacity_n: None,
                refused: Some(e.to_string()),
            },
        }
    }
}

/// How a robot's goal ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "outcome")]
pub enum RobotOutcome {
    /// Done; a `place` carries its plan.
    Succeeded {
        /// The plan of a `place`.
        #[serde(default)]
        plan: Option<PlacedPlan>,
    },
    /// Could not be done.
    Failed {
        /// Why, in words.
        reason: String,
        /// The planner's reason, when a `place` was refused by the planner.
        #[serde(default)]
        // A planner type: its schema is left open (the planner crate derives none).
        #[cfg_attr(feature = "schema", schemars(with = "serde_json::Value"))]
        plan_refused: Option<Reason>,
    },
    /// Ended by `cancel`, `abort` or `estop`.
    Cancelled {
        /// Which.
        reason: String,
    },
}

impl RobotOutcome {
    /// The goal state this outcome ends in.
    pub fn state(&self) -> GoalState {
        match self {
            RobotOutcome::Succeeded { .. } => GoalState::Succeeded,
            RobotOutcome::Failed { .. } => GoalState::Failed,
            RobotOutcome::Cancelled { .. } => GoalState::Cancelled,
        }
    }
}

impl std::fmt::Display for RobotOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RobotOutcome::Succeeded { plan: None } => f.write_str("succeeded"),
            RobotOutcome::Succeeded { plan: Some(p) } => write!(
                f,
                "succeeded: placed at site {} ({:.1} m), side angles {:.1}/{:.1} deg, capacity {:.0} N",
                p.site,
                p.station_m,
                p.side_angles_rad[0].to_degrees(),
                p.side_angles_rad[1].to_degrees(),
                p.thrust_capacity_n
            ),
            RobotOutcome::Failed { reason, .. } => write!(f, "failed: {reason}"),
            RobotOutcome::Cancelled { reason } => write!(f, "cancelled ({reason})"),
        }
    }
}

/// A goal and where it stands (`status.goal`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RobotGoal {
    /// Its id.
    pub goal_id: GoalId,
    /// The verb that started it.
    pub verb: String,
    /// Where it stands.
    pub state: GoalState,
    /// How it ended, once it has.
    pub outcome: Option<RobotOutcome>,
    /// The outcome in words; empty while active.
    pub message: String,
}

/// What happened, tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RobotEvent {
    /// The robot came up: the first event (`seq` 0).
    Started {
        /// Its id.
        robot_id: String,
    },
    /// A zone order heard, or a stopped zone come into (who sent it, whether it stops the
    /// robot).
    Zone(stinger_proto::zone::ZoneEvent),
    /// The robot is shutting down: the last event.
    Stopping {
        /// Why.
        reason: String,
    },
    /// A goal was accepted.
    GoalAccepted {
        /// Its id.
        goal_id: GoalId,
        /// Its verb.
        verb: String,
    },
    /// A goal ended.
    GoalFinished {
        /// Its id.
        goal_id: GoalId,
        /// Its verb.
        verb: String,
        /// How.
        outcome: RobotOutcome,
    },
    /// The robot's state changed.
    StateChanged {
        /// From.
        from: String,
        /// To.
        to: String,
    },
    /// Arrived at a station.
    Arrived {
        /// Where, metres.
        station_m: f64,
    },
    /// Gripped a Stinger fully and told it so.
    Gripped {
        /// The Stinger.
        stinger: String,
        /// Where, metres.
        station_m: f64,
    },
    /// Eased the grip as the Stinger asked and told it so.
    Eased {
        /// The Stinger.
        stinger: String,
        /// Share of the load the grip carries now.
        load_fraction: f64,
        /// How far the grip felt the body move, metres.
        moved_m: f64,
    },
    /// Let go of a Stinger whose brace was verified.
    LetGo {
        /// The Stinger.
        stinger: String,
        /// Where, metres.
        station_m: f64,
    },
    /// Lifted a stowed Stinger onto the robot.
    Lifted {
        /// The Stinger.
        stinger: String,
    },
    /// Placed a Stinger at a site with a plan, holding it at full load.
    Placed {
        /// The Stinger.
        stinger: String,
        /// The plan.
        plan: PlacedPlan,
    },
    /// The planner found no brace at a site.
    PlanRefused {
        /// The site.
        site: String,
        /// Its station, metres.
        station_m: f64,
        /// The planner's reason.
        // A planner type: its schema is left open (the planner crate derives none).
        #[cfg_attr(feature = "schema", schemars(with = "serde_json::Value"))]
        reason: Reason,
        /// The same in words.
        message: String,
    },
    /// A Stinger's need was queued.
    NeedReceived {
        /// The Stinger.
        stinger: String,
        /// What it needs.
        need: Need,
    },
    /// Refilled or swapped a Stinger's consumables.
    Resupplied {
        /// The Stinger.
        stinger: String,
        /// What.
        supplies: Vec<Supply>,
        /// Where, metres.
        station_m: f64,
    },
}

/// One event on a robot's `events`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct RobotEventMessage {
    /// From 0 without gaps in one run.
    pub seq: u64,
    /// The robot's (model) time, seconds.
    pub time_s: f64,
    /// The robot's state after the event.
    pub state: String,
    /// What happened.
    pub event: RobotEvent,
    /// The same, for people.
    pub text: String,
}

impl RobotEventMessage {
    /// The goal this event ends, with its outcome, if it ends one.
    pub fn finished_goal(&self) -> Option<(GoalId, &RobotOutcome)> {
        match &self.event {
            RobotEvent::GoalFinished {
                goal_id, outcome, ..
            } => Some((*goal_id, outcome)),
            _ => None,
        }
    }
}

/// An event in words.
pub fn describe(event: &RobotEvent) -> String {
    match event {
        RobotEvent::Started { robot_id } => format!("{robot_id} started"),
        RobotEvent::Stopping { reason } => format!("stopping: {reason}"),
        RobotEvent::Zone(z) => z.describe(),
        RobotEvent::GoalAccepted { goal_id, verb } => format!("{goal_id} ({verb}) accepted"),
        RobotEvent::GoalFinished {
            goal_id,
            verb,
            outcome,
        } => format!("{goal_id} ({verb}) ended: {outcome}"),
        RobotEvent::StateChanged { from, to } => format!("state {from} -> {to}"),
        RobotEvent::Arrived { station_m } => format!("arrived at {station_m:.2} m"),
        RobotEvent::Gripped { stinger, station_m } => {
            format!("gripped {stinger} at {station_m:.2} m")
        }
        RobotEvent::Eased {
            stinger,
            load_fraction,
            moved_m,
        } => format!(
            "grip on {stinger} eased to {:.0} % (body moved {:.1} mm)",
            load_fraction * 100.0,
            moved_m * 1000.0
        ),
        RobotEvent::LetGo { stinger, station_m } => {
            format!("let go of {stinger} at {station_m:.2} m: its brace is verified")
        }
        RobotEvent::Lifted { stinger } => format!("lifted {stinger}"),
        RobotEvent::Placed { stinger, plan } => format!(
            "placed {stinger} at site {} ({:.2} m, section {})",
            plan.site, plan.station_m, plan.section
        ),
        RobotEvent::PlanRefused { site, message, .. } => {
            format!("no brace at site {site}: {message}")
        }
        RobotEvent::NeedReceived { stinger, need } => format!(
            "{stinger} needs {} (at {:.0} %)",
            need.supply.name(),
            need.level * 100.0
        ),
        RobotEvent::Resupplied {
            stinger, supplies, ..
        } => {
            let names: Vec<_> = supplies.iter().map(|s| s.name()).collect();
            format!("resupplied {stinger}: {}", names.join(", "))
        }
    }
}

/// One running goal's bookkeeping.
#[derive(Debug, Clone, PartialEq)]
pub struct Running {
    /// Its id.
    pub goal_id: GoalId,
    /// Its verb.
    pub verb: &'static str,
}

/// The robot's journal: event numbering (one counter, from 0), goal ids, the current or last
/// goal, and the events not yet taken by the shell.
#[derive(Debug, Clone, Default)]
pub struct Journal {
    next_seq: u64,
    next_goal: u64,
    goal: Option<RobotGoal>,
    pending: Vec<RobotEventMessage>,
}

impl Journal {
    /// Records an event at `time_s`, the robot in `state` after it.
    pub fn log(&mut self, time_s: f64, state: &str, event: RobotEvent) {
        let text = describe(&event);
        tracing::debug!(seq = self.next_seq, "{text}");
        self.pending.push(RobotEventMessage {
            seq: self.next_seq,
            time_s,
            state: state.to_string(),
            event,
            text,
        });
        self.next_seq += 1;
    }

    /// Starts a goal: a new id, `goal_accepted`.
    pub fn accept(&mut self, time_s: f64, state: &str, verb: &'static str) -> Running {
        self.next_goal += 1;
        let goal_id = GoalId(self.next_goal);
        self.goal = Some(RobotGoal {
            goal_id,
            verb: verb.to_string(),
            state: GoalState::Active,
            outcome: None,
            message: String::new(),
        });
        self.log(
            time_s,
            state,
            RobotEvent::GoalAccepted {
                goal_id,
                verb: verb.to_string(),
            },
        );
        Running { goal_id, verb }
    }

    /// Ends a goal: the status's goal first, then `goal_finished`.
    pub fn finish(&mut self, time_s: f64, state: &str, running: Running, outcome: RobotOutcome) {
        self.goal = Some(RobotGoal {
            goal_id: running.goal_id,
            verb: running.verb.to_string(),
            state: outcome.state(),
            message: outcome.to_string(),
            outcome: Some(outcome.clone()),
        });
        self.log(
            time_s,
            state,
            RobotEvent::GoalFinished {
                goal_id: running.goal_id,
                verb: running.verb.to_string(),
                outcome,
            },
        );
    }

    /// The current or last goal.
    pub fn goal(&self) -> Option<&RobotGoal> {
        self.goal.as_ref()
    }

    /// The events logged since the last call, oldest first.
    pub fn take_events(&mut self) -> Vec<RobotEventMessage> {
        std::mem::take(&mut self.pending)
    }

    /// The number the next event gets.
    pub fn next_seq(&self) -> u64 {
        self.next_seq
    }
}

/// A refusal of `code` with `reason`.
pub fn refuse(code: RejectCode, reason: impl Into<String>) -> Rejected {
    Rejected {
        code,
        reason: reason.into(),
    }
}

/// `wrong_phase`, naming the robot's state and the states the verb is valid in.
pub fn wrong_state(verb: &str, state: &str, valid: &str, why: &str) -> Rejected {
    let why = if why.is_empty() {
        String::new()
    } else {
        format!(": {why}")
    };
    refuse(
        RejectCode::WrongPhase,
        format!("{verb} refused in state {state}{why}; valid in {valid}"),
    )
}

/// `out_of_range` for a number outside `[lo, hi]`, naming the field.
pub fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), Rejected> {
    stinger_proto::range::within(value, lo, hi).map_err(|allowed| {
        refuse(
            RejectCode::OutOfRange,
            format!("{field} = {value} is out of range; allowed {allowed}"),
        )
    })
}

/// Parses a verb among `all` by its name, or `unknown_verb` naming the allowed ones.
pub fn parse_verb<V: Copy>(
    name: &str,
    all: &[V],
    name_of: fn(V) -> &'static str,
) -> Result<V, Rejected> {
    all.iter()
        .copied()
        .find(|v| name_of(*v) == name)
        .ok_or_else(|| {
            let names: Vec<_> = all.iter().map(|v| name_of(*v)).collect();
            refuse(
                RejectCode::UnknownVerb,
                format!("unknown verb {name:?}; allowed {}", names.join(", ")),
            )
        })
}

/// A request's arguments by the contract's rules (a map with named fields, no unknown field).
pub fn args<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    format: stinger_proto::codec::Format,
) -> Result<T, Rejected> {
    stinger_proto::codec::decode_request_as(bytes, format).map_err(Rejected::from)
}
