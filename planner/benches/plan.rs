//! Planning one section (Koutzi `koutzi-x+008.5`, defaults: 5 x 7 x 5 poses, 46 angles a side,
//! 24 full checks, refinement, workspace areas), against two baselines in the same run: one leg
//! ray cast to that polygon, and one thrust-capacity LP (`clarabel`) for a braced Y; and a
//! refusal (`koutzi-x+050.5`: the default grid, then the finer fallback grid, both searched).
//!
//! Run: `cargo bench -p stinger-plan --bench plan`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use stinger_plan::statics::{thrust_capacity, Brace};
use stinger_plan::{plan, PlanOutcome, PlanRequest, Section};
use stinger_proto::{RobotSpec, Vec2};

fn section(name: &str) -> Section {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sim-backend/data/koutzi-sections.json"
    );
    let text = std::fs::read_to_string(path).expect("the shipped Koutzi sections");
    let json: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    let s = json["sections"]
        .as_array()
        .expect("sections")
        .iter()
        .find(|s| s["name"] == name)
        .expect("the section");
    let pts: Vec<[f64; 2]> = serde_json::from_value(s["points_m"].clone()).expect("points");
    Section::from_pairs(&pts).expect("a valid polygon")
}

fn bench(c: &mut Criterion) {
    let req = PlanRequest::new(RobotSpec::default(), section("koutzi-x+008.5"));
    assert!(matches!(plan(&req), Ok(PlanOutcome::Feasible(_))));
    let refused = PlanRequest::new(RobotSpec::default(), section("koutzi-x+050.5"));
    assert!(matches!(plan(&refused), Ok(PlanOutcome::Infeasible(_))));
    let theta = 75f64.to_radians();
    let brace = Brace {
        leg_dirs: [
            Vec2::new(0.0, -1.0),
            Vec2::new(-theta.cos(), theta.sin()),
            Vec2::new(theta.cos(), theta.sin()),
        ],
        hips_rel_m: [Vec2::zeros(); 3],
        drill_axis: Vec2::new(0.0, 1.0),
        drill_origin_rel_m: Vec2::zeros(),
        weight_n: Vec2::new(0.0, -294.3),
    };
    let mut g = c.benchmark_group("plan");
    g.bench_function("plan_koutzi_x008_5", |b| b.iter(|| plan(black_box(&req))));
    g.bench_function("refuse_koutzi_x050_5", |b| {
        b.iter(|| plan(black_box(&refused)))
    });
    g.bench_function("baseline_one_leg_raycast", |b| {
        b.iter(|| {
            req.section
                .ray(black_box(Vec2::new(0.0, 1.0)), Vec2::new(-0.8, 0.6), 5.0)
        })
    });
    g.bench_function("baseline_one_capacity_lp", |b| {
        b.iter(|| thrust_capacity(black_box(&brace), 20.0, 900.0, 1500.0))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
