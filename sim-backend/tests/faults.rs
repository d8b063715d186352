//! Every fault kind, injected now or scheduled by the scenario, shows in the sensor frames.

mod common;
use common::*;
use stinger_proto::{Leg, Setpoints, Side};
use stinger_sim::{FaultEvent, FaultKind, ForceSensor, Scenario, ScheduledFault, Simulator};

fn braced() -> Simulator {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    brace(&mut sim, 75f64.to_radians());
    sim
}

#[test]
fn force_sensor_dropout_freeze_and_nan_show_in_the_frames() {
    let mut sim = braced();
    sim.inject(FaultKind::ForceSensorDropout {
        sensor: ForceSensor::Left,
    });
    sim.inject(FaultKind::ForceSensorNan {
        sensor: ForceSensor::Right,
    });
    let f = run(&mut sim, &Setpoints::STOP, 10);
    assert_eq!(f.leg_force_n[1], 0.0);
    assert!(sim.truth().leg_axial_force_n[1] > 100.0);
    assert!(f.leg_force_n[2].is_nan());
    sim.inject(FaultKind::ForceSensorFreeze {
        sensor: ForceSensor::Central,
    });
    let frozen = run(&mut sim, &Setpoints::STOP, 1).leg_force_n[0];
    let push = Setpoints {
        leg_velocity_mps: [0.002, 0.0, 0.0],
        ..Setpoints::STOP
    };
    let f = run(&mut sim, &push, 500);
    assert_eq!(f.leg_force_n[0], frozen);
    assert!(
        sim.truth().leg_axial_force_n[0] > frozen + 50.0,
        "the true force grew"
    );
}

#[test]
fn a_stalled_actuator_does_not_move_when_commanded() {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    sim.inject(FaultKind::ActuatorStall { leg: Leg::Left });
    let sp = Setpoints {
        leg_velocity_mps: [0.01; 3],
        ..Setpoints::STOP
    };
    let before = *sim.frame();
    let f = run(&mut sim, &sp, 1000);
    assert_eq!(f.leg_length_m[1], before.leg_length_m[1]);
    assert!(f.leg_length_m[2] > before.leg_length_m[2] + 0.009);
    assert!(sim.truth().actuator_stalled[1]);
}

#[test]
fn a_crumbling_wall_makes_the_tip_slip_and_its_force_fall() {
    let mut sim = braced();
    let before = *sim.frame();
    sim.inject(FaultKind::TipSlip {
        leg: Leg::Right,
        depth_m: 0.01,
    });
    let f = run(&mut sim, &Setpoints::STOP, 200);
    assert!(
        f.leg_force_n[2] < 0.2 * before.leg_force_n[2],
        "{:?} -> {:?}",
        before.leg_force_n,
        f.leg_force_n
    );
}

#[test]
fn an_encoder_glitch_offsets_the_reading_for_its_duration() {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    sim.inject(FaultKind::EncoderGlitch {
        side: Side::Left,
        offset_rad: 0.5,
        duration_s: 0.1,
    });
    let f = run(&mut sim, &Setpoints::STOP, 50);
    let truth = sim.truth().side_angle_rad[0];
    assert!((f.side_angle_rad[0] - truth - 0.5).abs() < 0.02, "{f:?}");
    assert!((f.side_angle_rad[1] - truth).abs() < 0.02);
    let f = run(&mut sim, &Setpoints::STOP, 100);
    assert!(
        (f.side_angle_rad[0] - truth).abs() < 0.02,
        "the glitch is over"
    );
}

#[test]
fn scheduled_faults_fire_by_time_and_by_event() {
    let mut s = Scenario::builtin("paper").unwrap();
    s.faults = vec![
        ScheduledFault {
            at_s: Some(0.5),
            on_event: None,
            fault: FaultKind::SupplyVoltageDrop {
                drop_v: 6.0,
                duration_s: Some(1.0),
            },
        },
        ScheduledFault {
            at_s: None,
            on_event: Some(FaultEvent::AllLegsContact),
            fault: FaultKind::ForceSensorNan {
                sensor: ForceSensor::Central,
            },
        },
    ];
    let mut sim = Simulator::new(&s).unwrap();
    let v0 = run(&mut sim, &Setpoints::STOP, 400).supply_voltage_v;
    let v1 = run(&mut sim, &Setpoints::STOP, 200).supply_voltage_v;
    assert!((v0 - v1 - 6.0).abs() < 0.2, "{v0} -> {v1}");
    let v2 = run(&mut sim, &Setpoints::STOP, 1000).supply_voltage_v;
    assert!((v2 - v0).abs() < 0.2, "sag over: {v0} -> {v2}");
    assert!(!sim.frame().leg_force_n[0].is_nan());
    open(&mut sim, 75f64.to_radians());
    let extend = Setpoints {
        leg_velocity_mps: [0.005; 3],
        ..Setpoints::STOP
    };
    for _ in 0..60000 {
        if sim.fault_log().len() == 2 {
            break;
        }
        sim.step(&extend, DT);
    }
    let f = sim.step(&Setpoints::STOP, DT);
    assert!(sim.truth().legs.iter().all(|c| c.in_contact));
    assert!(f.leg_force_n[0].is_nan());
    assert_eq!(sim.fault_log().len(), 2);
}
