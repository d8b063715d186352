//! Drilling the roof of the paper scenario: the bit cuts faster with thrust, wears, uses fluid
//! and energy, and its reaction loads the central leg.

mod common;
use common::*;
use stinger_proto::Setpoints;
use stinger_sim::{Scenario, Simulator};

/// Braced, then the drill fed against the roof with the bit spinning, for `secs`, holding the
/// bit force near `thrust` with a simple feed law.
fn drill(thrust: f64, secs: f64) -> Simulator {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    brace(&mut sim, 75f64.to_radians());
    let mut f = *sim.frame();
    let steps = (secs / DT) as usize;
    for _ in 0..steps {
        let err = thrust - f.drill.bit_force_n;
        let feed = if f.drill.bit_force_n < 5.0 {
            0.02
        } else {
            2.0e-5 * err
        };
        let sp = Setpoints {
            drill_velocity_mps: feed.clamp(-0.02, 0.02),
            drill_spin: f.drill.bit_force_n > 10.0,
            ..Setpoints::STOP
        };
        f = sim.step(&sp, DT);
    }
    sim
}

#[test]
fn the_bit_cuts_with_thrust_and_its_reaction_loads_the_central_leg() {
    let mut idle = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    brace(&mut idle, 75f64.to_radians());
    let braced = idle.truth().leg_axial_force_n;
    let light = drill(150.0, 60.0);
    let hard = drill(250.0, 60.0);
    let (tl, th) = (light.truth(), hard.truth());
    assert!((th.bit_force_n - 250.0).abs() < 15.0, "{}", th.bit_force_n);
    assert!(tl.drill_depth_m > 0.0 && th.drill_depth_m > 1.5 * tl.drill_depth_m);
    assert!(th.bit_wear > 0.0 && th.drilling_fluid_l < 5.0);
    assert!(th.energy_used_j > idle.truth().energy_used_j);
    // The reaction pushes the body back onto the central leg; the side legs unload.
    assert!(
        th.leg_axial_force_n[0] > braced[0] + 50.0,
        "{:?}",
        th.leg_axial_force_n
    );
    assert!(
        th.leg_axial_force_n[1] < braced[1],
        "{:?}",
        th.leg_axial_force_n
    );
    let frame = hard.frame();
    assert_eq!(frame.drill.depth_m, th.drill_depth_m);
    assert!(
        frame
            .consumables
            .expect("the simulator reports them")
            .bit_wear
            > 0.0
    );
}
