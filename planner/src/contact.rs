//! One leg's contact judged on its own (`evaluate` puts them together): the ray's hit within
//! the usable stroke and inside the friction cone, the rock aside of it (a ledge's edge it could
//! slip past), and a folded side leg's swing open.

use stinger_proto::{Leg, Side, Vec2};

use crate::candidate::{leg_ray, Candidate, Failure, Limits, RAY_REACH_FACTOR, SWING_STEP_RAD};
use crate::outcome::{Contact, Reason};
use crate::request::PlanRequest;
use crate::section::RayHit;

/// Angle between a leg's push on the rock (along `dir`) and the normal; at a vertex, the worse.
pub fn off_normal(hit: &RayHit, dir: Vec2) -> (f64, Vec2) {
    let angle = |n: Vec2| (-dir).dot(&n).clamp(-1.0, 1.0).acos();
    let a = angle(hit.normal);
    match hit.vertex {
        Some((_, other)) if angle(other) > a => (angle(other), other),
        _ => (a, hit.normal),
    }
}

/// The geometric checks of one leg's contact: the hit, or what fails.
pub fn leg_contact(
    lim: &Limits,
    leg: Leg,
    hit: Option<RayHit>,
    dir: Vec2,
    failures: &mut Vec<Failure>,
) -> Option<(RayHit, Contact)> {
    let span = lim.lmax - lim.lmin;
    let Some(hit) = hit else {
        failures.push(Failure {
            reason: Reason::LegTooLong {
                leg,
                length_m: None,
                max_m: lim.lmax_use,
            },
            severity: RAY_REACH_FACTOR,
        });
        return None;
    };
    let d = hit.distance_m;
    if d > lim.lmax_use {
        failures.push(Failure {
            reason: Reason::LegTooLong {
                leg,
                length_m: Some(d),
                max_m: lim.lmax_use,
            },
            severity: (d - lim.lmax_use) / span,
        });
    } else if d < lim.lmin_use {
        failures.push(Failure {
            reason: Reason::LegTooShort {
                leg,
                length_m: d,
                min_m: lim.lmin_use,
            },
            severity: (lim.lmin_use - d) / span,
        });
    }
    let (off, normal) = off_normal(&hit, dir);
    if off > lim.cone_use {
        failures.push(Failure {
            reason: Reason::OutsideCone {
                leg,
                off_normal_deg: off.to_degrees(),
                cone_deg: lim.cone_use.to_degrees(),
            },
            severity: (off - lim.cone_use) / lim.cone.max(1e-3),
        });
    }
    let contact = Contact {
        point_m: [hit.point.x, hit.point.y],
        normal: [normal.x, normal.y],
        edge: hit.edge,
        vertex: hit.vertex.map(|(v, _)| v),
        off_normal_rad: off,
        cone_margin_rad: lim.cone - off,
    };
    Some((hit, contact))
}

/// A leg whose tip lands next to an edge it could slip past: the leg shifted `margins.edge_m`
/// to either side (the body settling in the grip) and, for a side leg, turned the same way by
/// its joint's `encoder_accuracy_rad` (the angle it may really stand at) must still meet rock
/// within its whole stroke.
pub fn near_edge(
    req: &PlanRequest,
    lim: &Limits,
    leg: Leg,
    hip: Vec2,
    dir: Vec2,
) -> Option<Failure> {
    let e = req.margins.edge_m;
    let turn = if leg == Leg::Central {
        0.0
    } else {
        req.spec.side_joints.encoder_accuracy_rad
    };
    if e <= 0.0 && turn <= 0.0 {
        return None;
    }
    let aside = Vec2::new(-dir.y, dir.x);
    for sign in [1.0, -1.0] {
        let (sin, cos) = (sign * turn).sin_cos();
        let turned = Vec2::new(cos * dir.x - sin * dir.y, sin * dir.x + cos * dir.y);
        let from = hip + aside * (sign * e);
        let d = req
            .section
            .ray(from, turned, lim.ray_reach())
            .map(|h| h.distance_m);
        match d {
            Some(d) if (lim.lmin..=lim.lmax).contains(&d) => {}
            other => {
                let off = other.map_or(lim.lmax, |d| {
                    if d > lim.lmax {
                        d - lim.lmax
                    } else {
                        lim.lmin - d
                    }
                });
                return Some(Failure {
                    reason: Reason::NearEdge {
                        leg,
                        aside_m: e + turn * lim.lmax,
                        length_m: other,
                    },
                    severity: 0.2 + off / (lim.lmax - lim.lmin),
                });
            }
        }
    }
    None
}

/// First angle (from the lower joint limit towards `to_rad`) where a folded side leg's tip at
/// its shortest length would meet the rock.
pub fn swing_blocked_at(req: &PlanRequest, lim: &Limits, c: &Candidate, side: Side) -> Option<f64> {
    let to = c.side_angles_rad[side.index()];
    let steps = (((to - lim.amin) / SWING_STEP_RAD).ceil() as usize).max(1);
    let need = lim.lmin + req.margins.swing_clearance_m;
    for k in 0..=steps {
        let phi = lim.amin + (to - lim.amin) * k as f64 / steps as f64;
        let mut angles = c.side_angles_rad;
        angles[side.index()] = phi;
        let probe = Candidate {
            pose: c.pose,
            side_angles_rad: angles,
        };
        let (hip, dir) = leg_ray(req, &probe, side.leg());
        // Along the leg and `margins.edge_m` to either side of it: a spike's corner beside the
        // swinging tip blocks it as surely as one ahead of it.
        let aside = Vec2::new(-dir.y, dir.x) * req.margins.edge_m;
        let clear = [hip, hip + aside, hip - aside].iter().all(|&from| {
            req.section
                .ray(from, dir, need)
                .is_none_or(|h| h.distance_m >= need)
        });
        if !clear {
            return Some(phi);
        }
    }
    None
}
