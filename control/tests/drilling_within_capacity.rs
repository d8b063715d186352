//! Drilling within what the brace can take, in the `paper` scenario and beside it: the hole
//! reaches its depth with every leg below the safety limit less its margin, a plan's thrust
//! capacity caps the bit force, the brace comes back to its pre-drill preload after each hole
//! (so a second hole starts from the same brace), and a roof nearer the drill's stroke end than
//! the old fixed 60 s approach limit allowed is reached.

use stinger_control::runner::{MissionReport, Outcome, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::mission::{
    BraceArgs, Command, DrillArgs, EventKind, GoalId, GoalOutcome, Phase,
};
use stinger_sim::Scenario;

fn hole() -> Command {
    hole_to(0.1)
}

fn hole_to(depth_m: f64) -> Command {
    Command::Drill(DrillArgs {
        depth_m,
        thrust_n: 1200.0,
        align_rad: None,
    })
}

fn run(scenario: &Scenario, plan: Vec<Command>, capacity_n: Option<f64>) -> MissionReport {
    let backend = SimBackend::new(scenario, 1e-3).unwrap();
    let mut controller =
        Controller::new(ControllerConfig::default(), scenario.robot.clone()).unwrap();
    controller.set_thrust_capacity_n(capacity_n).unwrap();
    let options = RunOptions {
        max_time_s: 1500.0,
        sample_every: 10,
        ..Default::default()
    };
    Runner::new(backend, controller, plan, options)
        .unwrap()
        .run()
}

fn outcome_of(r: &MissionReport, goal: u64) -> Option<GoalOutcome> {
    r.events.iter().find_map(|e| match e.kind {
        EventKind::GoalFinished {
            goal_id, outcome, ..
        } if goal_id == GoalId(goal) => Some(outcome),
        _ => None,
    })
}

/// Filtered-free sensor forces at the end of the `n`-th span of `phase`.
fn forces_at_end(r: &MissionReport, phase: Phase, n: usize) -> [f64; 3] {
    r.phases
        .iter()
        .filter(|p| p.phase == phase)
        .nth(n)
        .unwrap_or_else(|| panic!("no span {n} of {phase}: {:?}", r.phases))
        .leg_force_n
}

fn assert_within(got: [f64; 3], want: [f64; 3], frac: f64, what: &str) {
    for i in 0..3 {
        assert!(
            (got[i] - want[i]).abs() <= frac * want[i],
            "{what}: leg {i} at {:.0} N, pre-drill {:.0} N ({got:?} vs {want:?})",
            got[i],
            want[i]
        );
    }
}

#[test]
fn two_holes_in_paper_reach_depth_below_the_limit_and_the_preload_comes_back() {
    let scenario = Scenario::builtin("paper").unwrap();
    let r = run(
        &scenario,
        vec![Command::Brace(BraceArgs::default()), hole(), hole_to(0.2)],
        None,
    );
    assert_eq!(
        r.outcome,
        Outcome::Done {
            phase: Phase::Braced
        },
        "{:?}",
        r.phases
    );
    assert_eq!(outcome_of(&r, 2), Some(GoalOutcome::Succeeded));
    assert_eq!(outcome_of(&r, 3), Some(GoalOutcome::Succeeded));
    let depths: Vec<f64> = r
        .events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::DrillDepthReached { depth_m } => Some(depth_m),
            _ => None,
        })
        .collect();
    assert_eq!(depths.len(), 2, "{depths:?}");
    // The planar simulator has one drilling spot per pose, so the second run deepens the same
    // hole by another 0.1 m, starting from the restored brace.
    assert!(depths[0] >= 0.1 && depths[1] >= 0.2, "{depths:?}");

    let config = ControllerConfig::default();
    let ceiling = config.safety_limit_n * (1.0 - config.drill_leg_margin);
    let drilling: Vec<_> = r
        .samples
        .iter()
        .filter(|s| s.phase == Phase::Drilling)
        .collect();
    let peak = drilling
        .iter()
        .flat_map(|s| s.leg_force_n)
        .fold(0.0f64, f64::max);
    assert!(
        peak < ceiling + 30.0,
        "peak {peak:.0} N, ceiling {ceiling} N"
    );
    // No side leg came near losing the rock with the bit turning.
    let side_low = drilling
        .iter()
        .filter(|s| s.drill_spin)
        .flat_map(|s| [s.leg_force_n[1], s.leg_force_n[2]])
        .fold(f64::INFINITY, f64::min);
    assert!(
        side_low > 2.0 * config.contact_threshold_n,
        "a side leg fell to {side_low:.1} N while drilling"
    );

    // After each hole the brace is the pre-drill brace again (no ratchet).
    let braced = forces_at_end(&r, Phase::HardBracing, 0);
    assert_within(
        forces_at_end(&r, Phase::DrillRetracting, 0),
        braced,
        0.15,
        "after hole 1",
    );
    assert_within(
        forces_at_end(&r, Phase::DrillRetracting, 1),
        braced,
        0.15,
        "after hole 2",
    );
}

