//! The hand-over in the simulated world: the holder eases its load in checked steps, the legs
//! re-brace as the body's weight moves onto them, and a brace that would not hold on its own is
//! refused before the holder lets go, with the holder gripping again: no body falls.

use stinger_control::runner::{paper_plan, MissionReport, Outcome, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::mission::{Command, EventKind, FaultReason, Phase};
use stinger_sim::Scenario;

/// Runs `plan` and checks at every step that the body never moves more than `max_drop_m` from
/// where it was placed; returns the report.
fn run_watching(scenario: &Scenario, plan: Vec<Command>, max_drop_m: f64) -> MissionReport {
    let backend = SimBackend::new(scenario, 1e-3).unwrap();
    let controller = Controller::new(ControllerConfig::default(), scenario.robot.clone()).unwrap();
    let options = RunOptions {
        max_time_s: 1500.0,
        sample_every: 0,
        ..Default::default()
    };
    let mut runner = Runner::new(backend, controller, plan, options).unwrap();
    let start = scenario.placement;
    loop {
        let done = runner.step().is_some();
        let pose = runner.backend().simulator().truth().pose;
        let moved = ((pose.x_m - start.x_m).powi(2) + (pose.y_m - start.y_m).powi(2)).sqrt();
        assert!(
            moved <= max_drop_m,
            "{}: body moved {:.1} mm in {} at {:.2} s (holder at {:.2})",
            scenario.name,
            moved * 1000.0,
            runner.controller().phase(),
            runner.time_s(),
            runner.backend().simulator().holder_load_fraction()
        );
        if done {
            return runner.into_report();
        }
    }
}

fn load_steps(r: &MissionReport) -> Vec<f64> {
    r.events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::LoadStepHeld { load_fraction } => Some(load_fraction),
            _ => None,
        })
        .collect()
}

/// A rectangular drift with the body's weight in the section's plane, tilted so the central
/// tip must carry some of it along the floor by friction (a sloping section).
fn sloping(mu: f64, tilt_rad: f64) -> Scenario {
    let mut s = Scenario::builtin("rectangle").unwrap();
    s.name = format!("rectangle tilted {:.0} deg, mu {mu}", tilt_rad.to_degrees());
    s.gravity_mps2 = [9.81 * tilt_rad.sin(), -9.81 * tilt_rad.cos()];
    s.rock.friction_mu = mu;
    s
}

#[test]
fn a_brace_that_holds_is_handed_over_in_four_checked_steps_then_drilled() {
    let s = sloping(0.6, 0.2);
    let r = run_watching(&s, paper_plan(), 0.01);
    assert!(matches!(r.outcome, Outcome::Done { .. }), "{:?}", r.outcome);
    assert_eq!(load_steps(&r), vec![0.75, 0.5, 0.25, 0.0]);
    let verified = r
        .events
        .iter()
        .position(|e| e.kind == EventKind::BraceVerified)
        .expect("brace verified");
    let drilling = r
        .events
        .iter()
        .position(|e| {
            matches!(
                e.kind,
                EventKind::PhaseChanged {
                    to: Phase::DrillAligning,
                    ..
                }
            )
        })
        .expect("drilled");
    assert!(
        verified < drilling,
        "drilling began before the brace was verified"
    );
}

#[test]
fn a_brace_that_would_slip_is_refused_before_the_holder_lets_go_and_the_holder_grips_again() {
    // The floor is slick and the weight pulls along it: the brace holds only while held.
    let s = sloping(0.05, 0.5);
    let r = run_watching(&s, paper_plan(), 0.01);
    let Outcome::Fault { reason, text } = &r.outcome else {
        panic!("{}: expected a refusal, got {:?}", s.name, r.outcome);
    };
    assert!(
        matches!(
            reason,
            FaultReason::HandOverRefused { load_fraction, .. } if *load_fraction > 0.0
        ),
        "{text}"
    );
    let regrip = r.events.iter().rev().find_map(|e| match e.kind {
        EventKind::HolderRequested { load_fraction } => Some(load_fraction),
        _ => None,
    });
    assert_eq!(regrip, Some(1.0), "the holder is asked to grip again");
    assert!(
        !r.events.iter().any(|e| matches!(
            e.kind,
            EventKind::PhaseChanged {
                to: Phase::DrillAligning,
                ..
            }
        )),
        "never drilled"
    );
    eprintln!("{}: {text}", s.name);
}

#[test]
fn a_refused_hand_over_ends_with_the_legs_retracted_while_held() {
    let s = sloping(0.05, 0.5);
    let backend = SimBackend::new(&s, 1e-3).unwrap();
    let controller = Controller::new(ControllerConfig::default(), s.robot.clone()).unwrap();
    let mut runner = Runner::new(
        backend,
        controller,
        vec![Command::Brace(Default::default())],
        RunOptions::default(),
    )
    .unwrap();
    while runner.step().is_none() {}
    assert_eq!(runner.controller().phase(), Phase::Fault);
    runner.command(Command::Reset).unwrap();
    runner.command(Command::Release).unwrap();
    for _ in 0..120_000 {
        runner.step();
        if runner.controller().phase() == Phase::Stowed {
            break;
        }
    }
    assert_eq!(runner.controller().phase(), Phase::Stowed);
    assert!(runner.backend().simulator().holder_engaged());
}

#[test]
fn an_imu_fitted_robot_hands_over_without_false_alarms() {
    let mut s = sloping(0.6, 0.2);
    s.sensors.imu = true;
    let backend = SimBackend::new(&s, 1e-3).unwrap();
    assert!(
        backend.simulator().frame().imu.is_some(),
        "the frame carries the IMU"
    );
    let r = run_watching(&s, paper_plan(), 0.01);
    assert!(matches!(r.outcome, Outcome::Done { .. }), "{:?}", r.outcome);
    assert_eq!(load_steps(&r), vec![0.75, 0.5, 0.25, 0.0]);
}
