//! Pure translations from the controller's view to the wire: status reports, event messages and
//! their texts for people.

use stinger_proto::mission::{Event, EventKind, GoalOutcome, Phase};
use stinger_proto::wire::{
    EventBody, EventMessage, GoalState, GoalStatus, LinkHealth, StatusReport, WIRE_VERSION,
};
use stinger_proto::SensorFrame;

use stinger_control::controller::Status;

/// A controller event in words.
pub fn describe(kind: &EventKind) -> String {
    match kind {
        EventKind::PhaseChanged { from, to } => format!("phase {from} -> {to}"),
        EventKind::LegContact { leg, force_n } => {
            format!("{leg} leg touched rock at {force_n:.1} N")
        }
        EventKind::LegHardBraced { leg, force_n } => {
            format!("{leg} leg hard-braced at {force_n:.1} N")
        }
        EventKind::DrillContact { force_n } => format!("bit touched rock at {force_n:.1} N"),
        EventKind::DrillDepthReached { depth_m } => {
            format!("drill reached {:.1} mm", depth_m * 1000.0)
        }
        EventKind::SafetyHalt { halt } => format!("drill halted: {halt}"),
        EventKind::GoalAccepted { goal_id, verb } => format!("{goal_id} ({verb}) accepted"),
        EventKind::GoalFinished { goal_id, outcome } => {
            format!("{goal_id} ended: {}", describe_outcome(outcome))
        }
        EventKind::Fault { reason } => format!("fault: {reason}"),
        EventKind::FaultCleared => "fault cleared".into(),
        EventKind::HolderRequested { load_fraction } => {
            format!(
                "holder asked to carry {:.0} % of its grip",
                load_fraction * 100.0
            )
        }
        EventKind::LoadStepHeld { load_fraction } => {
            format!(
                "brace held with the holder at {:.0} %",
                load_fraction * 100.0
            )
        }
        EventKind::BraceVerified => "holder let go: brace verified".into(),
    }
}

/// A goal's outcome in words.
pub fn describe_outcome(outcome: &GoalOutcome) -> String {
    match outcome {
        GoalOutcome::Succeeded => "succeeded".into(),
        GoalOutcome::Halted { halt, .. } => format!("halted ({halt})"),
        GoalOutcome::Failed { fault } => format!("failed ({fault})"),
        GoalOutcome::Cancelled => "cancelled".into(),
    }
}

/// The wire message of a controller event, numbered by the agent.
pub fn event_message(seq: u64, event: &Event, phase: Phase, frame: &SensorFrame) -> EventMessage {
    EventMessage {
        seq,
        time_s: event.time_s,
        phase,
        leg_force_n: frame.leg_force_n,
        event: EventBody::Controller(event.kind),
        text: describe(&event.kind),
    }
}

/// Follows the current goal through the controller's events.
#[derive(Debug, Clone, Default)]
pub struct GoalTracker {
    /// The current goal, or the last one once it ended.
    pub goal: Option<GoalStatus>,
}

impl GoalTracker {
    /// Takes note of one controller event.
    pub fn observe(&mut self, kind: &EventKind) {
        match *kind {
            EventKind::GoalAccepted { goal_id, verb } => {
                self.goal = Some(GoalStatus {
                    goal_id,
                    verb,
                    state: GoalState::Active,
                    outcome: None,
                    message: String::new(),
                });
            }
            EventKind::GoalFinished { goal_id, outcome } => {
                if let Some(g) = self.goal.as_mut().filter(|g| g.goal_id == goal_id) {
                    g.state = GoalState::of_outcome(&outcome);
                    g.outcome = Some(outcome);
                    g.message = describe_outcome(&outcome);
                }
            }
            _ => {}
        }
    }
}

/// The status report of one moment.
pub fn status_report(
    robot_id: &str,
    seq: u64,
    status: &Status,
    frame: &SensorFrame,
    goal: Option<GoalStatus>,
    link: LinkHealth,
) -> StatusReport {
    let (joints, forces) = StatusReport::measurements(frame);
    let faults: Vec<_> = status.fault.into_iter().collect();
    StatusReport {
        wire_version: WIRE_VERSION,
        robot_id: robot_id.to_string(),
        seq,
        time_s: frame.time_s,
        phase: status.phase,
        phase_since_s: status.phase_start_s,
        goal,
        joints,
        forces,
        drill_depth_m: frame.drill.depth_m,
        drill_spinning: frame.drill.spinning,
        fault_text: faults.iter().map(|f| f.to_string()).collect(),
        faults,
        link,
        consumables: frame.consumables,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stinger_proto::mission::{GoalId, Verb};

    #[test]
    fn tracker_follows_a_goal_to_its_outcome() {
        let mut t = GoalTracker::default();
        t.observe(&EventKind::GoalAccepted {
            goal_id: GoalId(4),
            verb: Verb::Brace,
        });
        assert_eq!(t.goal.as_ref().map(|g| g.state), Some(GoalState::Active));
        // The end of another goal leaves this one alone.
        t.observe(&EventKind::GoalFinished {
            goal_id: GoalId(3),
            outcome: GoalOutcome::Cancelled,
        });
        assert_eq!(t.goal.as_ref().map(|g| g.state), Some(GoalState::Active));
        t.observe(&EventKind::GoalFinished {
            goal_id: GoalId(4),
            outcome: GoalOutcome::Succeeded,
        });
        let g = t.goal.unwrap();
        assert_eq!((g.goal_id, g.state), (GoalId(4), GoalState::Succeeded));
        assert_eq!(g.message, "succeeded");
    }
}
