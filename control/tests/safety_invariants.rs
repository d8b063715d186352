//! Safety invariants, checked at every step of whole missions over many seeded random tunnels
//! and placements, the built-in shapes and the six real Koutzi mine sections:
//! - the drill never rotates unless the robot is braced (commanded or true);
//! - no true leg force exceeds the safety limit by more than `FORCE_MARGIN`;
//! - no side joint is driven into a limit switch (targets stay inside the margin, and the upper
//!   switch is never pressed);
//! - every run ends done or in `Fault` with a reason: never stuck, never panicking.

use stinger_control::runner::{paper_plan, Outcome, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::mission::{Command, Phase};
use stinger_sim::{random_scenario, Scenario};

/// How far past the safety limit a true leg force may go (the halt takes a step, the drill
/// unloads over a few): 10 %.
const FORCE_MARGIN: f64 = 0.10;

fn check(scenario: &Scenario) -> Outcome {
    let config = ControllerConfig::default();
    let limit_n = config.safety_limit_n * (1.0 + FORCE_MARGIN);
    let (lo, hi) = config.side_target_range_rad(&scenario.robot);
    let backend = SimBackend::new(scenario, 1e-3).unwrap();
    let controller = Controller::new(config, scenario.robot.clone()).unwrap();
    let mut plan = paper_plan();
    plan.push(Command::Release);
    let options = RunOptions {
        // Holes are drilled to depth now, at the thrust the brace allows: up to ~6 min each.
        max_time_s: 1500.0,
        sample_every: 0,
        ..Default::default()
    };
    let mut runner = Runner::new(backend, controller, plan, options).unwrap();
    let name = &scenario.name;
    loop {
        let done = runner.step().cloned();
        let phase = runner.controller().phase();
        let sp = *runner.controller().last_setpoints();
        let truth = runner.backend().simulator().truth();
        let frame = *runner.backend().simulator().frame();
        assert!(
            !sp.drill_spin || phase.is_braced_family(),
            "{name}: spin commanded in {phase} at {}",
            runner.time_s()
        );
        assert!(
            !truth.drill_spinning || phase.is_braced_family() || phase == Phase::Fault,
            "{name}: bit spinning in {phase}"
        );
        for (i, f) in truth.leg_axial_force_n.iter().enumerate() {
            assert!(
                *f <= limit_n,
                "{name}: leg {i} force {f} N at {} in {phase}",
                runner.time_s()
            );
        }
        for t in sp.side_angle_target_rad.iter().flatten() {
            assert!((lo..=hi).contains(t), "{name}: side target {t} rad");
        }
        assert!(
            !frame.side_limit_max.iter().any(|p| *p),
            "{name}: upper limit switch pressed in {phase}"
        );
        if let Some(outcome) = done {
            return outcome;
        }
    }
}

fn assert_ends_well(outcome: &Outcome, name: &str) {
    match outcome {
        Outcome::Done { phase } => assert!(
            matches!(phase, Phase::Braced | Phase::Stowed),
            "{name}: done in {phase}"
        ),
        Outcome::Fault { text, .. } => assert!(!text.is_empty(), "{name}: fault without reason"),
        other => panic!("{name}: ended {other:?}"),
    }
}

#[test]
fn random_tunnels_keep_the_invariants() {
    let mut done = 0;
    let seeds = 0..6u64;
    let n = seeds.clone().count();
    for seed in seeds {
        let s = random_scenario(seed);
        let outcome = check(&s);
        assert_ends_well(&outcome, &s.name);
        if matches!(outcome, Outcome::Done { .. }) {
            done += 1;
        } else {
            eprintln!("{}: {outcome:?}", s.name);
        }
    }
    // Faults are allowed by the invariants, but the policy should work in most tunnels.
    assert!(
        done * 2 >= n,
        "only {done} of {n} random missions completed"
    );
}

#[test]
fn builtin_shapes_and_mine_sections_keep_the_invariants() {
    for name in Scenario::builtin_names() {
        let s = Scenario::builtin(name).unwrap();
        let outcome = check(&s);
        eprintln!("{name}: {outcome:?}");
        assert_ends_well(&outcome, name);
    }
}
