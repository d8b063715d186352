//! The workspace analysis against the paper's six cases, a Monte-Carlo estimate, and sampled
//! points inside and outside.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stinger_proto::workspace::{self, analyse, paper_cases, reachable, DEFAULT_TOL_M};
use stinger_proto::{RobotSpec, Vec2, WorkspaceKind};

fn monte_carlo_area(
    spec: &RobotSpec,
    anchors: [Vec2; 3],
    bbox: ([f64; 2], [f64; 2]),
    n: usize,
) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let ([x0, y0], [x1, y1]) = bbox;
    let hits = (0..n)
        .filter(|_| {
            let p = Vec2::new(rng.gen_range(x0..x1), rng.gen_range(y0..y1));
            reachable(spec, p, anchors)
        })
        .count();
    hits as f64 / n as f64 * (x1 - x0) * (y1 - y0)
}

fn bbox(outline: &[[f64; 2]], margin: f64) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in outline {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (
        [lo[0] - margin, lo[1] - margin],
        [hi[0] + margin, hi[1] + margin],
    )
}

#[test]
fn the_papers_six_cases_are_classified_as_in_figure_2() {
    let spec = RobotSpec::default();
    for case in paper_cases(&spec) {
        let ws = analyse(&spec, case.anchors, DEFAULT_TOL_M).unwrap();
        assert_eq!(
            ws.kind, case.expected,
            "panel ({}): {:?}",
            case.panel, ws.kind
        );
        match ws.kind {
            WorkspaceKind::Area => assert!(
                ws.area_m2 > 1e-3,
                "panel {}: area {}",
                case.panel,
                ws.area_m2
            ),
            _ => assert_eq!(ws.area_m2, 0.0),
        }
    }
}

#[test]
fn point_cases_sit_where_every_leg_is_at_its_limit() {
    let spec = RobotSpec::default();
    let cases = paper_cases(&spec);
    for (case, length) in [(&cases[0], 0.625), (&cases[1], 1.125)] {
        let ws = analyse(&spec, case.anchors, DEFAULT_TOL_M).unwrap();
        let [x, y] = ws.centroid.unwrap();
        assert!(
            (x - 0.0).abs() < 2e-3 && (y - length).abs() < 2e-3,
            "({x}, {y})"
        );
    }
}

#[test]
fn line_case_runs_along_the_central_axis() {
    let spec = RobotSpec::default();
    let case = &paper_cases(&spec)[5];
    let ws = analyse(&spec, case.anchors, DEFAULT_TOL_M).unwrap();
    let xs: Vec<f64> = ws.outline.iter().map(|p| p[0]).collect();
    let ys: Vec<f64> = ws.outline.iter().map(|p| p[1]).collect();
    assert!(xs.iter().all(|x| x.abs() <= 1.5e-3), "band hugs x = 0");
    let (ymin, ymax) = ys
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &y| (a.min(y), b.max(y)));
    // Body between 0.625 and 1.125 m above the central anchor (the sides 1.75 m up reach too).
    assert!(
        (ymin - 0.625).abs() < 5e-3 && (ymax - 1.125).abs() < 5e-3,
        "{ymin}..{ymax}"
    );
}

#[test]
fn area_matches_a_monte_carlo_estimate_within_half_a_percent() {
    let spec = RobotSpec::default();
    for case in paper_cases(&spec)
        .iter()
        .filter(|c| c.expected == WorkspaceKind::Area)
    {
        let ws = analyse(&spec, case.anchors, DEFAULT_TOL_M).unwrap();
        let all: Vec<[f64; 2]> = ws.outlines.iter().flatten().copied().collect();
        let mc = monte_carlo_area(&spec, case.anchors, bbox(&all, 0.01), 1_000_000);
        let rel = (ws.area_m2 - mc).abs() / mc;
        assert!(
            rel < 0.005,
            "panel {}: exact {} vs MC {} ({:.3} %)",
            case.panel,
            ws.area_m2,
            mc,
            rel * 100.0
        );
    }
}

