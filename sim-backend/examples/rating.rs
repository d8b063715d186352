//! Full-speed push in the rectangle: prints the central leg's force around the stall.
use stinger_proto::Setpoints;
use stinger_sim::{Scenario, Simulator};

fn main() {
    let mut sim = Simulator::new(&Scenario::builtin("rectangle").unwrap()).unwrap();
    let sp = Setpoints {
        side_angle_target_rad: [Some(60f64.to_radians()); 2],
        ..Setpoints::STOP
    };
    for _ in 0..4000 {
        sim.step(&sp, 1e-3);
    }
    let sp = Setpoints {
        leg_velocity_mps: [1.0; 3],
        ..Setpoints::STOP
    };
    let mut last = 0.0;
    for k in 0..15000 {
        sim.step(&sp, 1e-3);
        let t = sim.truth();
        let f = t.leg_axial_force_n;
        if f[0] > 800.0 && k % 2 == 0 && f[0] != last {
            println!(
                "{:.3} F {:?} stall {:?} y {:.5} vy {:.4} hold {:.1}",
                t.time_s,
                f.map(|x| x.round()),
                t.actuator_stalled,
                t.pose.y_m,
                t.velocity_mps.y,
                t.holder_force_n.y
            );
        }
        last = f[0];
    }
}
