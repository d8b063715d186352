//! The six shipped Koutzi sections and the paper's rectangle.

mod common;

use common::koutzi;

use stinger_plan::{plan, Change, HoldRegion, PlanOutcome, PlanRequest, Reason, Section};
use stinger_proto::{RobotSpec, Vec2};

/// A short description of an outcome for assertion messages (plans carry long outlines).
fn brief(out: &PlanOutcome) -> String {
    match out {
        PlanOutcome::Feasible(f) => format!(
            "feasible: pose {:?}, angles {:?}, capacity {:.0} N",
            f.plan.pose, f.plan.side_angles_rad, f.plan.thrust_capacity_n
        ),
        PlanOutcome::Infeasible(i) => format!("infeasible: {}", i.message),
    }
}

fn rectangle(w: f64, h: f64) -> Section {
    Section::from_pairs(&[[-w / 2.0, 0.0], [w / 2.0, 0.0], [w / 2.0, h], [-w / 2.0, h]]).unwrap()
}

#[test]
fn the_papers_rectangle_is_braced_within_every_margin() {
    let mut req = PlanRequest::new(RobotSpec::default(), rectangle(1.4, 1.55));
    req.gravity_mps2 = Vec2::zeros();
    // The paper's laterally compliant contact (the `paper` scenario's rock): with the default,
    // stiffer stick spring the roof tips of a Y take part of the load along the roof, which
    // the compliant brace's check (statics (5)) keeps a fifth of the friction from.
    req.compliance.rock_tangential_stiffness_n_per_m =
        stinger_proto::compliance::SOFTEST_ROCK_TANGENTIAL_STIFFNESS_N_PER_M;
    let out = plan(&req).unwrap();
    let PlanOutcome::Feasible(f) = out else {
        panic!("the paper's rectangle must be braced: {}", brief(&out));
    };
    let v = common::violations(&req, &f.plan);
    assert!(v.is_empty(), "{v:?}");
    // Coaxial drill, no weight: the capacity is the central leg's headroom over the sides' pull.
    assert!(
        f.plan.thrust_capacity_n > 500.0,
        "{}",
        f.plan.thrust_capacity_n
    );
    assert!(
        f.plan.workspace_area_m2.is_some(),
        "the paper's robot has a workspace analysis"
    );
    for alt in &f.alternatives {
        let v = common::violations(&req, alt);
        assert!(v.is_empty(), "alternative: {v:?}");
        assert!(alt.score <= f.plan.score + 1e-9, "ranked best first");
    }
}

#[test]
fn every_koutzi_section_is_braced_within_its_margins_or_refused_with_numbers() {
    let mut braced = Vec::new();
    for (name, section) in koutzi() {
        let req = PlanRequest::new(RobotSpec::default(), section);
        let out = plan(&req).unwrap();
        eprintln!("{name}: {}", brief(&out));
        match out {
            PlanOutcome::Feasible(f) => {
                let v = common::violations(&req, &f.plan);
                assert!(v.is_empty(), "{name}: {v:?}");
                braced.push(name);
            }
            PlanOutcome::Infeasible(i) => {
                assert!(
                    i.message.chars().any(|c| c.is_ascii_digit()),
                    "{name}: {}",
                    i.message
                );
                assert_eq!(i.message, i.reason.to_string());
            }
        }
    }
    // The example of a section refused only for the fixed 75 deg opening.
    assert!(
        braced.iter().any(|n| n == "koutzi-x+008.5"),
        "braced: {braced:?}"
    );
}

#[test]
fn a_tunnel_wider_than_both_legs_is_refused_as_too_wide() {
    // Side joints that stop 30 deg off horizontal, so they can brace neither on the floor nor
    // on the roof.
    let mut spec = RobotSpec::default();
    spec.side_joints.min_angle_rad = -30f64.to_radians();
    spec.side_joints.max_angle_rad = 30f64.to_radians();
    let req = PlanRequest::new(spec, rectangle(2.61, 2.0));
    let out = plan(&req).unwrap();
    let PlanOutcome::Infeasible(i) = out else {
        panic!("a 2.61 m tunnel cannot be spanned: {}", brief(&out));
    };
    assert!(
        matches!(i.reason, Reason::TooWide { width_m, .. } if (width_m - 2.61).abs() < 1e-6),
        "{i:?}"
    );
    assert!(i.message.contains("2.61 m across"), "{}", i.message);
}

#[test]
fn a_roof_beyond_the_drills_stroke_is_refused_with_its_distance() {
    // 2.6 m high, 1.5 m wide: the legs brace, but from a body at most 1.2 m up the roof is over
    // 1.4 m away, the bit reaches 0.45 + 0.75 m.
    let req = PlanRequest::new(RobotSpec::default(), rectangle(1.5, 2.6));
    let out = plan(&req).unwrap();
    let PlanOutcome::Infeasible(i) = out else {
        panic!("the roof is out of the drill's reach: {}", brief(&out));
    };
    assert!(matches!(i.reason, Reason::DrillOutOfReach { .. }), "{i:?}");
    assert!(i.message.contains("from the drill"), "{}", i.message);
}

#[test]
fn slippery_rock_names_the_friction_cone() {
    let mut req = PlanRequest::new(RobotSpec::default(), rectangle(1.6, 1.7));
    req.mu = 0.05;
    let out = plan(&req).unwrap();
    let PlanOutcome::Infeasible(i) = out else {
        panic!("mu 0.05 leaves no cone for a side leg: {}", brief(&out));
    };
    assert!(matches!(i.reason, Reason::OutsideCone { .. }), "{i:?}");
    assert!(i.message.contains("friction cone"), "{}", i.message);
}

