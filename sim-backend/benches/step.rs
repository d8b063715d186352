//! A mission-length run: 120 s simulated at 1 kHz with all three legs braced on the rock
//! (`paper` scenario, holder released), against a baseline of the same run with every leg in the
//! air (no contact forces, wall queries skipped), in the same process.
//!
//! Run: `cargo bench -p stinger-sim --bench step`

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use stinger_proto::Setpoints;
use stinger_sim::{Scenario, Simulator};

const STEPS: u64 = 120_000;
const DT: f64 = 1.0e-3;

/// Opens to 75 deg and braces to 140 N per leg (the paper's two bracing phases).
fn braced() -> Simulator {
    let mut sim = Simulator::new(&Scenario::builtin("paper").expect("paper")).expect("sim");
    let open = Setpoints {
        side_angle_target_rad: [Some(75f64.to_radians()); 2],
        ..Setpoints::STOP
    };
    for _ in 0..4000 {
        sim.step(&open, DT);
    }
    for (threshold, speed) in [(10.0, 0.01), (140.0, 0.002)] {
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
        }
    }
    sim.release_holder();
    sim
}

fn run(mut sim: Simulator) -> f64 {
    let mut acc = 0.0;
    for _ in 0..STEPS {
        acc += sim.step(&Setpoints::STOP, DT).leg_force_n[0];
    }
    acc
}

fn bench(c: &mut Criterion) {
    let braced = braced();
    assert!(braced.truth().legs.iter().all(|l| l.in_contact));
    let free = Simulator::new(&Scenario::builtin("paper").expect("paper")).expect("sim");
    let mut g = c.benchmark_group("simulator_120s_at_1khz");
    g.sample_size(10);
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function("braced_three_contacts", |b| {
        b.iter_batched(|| braced.clone(), run, BatchSize::LargeInput)
    });
    g.bench_function("baseline_no_contact", |b| {
        b.iter_batched(|| free.clone(), run, BatchSize::LargeInput)
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
