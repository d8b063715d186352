//! Cost of one workspace analysis (paper case (c)) against a baseline measured in the same run:
//! a single inverse-kinematics check of one body position.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use stinger_proto::kinematics::inverse;
use stinger_proto::workspace::{analyse, paper_cases, DEFAULT_TOL_M};
use stinger_proto::{RobotSpec, Vec2};

fn bench(c: &mut Criterion) {
    let spec = RobotSpec::default();
    let cases = paper_cases(&spec);
    let area = cases[2].anchors;
    let point = cases[0].anchors;
    c.bench_function("inverse_kinematics_one_point (baseline)", |b| {
        b.iter(|| inverse(&spec, black_box(Vec2::new(0.0, 0.875)), black_box(area)))
    });
    c.bench_function("workspace_area_case_c", |b| {
        b.iter(|| analyse(&spec, black_box(area), DEFAULT_TOL_M))
    });
    c.bench_function("workspace_point_case_a", |b| {
        b.iter(|| analyse(&spec, black_box(point), DEFAULT_TOL_M))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
