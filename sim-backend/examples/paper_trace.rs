//! Prints the initial bracing of the `paper` scenario step by step (time, true leg forces, body
//! height and velocity, holder force), to see the contact dynamics behind the force split.
//!
//! Run: `cargo run -p stinger-sim --example paper_trace -- [speed_mps]` (default 0.002).

use stinger_proto::Setpoints;
use stinger_sim::{Scenario, Simulator};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let speed: f64 = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => 0.002,
    };
    let mut sim = Simulator::new(&Scenario::builtin("paper")?)?;
    let open = Setpoints {
        side_angle_target_rad: [Some(75f64.to_radians()); 2],
        ..Setpoints::STOP
    };
    for _ in 0..4000 {
        sim.step(&open, 1e-3);
    }
    let mut done = [false; 3];
    let mut f = *sim.frame();
    let mut k = 0u64;
    while !done.iter().all(|d| *d) || !k.is_multiple_of(1000) {
        let mut sp = Setpoints::STOP;
        for ((d, force), v) in done
            .iter_mut()
            .zip(f.leg_force_n)
            .zip(&mut sp.leg_velocity_mps)
        {
            *d |= force > 10.0;
            *v = if *d { 0.0 } else { speed };
        }
        f = sim.step(&sp, 1e-3);
        let t = sim.truth();
        if t.leg_axial_force_n.iter().any(|x| *x > 0.01) && k.is_multiple_of(5) {
            println!(
                "{:.3} s  F {:7.2} {:7.2} {:7.2} N  y {:.5} m  vy {:+.4} m/s  holder {:+.2} N  stopped {:?}",
                t.time_s,
                t.leg_axial_force_n[0],
                t.leg_axial_force_n[1],
                t.leg_axial_force_n[2],
                t.pose.y_m,
                t.velocity_mps.y,
                t.holder_force_n.y,
                done
            );
        }
        k += 1;
        if sim.time_s() > 600.0 {
            break;
        }
    }
    Ok(())
}
