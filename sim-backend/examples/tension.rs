//! Tension-test trace (sideways Y in a square frame), for tuning.
use std::f64::consts::FRAC_PI_2;
use stinger_proto::Setpoints;
use stinger_sim::{Scenario, Simulator, TunnelSource};

fn main() {
    let mu: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.8);
    let mut s = Scenario::builtin("rectangle").unwrap();
    s.tunnel_source = TunnelSource::Rectangle {
        width_m: 1.6,
        height_m: 1.6,
    };
    s.tunnel = stinger_sim::shapes::rectangle(1.6, 1.6).unwrap();
    s.placement.y_m = 0.8;
    s.placement.yaw_rad = -FRAC_PI_2;
    s.rock.friction_mu = mu;
    let mut sim = Simulator::new(&s).unwrap();
    let a = 60f64.to_radians();
    let sp = Setpoints {
        side_angle_target_rad: [Some(a); 2],
        ..Setpoints::STOP
    };
    for _ in 0..4000 {
        sim.step(&sp, 1e-3);
    }
    for (thr, v) in [(10.0, 0.01), (140.0, 0.002)] {
        let mut done = [false; 3];
        let mut f = *sim.frame();
        while !done.iter().all(|d| *d) {
            for i in 0..3 {
                done[i] |= f.leg_force_n[i] > thr;
            }
            let mut sp = Setpoints::STOP;
            for i in 0..3 {
                sp.leg_velocity_mps[i] = if done[i] { 0.0 } else { v };
            }
            f = sim.step(&sp, 1e-3);
        }
    }
    for _ in 0..500 {
        sim.step(&Setpoints::STOP, 1e-3);
    }
    let p = |sim: &Simulator, tag: &str| {
        let t = sim.truth();
        println!(
            "{tag} t {:.3} pos ({:.5},{:.5}) yaw {:.5} F {:?} hold {:?}",
            t.time_s,
            t.pose.x_m,
            t.pose.y_m,
            t.pose.yaw_rad,
            t.leg_axial_force_n.map(|x| x.round()),
            t.holder_force_n
        );
        for c in &t.legs {
            println!(
                "   N {:.1} T {:.1} slip {} total {:.5}",
                c.normal_force_n, c.tangential_force_n, c.slipping, c.slip_total_m
            );
        }
    };
    p(&sim, "braced");
    sim.release_holder();
    for k in 0..1000 {
        sim.step(&Setpoints::STOP, 1e-3);
        if k % 200 == 0 {
            p(&sim, "after");
        }
    }
    p(&sim, "end");
}
