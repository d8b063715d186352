//! The paper scenario reproduces the paper's Figure 5 numbers through the real controller and
//! the simulator (section "Self-Bracing and Drilling Simulation Test").

use stinger_control::runner::{paper_plan, MissionReport, Outcome, PhaseSpan, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::mission::{EventKind, GoalOutcome, Phase, SafetyHalt};
use stinger_proto::Leg;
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

    // Drilling halts at the safety limit, and the central leg takes the drill's reaction.
    let halt = r.events.iter().find_map(|e| match e.kind {
        EventKind::SafetyHalt { halt } => Some(halt),
        _ => None,
    });
    assert!(
        matches!(halt, Some(SafetyHalt::LegOverload { leg: Leg::Central, force_n }) if force_n > 1000.0),
        "{halt:?}"
    );
    let drilling = span(&r, Phase::Drilling);
    let gain = [0, 1, 2].map(|i| drilling.leg_force_n[i] - hard[i]);
    assert!(
        gain[0] > gain[1] && gain[0] > gain[2],
        "reaction shares {gain:?}"
    );
    assert!(drilling.bit_force_n > 100.0, "bit {}", drilling.bit_force_n);
    let peak = r
        .samples
        .iter()
        .flat_map(|s| s.leg_force_n)
        .fold(0.0f64, f64::max);
    assert!(peak < 1050.0, "peak leg force {peak} N");
    let halted = r.events.iter().any(|e| {
        matches!(
            e.kind,
            EventKind::GoalFinished {
                outcome: GoalOutcome::Halted { .. },
                ..
            }
        )
    });
    assert!(halted, "the drill goal must end halted");
}

#[test]
fn the_run_is_deterministic() {
    let a = run_paper();
    let b = run_paper();
    assert_eq!(a.phases, b.phases);
    assert_eq!(a.events, b.events);
}