#[test]
fn outline_area_agrees_with_the_exact_area() {
    let spec = RobotSpec::default();
    let case = &paper_cases(&spec)[2];
    let ws = analyse(&spec, case.anchors, DEFAULT_TOL_M).unwrap();
    let poly: f64 = ws
        .outlines
        .iter()
        .map(|l| {
            (0..l.len())
                .map(|i| {
                    let (p, q) = (l[i], l[(i + 1) % l.len()]);
                    p[0] * q[1] - p[1] * q[0]
                })
                .sum::<f64>()
                * 0.5
        })
        .sum();
    assert!(
        (poly - ws.area_m2).abs() / ws.area_m2 < 2e-3,
        "{poly} vs {}",
        ws.area_m2
    );
}

#[test]
fn bad_anchors_are_errors_not_panics() {
    let spec = RobotSpec::default();
    let o = Vec2::zeros();
    let err = analyse(&spec, [o, o, Vec2::new(1.0, 1.0)], DEFAULT_TOL_M).unwrap_err();
    assert!(err.to_string().contains("left"), "{err}");
    let err = analyse(
        &spec,
        [o, Vec2::new(f64::NAN, 1.0), Vec2::new(1.0, 1.0)],
        DEFAULT_TOL_M,
    )
    .unwrap_err();
    assert!(err.to_string().contains("finite"), "{err}");
    assert!(analyse(&spec, [o, Vec2::new(-1.0, 1.0), Vec2::new(1.0, 1.0)], 0.0).is_err());
    let mut offset = spec.clone();
    offset.hip_offsets_m.left = [0.05, 0.0];
    assert!(analyse(
        &offset,
        [o, Vec2::new(-1.0, 1.0), Vec2::new(1.0, 1.0)],
        1e-3
    )
    .is_err());
}

#[test]
fn far_apart_anchors_give_an_empty_workspace() {
    let spec = RobotSpec::default();
    let anchors = [Vec2::zeros(), Vec2::new(-3.0, 2.0), Vec2::new(3.0, 2.0)];
    assert_eq!(
        analyse(&spec, anchors, DEFAULT_TOL_M).unwrap().kind,
        WorkspaceKind::Empty
    );
}

fn arb_layout() -> impl Strategy<Value = [Vec2; 3]> {
    (
        0.7f64..1.05,
        0.7f64..1.05,
        0.7f64..1.05,
        -0.3f64..1.2,
        -0.3f64..1.2,
    )
        .prop_map(|(lc, ll, lr, tl, tr)| {
            workspace::anchors_for(Vec2::new(0.0, lc), [lc, ll, lr], [tl, tr])
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn sampled_points_inside_satisfy_every_limit_and_outside_break_one(
        anchors in arb_layout(), seed in 0u64..1000
    ) {
        let spec = RobotSpec::default();
        let ws = analyse(&spec, anchors, DEFAULT_TOL_M).unwrap();
        prop_assume!(ws.kind == WorkspaceKind::Area);
        let all: Vec<[f64; 2]> = ws.outlines.iter().flatten().copied().collect();
        let (lo, hi) = bbox(&all, 0.05);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let inside = |p: Vec2| ws.outlines.iter().any(|l| winding(l, p));
        for _ in 0..400 {
            let p = Vec2::new(rng.gen_range(lo[0]..hi[0]), rng.gen_range(lo[1]..hi[1]));
            // Skip the thin band where the outline's chords differ from the true arcs.
            let near = ws.outlines.iter().flatten().any(|q| (Vec2::new(q[0], q[1]) - p).norm() < 5e-3);
            if near { continue; }
            prop_assert_eq!(inside(p), reachable(&spec, p, anchors), "p = {:?}", p);
        }
    }
}

fn winding(poly: &[[f64; 2]], p: Vec2) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > p.y) != (b[1] > p.y) {
            let x = a[0] + (p.y - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}
