//! An independent re-check of a plan: its own polygon maths (not the planner's `Section`), its
//! own balance of forces. A plan the planner calls feasible must pass every check here.

#![allow(dead_code)]

pub mod brute;

use stinger_plan::{HoldRegion, Plan, PlanRequest, Section};
use stinger_proto::kinematics::{forward, leg_direction_body};
use stinger_proto::{Leg, Vec2};

/// The six shipped Koutzi sections, by name.
pub fn koutzi() -> Vec<(String, Section)> {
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

/// The given region: +-0.6 m about the middle, 0.6-1.7 m above the floor below it,
/// yaw +-20 deg.
pub fn given_region(section: &Section) -> HoldRegion {
    let (x0, x1) = section.x_range();
    let xc = 0.5 * (x0 + x1);
    let floor = section.floor_below(xc).unwrap_or(section.y_range().0);
    HoldRegion {
        x_m: [xc - 0.6, xc + 0.6],
        y_m: [floor + 0.6, floor + 1.7],
        yaw_rad: [-20f64.to_radians(), 20f64.to_radians()],
    }
}

fn seg_dist(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (a + ab * t - p).norm()
}

fn inside(poly: &[Vec2], p: Vec2) -> bool {
    let mut c = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            c = !c;
        }
    }
    c
}

