//! The paper's simulation: a symmetric narrow Y gives the 50/25/25 split after both bracing phases.

mod common;
use common::*;
use stinger_proto::Setpoints;
use stinger_sim::{Scenario, Simulator};

const ANGLE: f64 = 75.0 * std::f64::consts::PI / 180.0;

fn split(f: [f64; 3]) -> [f64; 3] {
    let s: f64 = f.iter().sum();
    f.map(|x| x / s)
}

#[test]
fn paper_bracing_gives_twice_the_side_force_on_the_central_leg() {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    open(&mut sim, ANGLE);
    push_until(&mut sim, 0.002, 10.0, 200.0);
    run(&mut sim, &Setpoints::STOP, 300);
    let f = sim.truth().leg_axial_force_n;
    eprintln!("initial bracing {f:?}");
    let r = split(f);
    assert!(
        (r[0] - 0.5).abs() < 0.05 && (r[1] - 0.25).abs() < 0.03,
        "{f:?}"
    );
    assert!(f[1] > 1.0 && f[1] < 13.0, "{f:?}");
    push_until(&mut sim, 0.002, 140.0, 60.0);
    run(&mut sim, &Setpoints::STOP, 300);
    let f = sim.truth().leg_axial_force_n;
    eprintln!("hard bracing {f:?}");
    let r = split(f);
    assert!(
        (r[0] - 0.5).abs() < 0.03 && (r[1] - 0.25).abs() < 0.02,
        "{f:?}"
    );
    assert!(
        f[1] > 135.0 && f[1] < 155.0 && f[0] > 260.0 && f[0] < 300.0,
        "{f:?}"
    );
}