#[test]
fn bad_input_is_refused_with_the_field_and_range() {
    let mut req = PlanRequest::new(RobotSpec::default(), rectangle(1.6, 1.7));
    req.mu = f64::NAN;
    let err = plan(&req).unwrap_err().to_string();
    assert!(err.contains("mu") && err.contains("[0, 5]"), "{err}");
    let mut req = PlanRequest::new(RobotSpec::default(), rectangle(1.6, 1.7));
    req.hold.y_m = [1.2, 0.8];
    let err = plan(&req).unwrap_err().to_string();
    assert!(err.contains("hold.y_m[1]"), "{err}");
}

#[test]
fn the_planner_is_deterministic() {
    let (_, section) = koutzi().remove(0);
    let req = PlanRequest::new(RobotSpec::default(), section);
    assert_eq!(plan(&req).unwrap(), plan(&req).unwrap());
}

/// The hold region the planner used before the deployer's arm: centred +-0.15 m, 0.75-1.2 m
/// above the floor below the middle, yaw +-6 deg.
fn small_region(section: &Section) -> HoldRegion {
    let (x0, x1) = section.x_range();
    let xc = 0.5 * (x0 + x1);
    let floor = section.floor_below(xc).unwrap_or(section.y_range().0);
    HoldRegion {
        x_m: [xc - 0.15, xc + 0.15],
        y_m: [floor + 0.75, floor + 1.2],
        yaw_rad: [-0.105, 0.105],
    }
}

#[test]
fn every_koutzi_refusal_holds_against_a_brute_force_search() {
    let mut refused = Vec::new();
    for (name, section) in koutzi() {
        let arm = PlanRequest::new(RobotSpec::default(), section);
        let mut small = arm.clone();
        small.set_region(small_region(&small.section));
        for (label, req) in [("default arm", arm), ("small region", small)] {
            let out = plan(&req).unwrap();
            let PlanOutcome::Infeasible(i) = &out else {
                continue;
            };
            refused.push(format!("{name} ({label})"));
            let found = common::brute::brute_force(&req);
            assert!(
                found.is_none(),
                "{name}, {label}: refused ({}) but a brute-force search finds {found:?}",
                i.message
            );
        }
    }
    // In the small region x+005.5 and x+050.5 are refused (the roof beyond the drill's stroke
    // from every hold there); the default arm reaches a brace in every shipped section.
    assert!(
        refused
            .iter()
            .any(|r| r.starts_with("koutzi-x+050.5 (small")),
        "refused: {refused:?}"
    );
    assert!(
        refused.iter().all(|r| r.ends_with("(small region)")),
        "refused: {refused:?}"
    );
}

#[test]
fn a_refusal_names_a_change_that_braces_when_applied() {
    let sections = koutzi();
    let (_, section) = sections
        .iter()
        .find(|(n, _)| n == "koutzi-x+050.5")
        .expect("x+050.5")
        .clone();
    let mut req = PlanRequest::new(RobotSpec::default(), section);
    req.set_region(small_region(&req.section));
    // Its neighbours along the drift, as a mine would give them.
    req.neighbours = sections
        .iter()
        .filter(|(n, _)| n != "koutzi-x+050.5")
        .map(|(n, s)| {
            let station: f64 = n["koutzi-x".len()..].parse().expect("a station");
            stinger_plan::Neighbour {
                offset_m: station - 50.5,
                section: s.clone(),
            }
        })
        .collect();
    let PlanOutcome::Infeasible(i) = plan(&req).unwrap() else {
        panic!("x+050.5 braces in the small region");
    };
    let nearest = i.nearest.expect("a nearest change");
    eprintln!("{}: {}", i.message, nearest.message);
    assert!(!nearest.changes.is_empty() && nearest.message.starts_with("nearest change"));
    for change in &nearest.changes {
        let mut changed = req.clone();
        changed.neighbours.clear();
        match change {
            Change::Hold { pose, beyond_m } => {
                assert!(*beyond_m > 0.0, "{change:?}");
                let mut h = changed.hold;
                h.x_m = [h.x_m[0].min(pose.x_m), h.x_m[1].max(pose.x_m)];
                h.y_m = [h.y_m[0].min(pose.y_m), h.y_m[1].max(pose.y_m)];
                h.yaw_rad = [
                    h.yaw_rad[0].min(pose.yaw_rad),
                    h.yaw_rad[1].max(pose.yaw_rad),
                ];
                changed.set_region(h);
            }
            Change::ShorterHole { depth_m } => {
                assert!(*depth_m < req.depth_m, "{change:?}");
                changed.depth_m = *depth_m;
            }
            Change::Station { offset_m } => {
                let n = req
                    .neighbours
                    .iter()
                    .find(|n| n.offset_m == *offset_m)
                    .expect("a neighbour");
                // The same region (a given box stays where it is; an arm's follows the floor).
                changed.section = n.section.clone();
            }
            Change::ArmReach { .. } => continue,
        }
        let out = plan(&changed).unwrap();
        let PlanOutcome::Feasible(f) = &out else {
            panic!("{change:?} applied still refused: {}", brief(&out));
        };
        let v = common::violations(&changed, &f.plan);
        assert!(v.is_empty(), "{change:?}: {v:?}");
    }
}
