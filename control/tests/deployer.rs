//! The deployment robot is explicit: the simulator's holder is gripped, eased and released as
//! an input of the world, and the runner's stand-in lets go in hard bracing and grips again
//! when release starts.

use stinger_control::runner::{paper_plan, Outcome, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::mission::{Command, Phase};
use stinger_sim::{Scenario, Simulator};

#[test]
fn the_stand_in_lets_go_in_hard_bracing_and_grips_again_on_release() {
    let scenario = Scenario::builtin("paper").unwrap();
    let backend = SimBackend::new(&scenario, 1e-3).unwrap();
    let controller = Controller::new(ControllerConfig::default(), scenario.robot.clone()).unwrap();
    let mut r = Runner::new(backend, controller, paper_plan(), RunOptions::default()).unwrap();
    let mut released_in = None;
    while r.step().is_none() {
        if released_in.is_none() && !r.backend().simulator().holder_engaged() {
            released_in = Some(r.controller().phase());
        }
    }
    assert_eq!(released_in, Some(Phase::HardBracing));
    assert!(matches!(r.outcome(), Some(Outcome::Done { .. })));
    r.command(Command::Release).expect("release when braced");
    r.step();
    assert_eq!(r.controller().phase(), Phase::Releasing);
    assert!(r.backend().simulator().holder_engaged(), "gripped again");
}

#[test]
fn without_a_deployer_the_holder_keeps_its_grip() {
    let scenario = Scenario::builtin("paper").unwrap();
    let backend = SimBackend::new(&scenario, 1e-3).unwrap();
    let controller = Controller::new(ControllerConfig::default(), scenario.robot.clone()).unwrap();
    let mut r = Runner::new(
        backend,
        controller,
        vec![Command::Brace(Default::default())],
        RunOptions::default(),
    )
    .unwrap()
    .with_deployer(None);
    while r.step().is_none() {}
    assert!(r.backend().simulator().holder_engaged());
}

#[test]
fn easing_the_grip_checks_its_fraction_and_changes_nothing_on_bad_input() {
    let scenario = Scenario::builtin("paper").unwrap();
    let mut sim = Simulator::new(&scenario).unwrap();
    for bad in [-0.1, 1.5, f64::NAN] {
        let e = sim.ease(bad).expect_err("out of range");
        assert!(e.to_string().contains("load_fraction"), "{e}");
        assert_eq!(sim.holder_load_fraction(), 1.0);
    }
    sim.ease(0.25).expect("a quarter");
    assert_eq!(sim.holder_load_fraction(), 0.25);
    sim.release();
    assert_eq!(sim.holder_load_fraction(), 0.0);
    sim.grip();
    assert_eq!(sim.holder_load_fraction(), 1.0);
}