#[test]
fn a_plan_capacity_caps_the_thrust_with_its_margin() {
    let scenario = Scenario::builtin("paper").unwrap();
    let capacity_n = 300.0;
    let r = run(
        &scenario,
        vec![Command::Brace(BraceArgs::default()), hole()],
        Some(capacity_n),
    );
    let margin = ControllerConfig::default().thrust_capacity_margin;
    let bit_peak = r
        .samples
        .iter()
        .filter(|s| s.phase == Phase::Drilling)
        .map(|s| s.bit_force_n)
        .fold(0.0f64, f64::max);
    assert!(
        bit_peak <= capacity_n * (1.0 - margin) + 25.0,
        "bit peaked at {bit_peak:.0} N with a {capacity_n} N capacity"
    );
    assert!(bit_peak > 150.0, "the bit must still cut: {bit_peak:.0} N");
    assert_eq!(outcome_of(&r, 2), Some(GoalOutcome::Succeeded));
}

#[test]
fn a_capacity_too_low_to_cut_halts_with_the_reason_and_the_depth() {
    let scenario = Scenario::builtin("paper").unwrap();
    // Below the rock's cutting threshold (100 N in `paper`): the bit presses but never cuts.
    let r = run(
        &scenario,
        vec![Command::Brace(BraceArgs::default()), hole()],
        Some(80.0),
    );
    match outcome_of(&r, 2) {
        Some(GoalOutcome::Halted {
            halt: stinger_proto::mission::SafetyHalt::DrillStalled { .. },
            depth_m,
        }) => assert!(depth_m < 0.1, "depth {depth_m}"),
        other => panic!("expected a stalled halt, got {other:?}"),
    }
    assert_eq!(
        r.outcome,
        Outcome::Done {
            phase: Phase::Braced
        }
    );
}

#[test]
fn a_roof_near_the_end_of_the_stroke_is_reached_not_timed_out() {
    for gap_m in [0.62, 0.66, 0.70] {
        let mut scenario = Scenario::builtin("paper").unwrap();
        // The paper's roof sits about 0.35 m beyond the retracted bit; a shorter drill base
        // moves it to `gap_m`, inside the 0.75 m stroke.
        scenario.robot.drill.base_reach_m -= gap_m - 0.35;
        let r = run(
            &scenario,
            vec![Command::Brace(BraceArgs::default()), hole()],
            None,
        );
        let approach = r
            .phases
            .iter()
            .find(|p| p.phase == Phase::DrillApproaching)
            .expect("the drill approached");
        assert!(
            approach.duration_s > 60.0,
            "gap {gap_m}: approach took {:.1} s, the old fixed limit was 60 s",
            approach.duration_s
        );
        assert!(
            r.events
                .iter()
                .any(|e| matches!(e.kind, EventKind::DrillContact { .. })),
            "gap {gap_m}: the bit never touched: {:?}",
            r.outcome
        );
    }
}
