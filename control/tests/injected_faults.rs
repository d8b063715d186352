//! Each fault the simulator can inject leads to the right fault reason within a stated time,
//! the robot stops in a safe state (motors stopped, still braced), and `reset` leaves `Fault`
//! only once the cause is gone.
//!
//! Stated detection times (paper scenario, 1 kHz): NaN, dead and frozen force sensors, encoder
//! glitches and supply sags within 10 ms; a stalled actuator within 0.7 s (the 0.5 s freeze
//! time); a slipping tip within 0.5 s; a lost link at the next step.

use stinger_control::runner::{paper_plan, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_proto::mission::{
    BraceArgs, Command, FaultReason, Phase, RejectionCode, Sensor, SensorProblem,
};
use stinger_proto::{Leg, Side};
use stinger_sim::{FaultKind, ForceSensor};

mod common;
use common::{detect, runner};

type PaperRunner = Runner<SimBackend>;

fn run_until(r: &mut PaperRunner, phase: Phase) {
    while r.controller().phase() != phase {
        assert!(
            r.step().is_none() || r.controller().phase() == phase,
            "ended before {phase}"
        );
        assert!(r.time_s() < 300.0, "never reached {phase}");
    }
}

fn braced() -> PaperRunner {
    let mut r = runner(vec![Command::Brace(BraceArgs::default())]);
    run_until(&mut r, Phase::Braced);
    r
}

#[test]
fn force_sensor_nan_dropout_and_freeze_are_named_sensor_faults() {
    let cases = [
        (
            FaultKind::ForceSensorNan {
                sensor: ForceSensor::Left,
            },
            Sensor::LegForce(Leg::Left),
            SensorProblem::NotFinite,
        ),
        (
            FaultKind::ForceSensorDropout {
                sensor: ForceSensor::Right,
            },
            Sensor::LegForce(Leg::Right),
            SensorProblem::Dead,
        ),
        (
            FaultKind::ForceSensorFreeze {
                sensor: ForceSensor::Central,
            },
            Sensor::LegForce(Leg::Central),
            SensorProblem::Frozen,
        ),
        (
            FaultKind::ForceSensorFreeze {
                sensor: ForceSensor::Bit,
            },
            Sensor::BitForce,
            SensorProblem::Frozen,
        ),
    ];
    for (fault, sensor, problem) in cases {
        let mut r = braced();
        let (reason, _) = detect(&mut r, fault, 0.01);
        assert_eq!(
            reason,
            FaultReason::SensorBad {
                sensor,
                problem,
                phase: Phase::Braced
            },
            "{fault:?}"
        );
        // A braced robot stays braced: the legs keep their force after the stop.
        let truth = r.backend().simulator().truth().leg_axial_force_n;
        assert!(truth.iter().all(|f| *f > 100.0), "{truth:?}");
        // The sensor is still bad: reset is refused (a frozen value is only seen over time, so
        // only the NaN case is checked here).
        if problem == SensorProblem::NotFinite {
            r.step();
            let e = r.command(Command::Reset).unwrap_err();
            assert_eq!(e.code, RejectionCode::FaultPersists);
            assert_eq!(r.controller().phase(), Phase::Fault);
        }
    }
}

#[test]
fn a_stalled_actuator_is_caught_while_extending() {
    let mut r = runner(vec![Command::Brace(BraceArgs::default())]);
    run_until(&mut r, Phase::InitialBracing);
    for _ in 0..1000 {
        r.step();
    }
    let (reason, dt) = detect(&mut r, FaultKind::ActuatorStall { leg: Leg::Right }, 0.7);
    assert_eq!(
        reason,
        FaultReason::ActuatorStalled {
            leg: Leg::Right,
            phase: Phase::InitialBracing
        }
    );
    assert!(dt >= 0.4, "detected after {dt} s");
}

#[test]
fn a_slipping_tip_is_contact_loss_or_slip_while_braced_and_drilling() {
    let mut r = braced();
    let (reason, _) = detect(
        &mut r,
        FaultKind::TipSlip {
            leg: Leg::Left,
            depth_m: 0.01,
        },
        0.5,
    );
    assert!(
        matches!(
            reason,
            FaultReason::ContactLost { leg: Leg::Left, .. }
                | FaultReason::LegSlipping { leg: Leg::Left, .. }
        ),
        "{reason:?}"
    );
    let mut r = runner(paper_plan());
    run_until(&mut r, Phase::Drilling);
    for _ in 0..2000 {
        r.step();
    }
    let (reason, _) = detect(
        &mut r,
        FaultKind::TipSlip {
            leg: Leg::Right,
            depth_m: 0.01,
        },
        0.5,
    );
    assert!(
        matches!(
            reason,
            FaultReason::ContactLost {
                leg: Leg::Right,
                phase: Phase::Drilling,
                ..
            } | FaultReason::LegSlipping {
                leg: Leg::Right,
                phase: Phase::Drilling,
                ..
            }
        ),
        "{reason:?}"
    );
    // The bit stopped with the fault.
    assert!(!r.controller().last_setpoints().drill_spin);
}

#[test]
fn an_encoder_glitch_faults_and_reset_returns_to_braced_once_it_is_over() {
    let mut r = braced();
    let (reason, _) = detect(
        &mut r,
        FaultKind::EncoderGlitch {
            side: Side::Right,
            offset_rad: 0.5,
            duration_s: 0.2,
        },
        0.01,
    );
    // The glitch moves the reading past the joint's range here, or else makes it jump.
    assert!(
        matches!(
            reason,
            FaultReason::SensorBad {
                sensor: Sensor::SideAngle(Side::Right),
                problem: SensorProblem::Jump | SensorProblem::OutOfRange,
                phase: Phase::Braced
            }
        ),
        "{reason:?}"
    );
    for _ in 0..300 {
        r.step();
    }
    r.command(Command::Reset).unwrap();
    assert_eq!(r.controller().phase(), Phase::Braced);
}

#[test]
fn a_supply_sag_faults() {
    let mut r = braced();
    let (reason, _) = detect(
        &mut r,
        FaultKind::SupplyVoltageDrop {
            drop_v: 10.0,
            duration_s: Some(0.5),
        },
        0.01,
    );
    assert!(
        matches!(reason, FaultReason::SupplyLow { .. }),
        "{reason:?}"
    );
    assert!(r.command(Command::Reset).is_err(), "the sag is still on");
    for _ in 0..600 {
        r.step();
    }
    r.command(Command::Reset).unwrap();
    assert_eq!(r.controller().phase(), Phase::Braced);
}

#[test]
fn a_lost_link_faults_at_once_and_reset_waits_for_it() {
    let mut r = braced();
    r.backend_mut().set_link_up(false);
    r.step();
    assert_eq!(
        r.controller().fault(),
        Some(FaultReason::LinkLost {
            phase: Phase::Braced
        })
    );
    assert!(r.command(Command::Reset).is_err());
    r.backend_mut().set_link_up(true);
    r.step();
    r.command(Command::Reset).unwrap();
    assert_eq!(r.controller().phase(), Phase::Braced);
}
