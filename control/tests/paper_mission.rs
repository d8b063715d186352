//! The paper scenario reproduces the paper's Figure 5 *bracing* numbers through the real
//! controller and the simulator (section "Self-Bracing and Drilling Simulation Test"): 20/10/10 N
//! after initial bracing, 280/140/140 N after hard bracing, split 50/25/25.
//!
//! It does NOT reproduce the paper's drilling forces (1000/273/261 N, bit 239 N), and does not
//! claim to: in this planar model the drill is coaxial with the central leg, so the roof's
//! reaction presses the body onto the central leg and unloads the side legs; the paper's own
//! figures are not in static balance for a coaxial drill (239 + sin 75 deg x (273 + 261) = 755 N,
//! not 1000 N). What is checked instead is what the controller promises while drilling: the
//! central leg takes the reaction, the thrust is held below what the brace can take (no leg
//! near the safety limit), the hole reaches its 100 mm and the goal succeeds. See
//! docs/bracing.md, "Drilling forces beside the paper".

use stinger_control::runner::{paper_plan, MissionReport, Outcome, PhaseSpan, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::mission::{EventKind, GoalOutcome, Phase};
use stinger_sim::Scenario;

fn run_paper() -> MissionReport {
    let scenario = Scenario::builtin("paper").unwrap();
    let backend = SimBackend::new(&scenario, 1e-3).unwrap();
    let controller = Controller::new(ControllerConfig::default(), scenario.robot.clone()).unwrap();
    Runner::new(backend, controller, paper_plan(), RunOptions::default())
        .unwrap()
        .run()
}

fn span(r: &MissionReport, phase: Phase) -> &PhaseSpan {
    r.phases
        .iter()
        .find(|p| p.phase == phase)
        .unwrap_or_else(|| panic!("phase {phase} never ran: {:?}", r.phases))
}

fn split(f: [f64; 3]) -> [f64; 3] {
    let total: f64 = f.iter().sum();
    f.map(|x| 100.0 * x / total)
}

fn assert_paper_split(f: [f64; 3], what: &str) {
    let s = split(f);
    for (got, want) in s.iter().zip([50.0, 25.0, 25.0]) {
        assert!(
            (got - want).abs() <= 5.0,
            "{what}: split {s:?} not 50/25/25"
        );
    }
}

#[test]
fn paper_scenario_reproduces_figure_5() {
    let r = run_paper();
    assert_eq!(
        r.outcome,
        Outcome::Done {
            phase: Phase::Braced
        },
        "{:?}",
        r.phases
    );

    let initial = span(&r, Phase::InitialBracing).leg_force_n;
    let (c, l, rt) = (initial[0], initial[1], initial[2]);
    assert!(
        (15.0..=25.0).contains(&c),
        "central after initial bracing {c} N, paper 20 N"
    );
    for side in [l, rt] {
        assert!(
            (8.0..=13.0).contains(&side),
            "side after initial bracing {side} N, paper 10 N"
        );
    }
    assert_paper_split(initial, "initial bracing");

    let hard = span(&r, Phase::HardBracing).leg_force_n;
    assert!(
        (250.0..=310.0).contains(&hard[0]),
        "central after hard bracing {hard:?}"
    );
    for side in [hard[1], hard[2]] {
        assert!(
            (130.0..=155.0).contains(&side),
            "side after hard bracing {hard:?}"
        );
    }
    assert_paper_split(hard, "hard bracing");

    // The hole is drilled to depth within the brace's capacity; the central leg takes the
    // drill's reaction.
    let halt = r.events.iter().find_map(|e| match e.kind {
        EventKind::SafetyHalt { halt } => Some(halt),
        _ => None,
    });
    assert_eq!(halt, None, "no safety halt in the paper's hole");
    let reached = r.events.iter().find_map(|e| match e.kind {
        EventKind::DrillDepthReached { depth_m } => Some(depth_m),
        _ => None,
    });
    assert!(
        reached.is_some_and(|d| d >= 0.1),
        "hole depth {reached:?}, asked 0.1 m"
    );
    let drilling = span(&r, Phase::Drilling);
    let gain = [0, 1, 2].map(|i| drilling.leg_force_n[i] - hard[i]);
    assert!(
        gain[0] > gain[1] && gain[0] > gain[2],
        "reaction shares {gain:?}"
    );
    assert!(drilling.bit_force_n > 100.0, "bit {}", drilling.bit_force_n);
    let config = ControllerConfig::default();
    let ceiling = config.safety_limit_n * (1.0 - config.drill_leg_margin);
    let peak = r
        .samples
        .iter()
        .flat_map(|s| s.leg_force_n)
        .fold(0.0f64, f64::max);
    assert!(
        peak < ceiling + 30.0,
        "peak leg force {peak} N, ceiling {ceiling} N"
    );
    let succeeded = r.events.iter().any(|e| {
        matches!(
            e.kind,
            EventKind::GoalFinished {
                goal_id,
                outcome: GoalOutcome::Succeeded,
                ..
            } if goal_id.0 == 2
        )
    });
    assert!(succeeded, "the drill goal must succeed");
}

#[test]
fn the_run_is_deterministic() {
    let a = run_paper();
    let b = run_paper();
    assert_eq!(a.phases, b.phases);
    assert_eq!(a.events, b.events);
}
