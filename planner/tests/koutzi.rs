//! The six shipped Koutzi sections and the paper's rectangle.

mod common;

use stinger_plan::evaluate::{
    drill_line, evaluate, leg_contact, leg_ray, Candidate, Evaluation, Limits,
};
use stinger_plan::{plan, PlanOutcome, PlanRequest, Reason, Section};
use stinger_proto::{BodyPose, Leg, RobotSpec, Side, Vec2};

fn koutzi() -> Vec<(String, Section)> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sim-backend/data/koutzi-sections.json"
    );
    let text = std::fs::read_to_string(path).expect("the shipped Koutzi sections");
    let json: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    json["sections"]
        .as_array()
        .expect("a sections array")
        .iter()
        .map(|s| {
            let pts: Vec<[f64; 2]> = serde_json::from_value(s["points_m"].clone()).expect("points");
            let name = s["name"].as_str().expect("a name").to_string();
            (name, Section::from_pairs(&pts).expect("a valid polygon"))
        })
        .collect()
}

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

/// Candidates found by an exhaustive search, finer than the planner's own grid: 9 x 9 positions
/// and 7 yaws over the hold region, both side angles every 2 deg over the joints' range, every
/// candidate whose legs and drill meet the rock checked whole by the planner's `evaluate`.
/// Returns the first brace found.
fn brute_force(req: &PlanRequest) -> Option<Candidate> {
    let lim = Limits::of(req);
    let steps = |r: [f64; 2], n: usize| -> Vec<f64> {
        (0..n)
            .map(|k| r[0] + (r[1] - r[0]) * k as f64 / (n - 1) as f64)
            .collect()
    };
    let n_angles = ((lim.amax - lim.amin) / 2f64.to_radians()).round() as usize + 1;
    let angles = steps([lim.amin, lim.amax], n_angles);
    let h = &req.hold;
    for yaw in steps(h.yaw_rad, 7) {
        for y in steps(h.y_m, 9) {
            for x in steps(h.x_m, 9) {
                let pose = BodyPose {
                    x_m: x,
                    y_m: y,
                    yaw_rad: yaw,
                };
                let base = Candidate {
                    pose,
                    side_angles_rad: [0.0; 2],
                };
                let mut failures = Vec::new();
                let (hip, dir) = leg_ray(req, &base, Leg::Central);
                let hit = req.section.ray(hip, dir, 10.0);
                let central = leg_contact(&lim, Leg::Central, hit, dir, &mut failures);
                let drill = drill_line(req, &lim, &base, &mut failures);
                if central.is_none() || drill.is_none() || !failures.is_empty() {
                    continue;
                }
                // Each side on its own: the angles whose leg meets the rock within its limits.
                let side_ok = |side: Side| -> Vec<f64> {
                    angles
                        .iter()
                        .copied()
                        .filter(|&a| {
                            let mut c = base;
                            c.side_angles_rad[side.index()] = a;
                            let (hip, dir) = leg_ray(req, &c, side.leg());
                            let hit = req.section.ray(hip, dir, 10.0);
                            let mut f = Vec::new();
                            leg_contact(&lim, side.leg(), hit, dir, &mut f).is_some()
                                && f.is_empty()
                        })
                        .collect()
                };
                let (left, right) = (side_ok(Side::Left), side_ok(Side::Right));
                for &l in &left {
                    for &r in &right {
                        let c = Candidate {
                            pose,
                            side_angles_rad: [l, r],
                        };
                        if matches!(evaluate(req, &lim, &c), Evaluation::Feasible(_)) {
                            return Some(c);
                        }
                    }
                }
            }
        }
    }
    None
}

#[test]
fn every_koutzi_refusal_holds_against_a_brute_force_search() {
    let mut refused = 0;
    for (name, section) in koutzi() {
        let req = PlanRequest::new(RobotSpec::default(), section);
        let out = plan(&req).unwrap();
        let PlanOutcome::Infeasible(i) = &out else {
            continue;
        };
        refused += 1;
        assert!(!i.message.is_empty(), "{name}: a refusal without a reason");
        let found = brute_force(&req);
        assert!(
            found.is_none(),
            "{name}: refused ({}) but a brute-force search finds {found:?}",
            i.message
        );
    }
    // x+005.5 and x+050.5 (the roof beyond the drill's stroke from every hold); this
    // search found x+035.5's brace, between the default grid's poses, which the planner's finer
    // fallback grid now finds too.
    assert_eq!(refused, 2, "the shipped sections' refusals changed");
}
