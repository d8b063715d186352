//! The controller starts from the first sensor frame: never `stowed` while a leg is out, and
//! the robot's firmware bits become faults with their reasons.

use stinger_control::controller::{Controller, ControllerConfig, Input};
use stinger_proto::mission::{
    BraceArgs, Command, DrillArgs, FaultReason, FirmwareBit, Phase, RejectionCode,
};
use stinger_proto::{RobotSpec, SensorFrame, Setpoints};

fn controller() -> Controller {
    Controller::new(ControllerConfig::default(), RobotSpec::default()).expect("valid defaults")
}

/// A frame of a robot with its legs at `lengths` pressing with `forces`, side legs open.
fn frame(time_s: f64, lengths: [f64; 3], forces: [f64; 3]) -> SensorFrame {
    let config = ControllerConfig::default();
    SensorFrame {
        time_s,
        leg_length_m: lengths,
        leg_force_n: forces,
        side_angle_rad: config.open_angle_rad,
        supply_voltage_v: 24.0,
        ..Default::default()
    }
}

/// Steps `c` on `f` (times shifted per step, a little noise on the forces) for `n` steps.
fn hold(c: &mut Controller, f: SensorFrame, n: usize) -> Setpoints {
    let mut sp = Setpoints::STOP;
    for k in 0..n {
        let mut g = f;
        g.time_s += k as f64 * 1e-3;
        let wiggle = if k % 2 == 0 { 0.01 } else { -0.01 };
        g.leg_force_n = g.leg_force_n.map(|x| x + wiggle);
        g.drill.bit_force_n = 0.5 + wiggle;
        sp = c.step(g.time_s, Input::Frame(&g));
        assert_eq!(c.fault(), None, "step {k}");
    }
    sp
}

#[test]
fn started_with_legs_partly_braced_is_held_with_motors_stopped_and_releases() {
    // What a kill -9 during hard bracing leaves: legs out, side legs short of the hard force.
    let mut c = controller();
    let f = frame(12.0, [0.75, 0.84, 0.84], [201.0, 98.0, 98.0]);
    let sp = hold(&mut c, f, 50);
    assert_eq!(c.phase(), Phase::Held);
    assert!(sp.is_stopped(), "{sp:?}");
    let status = c.status();
    assert!(status.leg_contact.iter().all(|x| *x), "{status:?}");
    assert!((status.leg_force_n[0] - 201.0).abs() < 1.0);
    // Not hard-braced: drill is refused with the phase named.
    let drill = c
        .command(
            12.1,
            Command::Drill(DrillArgs {
                depth_m: 0.05,
                thrust_n: 1000.0,
                align_rad: None,
            }),
        )
        .expect_err("drill from held");
    assert_eq!(drill.code, RejectionCode::WrongPhase);
    assert!(drill.reason.contains("held"), "{}", drill.reason);
    // Abort changes nothing; release retracts the legs.
    c.command(12.1, Command::Abort).expect("abort in held");
    assert_eq!(c.phase(), Phase::Held);
    c.command(12.1, Command::Release).expect("release in held");
    assert_eq!(c.phase(), Phase::Releasing);
    let sp = hold(
        &mut c,
        frame(12.2, [0.75, 0.84, 0.84], [201.0, 98.0, 98.0]),
        2,
    );
    assert!(
        sp.leg_velocity_mps.iter().all(|v| *v < 0.0),
        "every leg retracts: {sp:?}"
    );
}

#[test]
fn started_hard_braced_is_braced_and_drill_is_accepted() {
    let mut c = controller();
    let f = frame(40.0, [0.75, 0.84, 0.84], [280.0, 150.0, 150.0]);
    hold(&mut c, f, 50);
    assert_eq!(c.phase(), Phase::Braced);
    assert!(c.status().leg_hard_braced.iter().all(|x| *x));
    c.command(
        40.1,
        Command::Drill(DrillArgs {
            depth_m: 0.05,
            thrust_n: 1000.0,
            align_rad: None,
        }),
    )
    .expect("drill from a sensed hard brace");
    assert_eq!(c.phase(), Phase::DrillAligning);
}

#[test]
fn started_with_legs_out_and_unloaded_is_held_and_brace_finishes_bracing() {
    let mut c = controller();
    let f = frame(1.0, [0.70, 0.70, 0.70], [0.0; 3]);
    hold(&mut c, f, 10);
    assert_eq!(c.phase(), Phase::Held);
    c.command(1.1, Command::Brace(BraceArgs::default()))
        .expect("brace from held");
    // The side legs already stand open: bracing starts at once.
    assert_eq!(c.phase(), Phase::InitialBracing);
}

#[test]
fn started_stowed_is_stowed() {
    let spec = RobotSpec::default();
    let mut c = controller();
    let mut f = frame(0.0, [spec.legs.min_length_m; 3], [0.0; 3]);
    f.side_angle_rad = [spec.side_joints.min_angle_rad; 2];
    f.side_limit_min = [true; 2];
    hold(&mut c, f, 10);
    assert_eq!(c.phase(), Phase::Stowed);
}

#[test]
fn firmware_stop_bits_while_moving_fault_with_the_bit_named() {
    for (bit, set) in [
        (FirmwareBit::Estop, (true, false, false)),
        (FirmwareBit::Watchdog, (false, true, false)),
        (FirmwareBit::MotorsDisabled, (false, false, true)),
    ] {
        let mut c = controller();
        let f = frame(1.0, [0.70, 0.70, 0.70], [3.0; 3]);
        hold(&mut c, f, 10);
        // The bits are expected at rest (a watchdog that tripped while no agent ran).
        let mut g = f;
        g.time_s = 1.02;
        g.drill.bit_force_n = 0.3;
        g.leg_force_n = [3.3, 3.4, 3.5];
        (
            g.firmware.estop_latched,
            g.firmware.watchdog_tripped,
            g.firmware.motors_disabled,
        ) = set;
        c.step(g.time_s, Input::Frame(&g));
        assert_eq!(c.phase(), Phase::Held, "{bit:?} at rest");
        c.command(1.03, Command::Brace(BraceArgs::default()))
            .expect("brace");
        g.time_s = 1.04;
        g.drill.bit_force_n = 0.4;
        g.leg_force_n = [3.6, 3.7, 3.8];
        let mut sp = c.step(g.time_s, Input::Frame(&g));
        if bit == FirmwareBit::Watchdog {
            // One late command is forgiven; a watchdog that stays tripped is not.
            assert_eq!(c.fault(), None);
            g.time_s = 1.2;
            g.leg_force_n = [3.9, 4.0, 4.1];
            sp = c.step(g.time_s, Input::Frame(&g));
        }
        assert!(sp.is_stopped());
        assert_eq!(
            c.fault(),
            Some(FaultReason::Firmware {
                bit,
                phase: Phase::InitialBracing
            })
        );
        assert!(c.fault().unwrap().to_string().contains("firmware"));
        // Disabled drivers must come back before a reset; the latch and the watchdog are
        // cleared by the reset itself.
        let reset = c.command(1.25, Command::Reset);
        assert_eq!(
            reset.is_err(),
            bit == FirmwareBit::MotorsDisabled,
            "{reset:?}"
        );
    }
}
