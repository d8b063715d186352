//! A minimal bracing routine (the paper's four phases, without the agent) for the tests.
#![allow(dead_code)]

use stinger_proto::{SensorFrame, Setpoints};
use stinger_sim::Simulator;

/// Simulation step of every test, 1 kHz.
pub const DT: f64 = 1.0e-3;

/// Steps `n` times with fixed setpoints; returns the last frame.
pub fn run(sim: &mut Simulator, sp: &Setpoints, n: usize) -> SensorFrame {
    let mut f = *sim.frame();
    for _ in 0..n {
        f = sim.step(sp, DT);
    }
    f
}

/// Turns both side joints to `angle` and waits until they are there.
pub fn open(sim: &mut Simulator, angle: f64) {
    let sp = Setpoints {
        side_angle_target_rad: [Some(angle); 2],
        ..Setpoints::STOP
    };
    for _ in 0..6000 {
        sim.step(&sp, DT);
        let a = sim.truth().side_angle_rad;
        if (a[0] - angle).abs() < 1e-4 && (a[1] - angle).abs() < 1e-4 {
            return;
        }
    }
    panic!("joints did not open: {:?}", sim.truth().side_angle_rad);
}

/// Extends every leg at `speed` until its own force passes `threshold` (then stops it), as the
/// paper's bracing phases do. Returns the time taken, or panics after `max_s`.
pub fn push_until(sim: &mut Simulator, speed: f64, threshold: f64, max_s: f64) -> f64 {
    let t0 = sim.time_s();
    let mut done = [false; 3];
    let mut f = *sim.frame();
    while !done.iter().all(|d| *d) {
        let mut sp = Setpoints::STOP;
        for ((d, force), v) in done
            .iter_mut()
            .zip(f.leg_force_n)
            .zip(&mut sp.leg_velocity_mps)
        {
            *d |= force > threshold;
            *v = if *d { 0.0 } else { speed };
        }
        f = sim.step(&sp, DT);
        assert!(
            sim.time_s() - t0 < max_s,
            "legs did not reach {threshold} N: {:?}",
            f.leg_force_n
        );
    }
    sim.time_s() - t0
}

/// Opening, initial bracing (10 N at 50 mm/s), hard bracing (140 N at 5 mm/s), settle 0.5 s.
pub fn brace(sim: &mut Simulator, angle: f64) {
    open(sim, angle);
    push_until(sim, 0.05, 10.0, 30.0);
    push_until(sim, 0.005, 140.0, 60.0);
    run(sim, &Setpoints::STOP, 500);
}