/// Every way `plan` could break its own request; empty when it keeps them all.
pub fn violations(req: &PlanRequest, plan: &Plan) -> Vec<String> {
    let mut v = Vec::new();
    let poly = req.section.points();
    let spec = &req.spec;
    let m = &req.margins;
    let (lmin, lmax) = spec.leg_length_range();
    let f = forward(spec, &plan.pose, plan.side_angles_rad, plan.leg_lengths_m);
    let mu_cone = req.mu.atan();
    let n = poly.len();
    for leg in Leg::ALL {
        let i = leg.index();
        let l = plan.leg_lengths_m[i];
        if l < lmin + m.stroke_m - 1e-9 || l > lmax - m.stroke_m + 1e-9 {
            v.push(format!(
                "{leg} length {l} outside [{lmin}+{0}, {lmax}-{0}]",
                m.stroke_m
            ));
        }
        let tip = f.tips[i];
        let on = (0..n)
            .map(|k| seg_dist(tip, poly[k], poly[(k + 1) % n]))
            .fold(f64::MAX, f64::min);
        if on > 1e-6 {
            v.push(format!("{leg} tip {tip:?} is {on} m off the rock"));
        }
        let hip = f.hips[i];
        for k in 1..100 {
            let p = hip + (tip - hip) * (k as f64 / 100.0);
            if !inside(poly, p) && (0..n).all(|e| seg_dist(p, poly[e], poly[(e + 1) % n]) > 1e-6) {
                v.push(format!("{leg} leg passes through rock at {p:?}"));
                break;
            }
        }
        // Worst angle to the normal of every edge the tip touches.
        let push = -plan
            .pose
            .rotate(leg_direction_body(leg, plan.side_angles_rad));
        let mut worst: f64 = 0.0;
        for e in 0..n {
            let (a, b) = (poly[e], poly[(e + 1) % n]);
            // Inside the planner's own tolerance, so a tip on its boundary is not judged twice.
            if seg_dist(tip, a, b) < 0.999 * stinger_plan::section::VERTEX_TOL_M {
                let d = (b - a).normalize();
                let normal = Vec2::new(-d.y, d.x);
                worst = worst.max(push.dot(&normal).clamp(-1.0, 1.0).acos());
            }
        }
        if worst > mu_cone - m.cone_rad + 1e-6 {
            v.push(format!(
                "{leg} contact {:.1} deg off its normal, cone {:.1} deg less margin {:.1}",
                worst.to_degrees(),
                mu_cone.to_degrees(),
                m.cone_rad.to_degrees()
            ));
        }
    }
    let (amin, amax) = (
        spec.side_joints.min_angle_rad,
        spec.side_joints.max_angle_rad,
    );
    for a in plan.side_angles_rad {
        if a < amin + m.joint_rad - 1e-9 || a > amax - m.joint_rad + 1e-9 {
            v.push(format!(
                "side angle {a} outside the joint range less its margin"
            ));
        }
    }
    if let Some(arm) = &req.arm {
        // The arm's reach, recomputed: the shoulder's track across the drift's middle.
        let (x0, x1) = req.section.x_range();
        let xc = 0.5 * (x0 + x1);
        let (y0, _) = req.section.y_range();
        let sh = |dx: f64| {
            let x = xc + dx;
            Vec2::new(
                x,
                req.section.floor_below(x).unwrap_or(y0) + arm.base_height_m,
            )
        };
        let (a, b) = (sh(arm.base_x_m[0]), sh(arm.base_x_m[1]));
        let p = plan.pose.position();
        let near = (0..=200)
            .map(|k| (a + (b - a) * (k as f64 / 200.0) - p).norm())
            .fold(f64::MAX, f64::min);
        let reach3d = (near.powi(2) + arm.standoff_m.powi(2)).sqrt();
        // The grid of 200 points along the track overestimates the distance by under 0.5 mm.
        if reach3d > arm.reach_m - m.arm_reach_m + 5e-4 {
            v.push(format!(
                "body {p:?} is {reach3d} m from the shoulder, the arm reaches {} less a {} m margin",
                arm.reach_m, m.arm_reach_m
            ));
        }
        if plan.pose.yaw_rad < arm.wrist_yaw_rad[0] + m.wrist_yaw_rad - 1e-9
            || plan.pose.yaw_rad > arm.wrist_yaw_rad[1] - m.wrist_yaw_rad + 1e-9
        {
            v.push(format!(
                "yaw {} outside the wrist's range less its margin",
                plan.pose.yaw_rad
            ));
        }
    }
    let h = &req.hold;
    let p = &plan.pose;
    if p.x_m < h.x_m[0] - 1e-9
        || p.x_m > h.x_m[1] + 1e-9
        || p.y_m < h.y_m[0] - 1e-9
        || p.y_m > h.y_m[1] + 1e-9
        || p.yaw_rad < h.yaw_rad[0] - 1e-9
        || p.yaw_rad > h.yaw_rad[1] + 1e-9
    {
        v.push(format!("pose {p:?} outside the hold region {h:?}"));
    }
    let d = &spec.drill;
    if plan.drill.gap_m <= 0.0 || plan.drill.gap_m + req.depth_m > d.stroke_m - m.reach_m + 1e-9 {
        v.push(format!(
            "drill gap {} with a {} m hole, stroke {}",
            plan.drill.gap_m, req.depth_m, d.stroke_m
        ));
    }
    // The drill's line keeps `drill_clearance_m` from every rock short of its face: sampled
    // every 2 mm, stopping where a face inside the friction cone comes that close.
    let origin = f.hips[0];
    let rock = Vec2::new(plan.drill.rock_point_m[0], plan.drill.rock_point_m[1]);
    let free = (rock - origin).norm() - m.drill_clearance_m * (1.0 + req.mu * req.mu).sqrt();
    let dir = (rock - origin).normalize();
    let samples = (free / 0.002).ceil().max(0.0) as usize;
    for k in 0..=samples {
        let p = origin + dir * (free * k as f64 / samples.max(1) as f64);
        let near = (0..n)
            .map(|e| seg_dist(p, poly[e], poly[(e + 1) % n]))
            .fold(f64::MAX, f64::min);
        if near < m.drill_clearance_m - 1e-6 {
            v.push(format!(
                "the drill's line passes {near} m from the rock at {p:?}, short of its face"
            ));
            break;
        }
    }
    // Balance of forces (and moments about the body point), recomputed here.
    let limit = spec.legs.max_force_n * m.force_fraction;
    let weight = req.gravity_mps2 * req.mass_kg;
    let axis = Vec2::new(plan.drill.axis[0], plan.drill.axis[1]);
    let balance = |forces: [f64; 3], thrust: f64| -> (Vec2, f64) {
        let mut sum = weight - axis * thrust;
        let mut moment = 0.0;
        let drill_at = f.hips[0] - plan.pose.position();
        moment += drill_at.x * (-axis.y * thrust) - drill_at.y * (-axis.x * thrust);
        for leg in Leg::ALL {
            let i = leg.index();
            let dir = (f.tips[i] - f.hips[i]).normalize();
            let push = -dir * forces[i];
            sum += push;
            let r = f.hips[i] - plan.pose.position();
            moment += r.x * push.y - r.y * push.x;
        }
        (sum, moment)
    };
    let tol = 0.5;
    let (s, mo) = balance(plan.preload_n, 0.0);
    if s.norm() > tol || mo.abs() > tol {
        v.push(format!(
            "preload {:?} out of balance by {s:?} N, {mo} N m",
            plan.preload_n
        ));
    }
    for leg in Leg::ALL {
        let i = leg.index();
        if plan.preload_n[i] < req.preload_n[i] - tol || plan.preload_n[i] > limit + tol {
            v.push(format!(
                "{leg} preload {} outside [{}, {limit}]",
                plan.preload_n[i], req.preload_n[i]
            ));
        }
        let c = plan.capacity_forces_n[i];
        if c < m.contact_floor_n - tol || c > limit + tol {
            v.push(format!(
                "{leg} force {c} at capacity outside [{}, {limit}]",
                m.contact_floor_n
            ));
        }
    }
    let (s, mo) = balance(plan.capacity_forces_n, plan.thrust_capacity_n);
    if s.norm() > tol || mo.abs() > tol {
        v.push(format!(
            "capacity forces out of balance by {s:?} N, {mo} N m"
        ));
    }
    if plan.thrust_capacity_n < req.thrust_n - 1e-9 {
        v.push(format!(
            "capacity {} below the {} N asked",
            plan.thrust_capacity_n, req.thrust_n
        ));
    }
    v
}
