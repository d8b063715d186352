//! Events: what happened, numbered and timed, and how a goal ended.

use serde::{Deserialize, Serialize};

use super::{FaultReason, GoalId, Phase, SafetyHalt, Verb};
use crate::fleet::Supply;
use crate::leg::Leg;

/// How a goal ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "outcome")]
pub enum GoalOutcome {
    /// Reached its end state.
    Succeeded,
    /// Ended early for a safety reason, robot in a safe state (e.g. drill halted at the limit).
    Halted {
        /// Why.
        halt: SafetyHalt,
        /// Depth drilled when the drill halted (0 for a goal that drills nothing).
        #[serde(default)]
        depth_m: f64,
    },
    /// Ended by a fault.
    Failed {
        /// The fault.
        fault: FaultReason,
    },
    /// Ended by cancel, abort or estop.
    Cancelled,
}

impl std::fmt::Display for GoalOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GoalOutcome::Succeeded => f.write_str("succeeded"),
            GoalOutcome::Halted { halt, depth_m } => {
                write!(f, "halted ({halt}) at {:.1} mm", depth_m * 1000.0)
            }
            GoalOutcome::Failed { fault } => write!(f, "failed ({fault})"),
            GoalOutcome::Cancelled => f.write_str("cancelled"),
        }
    }
}

/// What happened, as the controller reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum EventKind {
    /// The phase changed.
    PhaseChanged {
        /// The phase left.
        from: Phase,
        /// The phase entered.
        to: Phase,
    },
    /// A leg's filtered force passed the contact threshold: it touched rock and stopped.
    LegContact {
        /// The leg.
        leg: Leg,
        /// Its filtered force.
        force_n: f64,
    },
    /// A leg held the hard threshold for the sustain time (or was pushed past it by its partners).
    LegHardBraced {
        /// The leg.
        leg: Leg,
        /// Its filtered force.
        force_n: f64,
    },
    /// The bit touched rock.
    DrillContact {
        /// Bit force.
        force_n: f64,
    },
    /// The drill reached the target depth.
    DrillDepthReached {
        /// Depth drilled.
        depth_m: f64,
    },
    /// The drill halted for safety.
    SafetyHalt {
        /// Why.
        halt: SafetyHalt,
    },
    /// A command was accepted as a goal.
    GoalAccepted {
        /// The goal id.
        goal_id: GoalId,
        /// The command's verb.
        verb: Verb,
    },
    /// A goal ended (see the outcome).
    GoalFinished {
        /// The goal id.
        goal_id: GoalId,
        /// The command's verb (so the end of a goal says what ended without its start).
        verb: Verb,
        /// How it ended.
        outcome: GoalOutcome,
    },
    /// A fault stopped the robot.
    Fault {
        /// The reason.
        reason: FaultReason,
    },
    /// The fault's cause is gone and `reset` cleared it.
    FaultCleared,
    /// The controller asks the holder (the deployment robot's grip) to carry this fraction of its
    /// full grip: 1 grips, 0 lets go, in between eases.
    HolderRequested {
        /// The load fraction asked.
        load_fraction: f64,
    },
    /// The brace held through one easing step of the hand-over.
    LoadStepHeld {
        /// The holder's load fraction of the step.
        load_fraction: f64,
    },
    /// The holder has let go and the brace held: the load-transfer check passed.
    BraceVerified,
    /// A consumable fell below its threshold: the robot asks for it (once, until it is met).
    NeedRaised {
        /// What is low.
        supply: Supply,
        /// Its level, as a share of full (bit: of life left).
        level: f64,
        /// The share below which the robot asks for it.
        threshold: f64,
    },
    /// A raised need was met: the consumable is back above its threshold (refilled, swapped).
    NeedMet {
        /// What was refilled.
        supply: Supply,
    },
}

/// One event with its time stamp and sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Event {
    /// Controller time of the event (the time passed to `step`).
    pub time_s: f64,
    /// Sequence number, increasing by one per event from 0 (shared with the notes of the shell
    /// that drives the controller, see `stinger_control::controller::EventLog`).
    pub seq: u64,
    /// What happened.
    pub kind: EventKind,
}
