//! The controller as the one owner of goals and event numbers: the goal status it reports
//! follows each goal to its outcome, and its events and the shell's notes form one sequence.

use stinger_proto::mission::{
    BraceArgs, CancelArgs, Command, EventKind, FaultReason, GoalOutcome, Phase, Verb,
};
use stinger_proto::wire::{AgentEvent, GoalState, GoalStatus};

use super::tests::{controller, run, Toy};
use super::{Input, Logged};

/// The goal status the controller's last `GoalFinished` event describes.
fn last_finished(logged: &[Logged]) -> Option<GoalStatus> {
    logged.iter().rev().find_map(|l| match l {
        Logged::Controller(e) => match e.kind {
            EventKind::GoalFinished {
                goal_id,
                verb,
                outcome,
            } => Some(GoalStatus::finished(goal_id, verb, outcome)),
            _ => None,
        },
        Logged::Agent(_) => None,
    })
}

#[test]
fn goal_status_follows_each_goal_to_its_outcome() {
    let mut c = controller();
    let mut toy = Toy::new();
    assert_eq!(c.status().goal_status, None);

    // Succeeded: the status says so, and says what the goal's end event says.
    let brace = c
        .command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap()
        .unwrap();
    let active = c.status().goal_status.unwrap();
    assert_eq!(
        (active.goal_id, active.verb, active.state, active.outcome),
        (brace, Verb::Brace, GoalState::Active, None)
    );
    assert_eq!(c.status().goal.map(|g| g.id), Some(brace));
    assert!(run(&mut c, &mut toy, 60.0, |c| c.phase() == Phase::Braced));
    let done = c.status().goal_status.unwrap();
    assert_eq!((done.goal_id, done.state), (brace, GoalState::Succeeded));
    assert_eq!(done.message, "succeeded");
    assert_eq!(c.status().goal, None, "no goal runs any more");
    assert_eq!(last_finished(&c.drain_logged()), Some(done));

    // Cancelled: a release cancelled halfway.
    let release = c.command(toy.t, Command::Release).unwrap().unwrap();
    let _ = run(&mut c, &mut toy, 1.0, |_| false);
    assert_eq!(c.phase(), Phase::Releasing);
    c.command(toy.t, Command::Cancel(CancelArgs { goal_id: release }))
        .unwrap();
    let cancelled = c.status().goal_status.unwrap();
    assert_eq!(
        (cancelled.goal_id, cancelled.verb, cancelled.state),
        (release, Verb::Release, GoalState::Cancelled)
    );
    assert_eq!(cancelled.outcome, Some(GoalOutcome::Cancelled));
    assert_eq!(last_finished(&c.drain_logged()), Some(cancelled));
}

#[test]
fn a_fault_fails_the_running_goal_with_its_reason() {
    let mut c = controller();
    let mut toy = Toy::new();
    let brace = c
        .command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap()
        .unwrap();
    let _ = run(&mut c, &mut toy, 0.5, |_| false);
    assert!(c.phase().is_moving(), "{}", c.phase());
    c.step(toy.t + 0.001, Input::LinkLost);
    let failed = c.status().goal_status.unwrap();
    assert_eq!((failed.goal_id, failed.state), (brace, GoalState::Failed));
    assert!(
        matches!(
            failed.outcome,
            Some(GoalOutcome::Failed {
                fault: FaultReason::LinkLost { .. }
            })
        ),
        "{failed:?}"
    );
    assert!(failed.message.starts_with("failed ("), "{}", failed.message);
    assert_eq!(last_finished(&c.drain_logged()), Some(failed));
}

#[test]
fn events_and_shell_notes_are_numbered_from_zero_without_gaps() {
    let mut c = controller();
    let mut toy = Toy::new();
    let started = c.note(AgentEvent::Started {
        robot_id: "s1".into(),
    });
    assert_eq!(started, 0, "the agent's start is the first event");
    let mut logged = c.drain_logged();
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    // Drained in pieces, as a live loop does after every few steps.
    for _ in 0..240 {
        let braced = run(&mut c, &mut toy, 0.25, |c| c.phase() == Phase::Braced);
        logged.extend(c.drain_logged());
        if braced {
            break;
        }
    }
    assert_eq!(c.phase(), Phase::Braced);
    c.note(AgentEvent::Stopping {
        reason: "test".into(),
    });
    logged.extend(c.drain_logged());
    let seqs: Vec<u64> = logged.iter().map(Logged::seq).collect();
    assert!(seqs.len() > 10, "a brace makes events: {seqs:?}");
    assert_eq!(seqs, (0..seqs.len() as u64).collect::<Vec<_>>());
    assert!(
        matches!(logged.last(), Some(Logged::Agent(n)) if matches!(n.event, AgentEvent::Stopping { .. }))
    );
}

#[test]
fn abort_is_valid_exactly_where_a_goal_moves() {
    use super::commands::valid_phases;
    for p in Phase::ALL {
        let abortable = valid_phases(Verb::Abort).contains(&p);
        // An abort under way is not aborted again; in `held` (a restart found the legs out) an
        // abort is accepted and changes nothing, so a script's abort never fails there.
        let expected = (p.is_moving() && p != Phase::Aborting) || p == Phase::Held;
        assert_eq!(abortable, expected, "{p}");
    }
}
