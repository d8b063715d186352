//! The drill's line at a candidate: its axis (the up axis or towards a rock point), where it
//! meets the rock, and whether the drill can use it (aligned, square enough to the face, in
//! reach for the hole, clear of other rock).

use stinger_proto::{Leg, Vec2};

use super::{off_normal, Candidate, Failure, Limits, RAY_REACH_FACTOR};
use crate::outcome::{DrillLine, Reason};
use crate::request::{DrillTarget, PlanRequest};
use crate::section::RayHit;

/// Largest distance between a rock point target and where the drill's line meets the rock.
const TARGET_TOL_M: f64 = 0.005;

/// The drill's unit axis at a candidate (towards the rock): the up axis, or towards the rock
/// point.
pub fn drill_axis(req: &PlanRequest, c: &Candidate) -> Vec2 {
    let up = c.pose.up();
    match req.drill {
        DrillTarget::UpAxis => up,
        DrillTarget::RockPoint { point_m } => {
            let origin = c.pose.to_world(req.spec.hip_offsets_m.of(Leg::Central));
            let v = Vec2::new(point_m[0], point_m[1]) - origin;
            if v.norm() < 1e-9 {
                up
            } else {
                v.normalize()
            }
        }
    }
}

/// The drill's line to the rock, or what fails (pushed onto `failures`).
pub fn drill_line(
    req: &PlanRequest,
    lim: &Limits,
    c: &Candidate,
    failures: &mut Vec<Failure>,
) -> Option<DrillLine> {
    let failed_before = failures.len();
    let origin = c.pose.to_world(req.spec.hip_offsets_m.of(Leg::Central));
    let axis = aimed_axis(req, c, origin, failures)?;
    let Some(hit) = req.section.ray(origin, axis, lim.ray_reach()) else {
        failures.push(Failure {
            reason: Reason::DrillTargetUnreachable {
                detail: "no rock along the drill's axis".into(),
            },
            severity: RAY_REACH_FACTOR,
        });
        return None;
    };
    let gap = judge_line(req, lim, origin, axis, &hit, failed_before, failures);
    Some(DrillLine {
        axis: [axis.x, axis.y],
        rock_point_m: [hit.point.x, hit.point.y],
        gap_m: gap,
    })
}

/// The axis the drill is aimed along; `None` when there is none (a rock point at the drill).
/// A rock point farther off the up axis than the drill aligns is a failure, but still an axis,
/// so the rest of the line is judged too.
fn aimed_axis(
    req: &PlanRequest,
    c: &Candidate,
    origin: Vec2,
    failures: &mut Vec<Failure>,
) -> Option<Vec2> {
    let d = &req.spec.drill;
    let up = c.pose.up();
    let DrillTarget::RockPoint { point_m } = req.drill else {
        return Some(up);
    };
    let v = Vec2::new(point_m[0], point_m[1]) - origin;
    if v.norm() < 1e-9 {
        failures.push(Failure {
            reason: Reason::DrillTargetUnreachable {
                detail: "the rock point is at the drill".into(),
            },
            severity: 1.0,
        });
        return None;
    }
    let axis = v.normalize();
    let off = axis.dot(&up).clamp(-1.0, 1.0).acos();
    if off > d.max_align_rad {
        failures.push(Failure {
            reason: Reason::DrillTargetUnreachable {
                detail: format!(
                    "the rock point is {:.0} deg off the up axis, the drill aligns within {:.0} deg",
                    off.to_degrees(),
                    d.max_align_rad.to_degrees()
                ),
            },
            severity: (off - d.max_align_rad) / d.max_align_rad.max(1e-3),
        });
    }
    Some(axis)
}

/// Judges the line that meets the rock at `hit`: on target, square enough to the face, the
/// hole in reach, clear of other rock. Gives the gap from the drill's base reach to the rock.
fn judge_line(
    req: &PlanRequest,
    lim: &Limits,
    origin: Vec2,
    axis: Vec2,
    hit: &RayHit,
    failed_before: usize,
    failures: &mut Vec<Failure>,
) -> f64 {
    let d = &req.spec.drill;
    if let DrillTarget::RockPoint { point_m } = req.drill {
        let miss = (hit.point - Vec2::new(point_m[0], point_m[1])).norm();
        if miss > TARGET_TOL_M {
            failures.push(Failure {
                reason: Reason::DrillTargetUnreachable {
                    detail: format!(
                        "the drill's line meets the rock {miss:.3} m from the rock point"
                    ),
                },
                severity: miss / d.stroke_m,
            });
        }
    }
    // The bit pushes on the face like a leg's tip: outside the face's friction cone it skids
    // (and at a vertex the worse face counts).
    // A bit square to the face never skids, however slick the rock.
    let (off, _) = off_normal(hit, axis);
    let cone = lim.cone_use.max(0.0);
    if off > cone {
        failures.push(Failure {
            reason: Reason::DrillOffNormal {
                off_normal_deg: off.to_degrees(),
                cone_deg: cone.to_degrees(),
            },
            severity: (off - cone) / lim.cone.max(1e-3),
        });
    }
    let gap = hit.distance_m - d.base_reach_m;
    let usable = d.stroke_m - req.margins.reach_m;
    if gap <= 0.0 {
        failures.push(Failure {
            reason: Reason::DrillTooClose { gap_m: gap },
            severity: 1.0 - gap / d.stroke_m,
        });
    } else if gap + req.depth_m > usable {
        failures.push(Failure {
            reason: Reason::DrillOutOfReach {
                gap_m: gap,
                depth_m: req.depth_m,
                stroke_m: usable,
            },
            severity: (gap + req.depth_m - usable) / d.stroke_m,
        });
    }
    // The drill unit's line from the body to the face keeps clear of every other rock, up to
    // where the face itself (inclined `off` to the axis) comes within the margin of it. Judged
    // for a line the drill could use at all, so a refusal names what else is wrong with it.
    let need = req.margins.drill_clearance_m;
    let free_m = hit.distance_m - need / off.cos().max(0.5);
    let drillable = failures.len() == failed_before;
    if drillable && need > 0.0 && free_m > 0.0 {
        // The segment's end lies `need` from the face itself: judged with a micrometre's slack.
        let clearance = req
            .section
            .segment_clearance(origin, origin + axis * free_m);
        if clearance < need - 1e-6 {
            failures.push(Failure {
                reason: Reason::DrillLineNearRock {
                    clearance_m: clearance,
                    needed_m: need,
                },
                severity: (need - clearance) / d.stroke_m,
            });
        }
    }
    gap
}
