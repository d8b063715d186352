//! Same scenario and seed: bit-identical frames; another seed: different noise.

mod common;
use common::*;
use stinger_proto::{SensorFrame, Setpoints};
use stinger_sim::{random_scenario, Scenario, Simulator};

fn frames(s: &Scenario) -> Vec<SensorFrame> {
    let mut sim = Simulator::new(s).unwrap();
    let mut out = Vec::new();
    let open = Setpoints {
        side_angle_target_rad: [Some(1.3); 2],
        leg_velocity_mps: [0.01; 3],
        drill_velocity_mps: 0.01,
        ..Setpoints::STOP
    };
    for _ in 0..3000 {
        out.push(sim.step(&open, DT));
    }
    out
}

fn bits(f: &[SensorFrame]) -> Vec<u64> {
    f.iter()
        .flat_map(|f| {
            let mut v: Vec<f64> = vec![f.time_s, f.supply_voltage_v, f.energy_used_j];
            v.extend(f.leg_force_n);
            v.extend(f.leg_length_m);
            v.extend(f.side_angle_rad);
            v.push(f.drill.bit_force_n);
            v.into_iter().map(f64::to_bits)
        })
        .collect()
}

#[test]
fn one_seed_gives_identical_frames_and_another_seed_differs() {
    let s = Scenario::builtin("paper").unwrap();
    let a = frames(&s);
    assert_eq!(bits(&a), bits(&frames(&s.clone())));
    let b = frames(&s.with_seed(2));
    assert_ne!(bits(&a), bits(&b));
    assert_eq!(a.len(), b.len());
}

#[test]
fn random_scenarios_are_reproducible_and_varied() {
    assert_eq!(random_scenario(5), random_scenario(5));
    let names: std::collections::BTreeSet<String> = (0..40)
        .map(|i| random_scenario(i).tunnel.name().to_string())
        .collect();
    assert!(names.len() >= 4, "{names:?}");
    for i in 0..40 {
        let s = random_scenario(i);
        assert!(Simulator::new(&s).is_ok(), "seed {i}");
        assert_eq!(s.seed, i);
    }
}
