//! The one stepper: the time rule (frame time, else the nominal period per step), writes, and
//! the e-stop carried to the robot, over a scripted backend.

use std::collections::VecDeque;

use stinger_control::backend::{Backend, BackendError, LinkHealth, SensorTraits};
use stinger_control::controller::{Controller, ControllerConfig};
use stinger_control::Stepper;
use stinger_proto::mission::{Command, FaultReason, Phase};
use stinger_proto::{RobotSpec, SensorFrame, Setpoints};

/// What a scripted read returns.
#[derive(Debug, Clone, Copy)]
enum Read {
    Frame(f64),
    Nothing,
    Down,
}

#[derive(Debug, Default)]
struct Scripted {
    reads: VecDeque<Read>,
    writes: Vec<Setpoints>,
    estops: u32,
    clears: u32,
    deactivated: bool,
}

impl Scripted {
    fn frame(time_s: f64, k: usize) -> SensorFrame {
        let spec = RobotSpec::default();
        let wiggle = if k.is_multiple_of(2) { 0.1 } else { 0.2 };
        let mut f = SensorFrame {
            time_s,
            leg_length_m: [spec.legs.min_length_m; 3],
            leg_force_n: [wiggle; 3],
            side_angle_rad: [spec.side_joints.min_angle_rad; 2],
            side_limit_min: [true; 2],
            supply_voltage_v: 24.0,
            ..Default::default()
        };
        f.drill.bit_force_n = wiggle;
        f
    }
}

impl Backend for Scripted {
    fn configure(&mut self) -> Result<SensorTraits, BackendError> {
        Ok(SensorTraits::default())
    }
    fn read(&mut self) -> Result<Option<SensorFrame>, BackendError> {
        let k = self.writes.len();
        match self.reads.pop_front().unwrap_or(Read::Nothing) {
            Read::Frame(t) => Ok(Some(Self::frame(t, k))),
            Read::Nothing => Ok(None),
            Read::Down => Err(BackendError::LinkLost("scripted".into())),
        }
    }
    fn write(&mut self, setpoints: &Setpoints) -> Result<(), BackendError> {
        self.writes.push(*setpoints);
        Ok(())
    }
    fn deactivate(&mut self) -> Result<(), BackendError> {
        self.deactivated = true;
        Ok(())
    }
    fn estop(&mut self) -> Result<(), BackendError> {
        self.estops += 1;
        Ok(())
    }
    fn clear_estop(&mut self) -> Result<(), BackendError> {
        self.clears += 1;
        Ok(())
    }
    fn link_health(&self) -> LinkHealth {
        LinkHealth::Up
    }
}

fn controller() -> Controller {
    Controller::new(ControllerConfig::default(), RobotSpec::default()).expect("defaults")
}

#[test]
fn time_follows_frames_and_advances_by_the_nominal_period_without_one() {
    let mut b = Scripted {
        reads: [
            Read::Frame(5.0),
            Read::Nothing,
            Read::Nothing,
            Read::Frame(5.010),
        ]
        .into(),
        ..Default::default()
    };
    let mut c = controller();
    let mut s = Stepper::new(0.002);
    let mut events = Vec::new();
    let times: Vec<f64> = (0..4)
        .map(|_| s.step(&mut b, &mut c, &mut events).time_s)
        .collect();
    assert_eq!(times, vec![5.0, 5.002, 5.004, 5.010]);
    // Written on each frame; between frames the robot keeps the last command.
    assert_eq!(b.writes.len(), 2, "{:?}", b.writes);
    assert_eq!(c.phase(), Phase::Stowed);
}

#[test]
fn a_frame_clock_behind_controller_time_never_takes_time_backwards() {
    // A rebooted board restarts its clock at zero.
    let mut b = Scripted {
        reads: [
            Read::Frame(30.0),
            Read::Down,
            Read::Frame(0.1),
            Read::Frame(0.2),
        ]
        .into(),
        ..Default::default()
    };
    let mut c = controller();
    let mut s = Stepper::new(0.001);
    let mut events = Vec::new();
    let mut last = f64::NEG_INFINITY;
    for _ in 0..4 {
        let t = s.step(&mut b, &mut c, &mut events).time_s;
        assert!(t > last, "{t} after {last}");
        last = t;
    }
    assert!((last - 30.102).abs() < 1e-9, "{last}");
}

#[test]
fn silence_faults_after_the_link_time_out_in_mission_time() {
    let timeout_s = ControllerConfig::default().link_timeout_s;
    let dt = 0.001;
    let mut b = Scripted {
        reads: [Read::Frame(1.0)].into(),
        ..Default::default()
    };
    let mut c = controller();
    let mut s = Stepper::new(dt);
    let mut events = Vec::new();
    s.step(&mut b, &mut c, &mut events);
    let mut steps = 0;
    while c.phase() != Phase::Fault {
        s.step(&mut b, &mut c, &mut events);
        steps += 1;
        assert!(steps < 100_000, "no time-out");
    }
    let waited = steps as f64 * dt;
    assert!(
        waited > timeout_s && waited <= timeout_s + 2.0 * dt,
        "{waited} s for a {timeout_s} s time-out"
    );
    assert_eq!(
        c.fault(),
        Some(FaultReason::LinkLost {
            phase: Phase::Stowed
        })
    );
}

#[test]
fn estop_reaches_the_robot_at_once_and_reset_releases_it() {
    let mut b = Scripted {
        reads: [Read::Frame(1.0), Read::Frame(1.001)].into(),
        ..Default::default()
    };
    let mut c = controller();
    let mut s = Stepper::new(0.001);
    let mut events = Vec::new();
    s.step(&mut b, &mut c, &mut events);
    s.command(&mut b, &mut c, Command::Estop, &mut events)
        .expect("estop is never refused");
    assert_eq!(b.estops, 1, "latched before the next step");
    s.step(&mut b, &mut c, &mut events);
    assert_eq!(b.estops, 1, "latched once");
    assert!(b.writes.last().is_some_and(Setpoints::is_stopped));
    s.command(&mut b, &mut c, Command::Reset, &mut events)
        .expect("reset");
    assert_eq!(b.clears, 1);
    assert_eq!(c.phase(), Phase::Stowed);
    s.stop(&mut b);
    assert!(b.deactivated);
}
