//! Pure translations from the controller's view to the wire: status reports, event messages and
//! their texts for people.

use stinger_proto::mission::{EventKind, Phase};
use stinger_proto::wire::{
    AgentEvent, EventBody, EventMessage, LinkHealth, StatusReport, WIRE_VERSION,
};
use stinger_proto::SensorFrame;

use crate::controller::{Logged, Status};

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
        EventKind::GoalFinished {
            goal_id,
            verb,
            outcome,
        } => format!("{goal_id} ({verb}) ended: {outcome}"),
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
        EventKind::NeedRaised {
            supply,
            level,
            threshold,
        } => format!(
            "{} low: {:.0} % left (asks below {:.0} %)",
            supply.name(),
            level * 100.0,
            threshold * 100.0
        ),
        EventKind::NeedMet { supply } => format!("{} need met", supply.name()),
    }
}

/// An agent event in words.
pub fn describe_agent(event: &AgentEvent) -> String {
    match event {
        AgentEvent::Started { robot_id } => format!("agent {robot_id} started"),
        AgentEvent::Stopping { reason } => format!("agent stopping: {reason}"),
        AgentEvent::Zone(z) => z.describe(),
        AgentEvent::HolderReported {
            holder_id,
            load_fraction,
            ..
        } => format!(
            "holder {holder_id} carries {:.0} % of the load",
            load_fraction * 100.0
        ),
        AgentEvent::HolderLost { holder_id } => {
            format!("holder {holder_id} is gone: its last report no longer counts")
        }
        AgentEvent::HolderRefused {
            holder_id,
            bound_id,
            load_fraction,
        } => format!(
            "holder report from {holder_id} ({:.0} %) refused: {bound_id} holds this robot",
            load_fraction * 100.0
        ),
        AgentEvent::HolderStale { holder_id, age_s } => {
            format!("holder {holder_id}'s last report is {age_s:.1} s old: it counts as no grip")
        }
        AgentEvent::Resupplied { by, supplies } => {
            let names: Vec<&str> = supplies.iter().map(|s| s.name()).collect();
            format!("{by} resupplied {}", names.join(", "))
        }
    }
}

/// The wire message of an event or note the controller numbered.
pub fn event_message(logged: Logged, phase: Phase, frame: &SensorFrame) -> EventMessage {
    let (seq, time_s, event, text) = match logged {
        Logged::Controller(e) => (
            e.seq,
            e.time_s,
            EventBody::Controller(e.kind),
            describe(&e.kind),
        ),
        Logged::Agent(n) => {
            let text = describe_agent(&n.event);
            (n.seq, n.time_s, EventBody::Agent(n.event), text)
        }
    };
    EventMessage {
        seq,
        time_s,
        phase,
        leg_force_n: frame.leg_force_n,
        event,
        text,
    }
}

/// The status report of one moment (no holder or station: the control loop fills them in).
pub fn status_report(
    robot_id: &str,
    seq: u64,
    status: &Status,
    frame: &SensorFrame,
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
        goal: status.goal_status.clone(),
        joints,
        forces,
        drill_depth_m: frame.drill.depth_m,
        drill_spinning: frame.drill.spinning,
        fault_text: faults.iter().map(|f| f.to_string()).collect(),
        faults,
        link,
        consumables: frame.consumables,
        holder: None,
        station_m: None,
        needs: status.needs.clone(),
        zone_stop: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Note;
    use stinger_proto::mission::{Event, GoalId, GoalOutcome, Verb};

    #[test]
    fn messages_keep_the_controllers_numbers_and_say_what_ended() {
        let frame = SensorFrame::default();
        let end = Logged::Controller(Event {
            time_s: 2.0,
            seq: 7,
            kind: EventKind::GoalFinished {
                goal_id: GoalId(3),
                verb: Verb::Drill,
                outcome: GoalOutcome::Cancelled,
            },
        });
        let m = event_message(end, Phase::Braced, &frame);
        assert_eq!((m.seq, m.time_s), (7, 2.0));
        assert_eq!(m.text, "goal-3 (drill) ended: cancelled");
        let stop = Logged::Agent(Note {
            time_s: 3.0,
            seq: 8,
            event: AgentEvent::Stopping {
                reason: "signal".into(),
            },
        });
        let m = event_message(stop, Phase::Braced, &frame);
        assert_eq!((m.seq, m.text.as_str()), (8, "agent stopping: signal"));
        assert!(matches!(
            m.event,
            EventBody::Agent(AgentEvent::Stopping { .. })
        ));
    }
}
