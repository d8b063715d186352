//! Prints a bracing trace of the `paper` scenario (time, true leg forces, body y), for tuning.
use stinger_proto::Setpoints;
use stinger_sim::{Scenario, Simulator};

fn main() {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    let angle = 75f64.to_radians();
    let sp = Setpoints {
        side_angle_target_rad: [Some(angle); 2],
        ..Setpoints::STOP
    };
    for _ in 0..3000 {
        sim.step(&sp, 1e-3);
    }
    let mut done = [false; 3];
    let mut f = *sim.frame();
    for k in 0..30000 {
        for i in 0..3 {
            done[i] |= f.leg_force_n[i] > 10.0;
        }
        let mut sp = Setpoints::STOP;
        for i in 0..3 {
            sp.leg_velocity_mps[i] = if done[i] { 0.0 } else { 0.01 };
        }
        f = sim.step(&sp, 1e-3);
        let t = sim.truth();
        if t.leg_axial_force_n.iter().any(|x| *x > 0.01) && k % 4 == 0 {
            println!(
                "{:.3} F {:7.2} {:7.2} {:7.2} y {:.5} vy {:.4} hold {:.2} done {:?}",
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
    }
}
