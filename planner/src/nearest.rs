//! The nearest change that would make a refused site feasible: a hold elsewhere (and the arm
//! reach it needs), a shorter hole, a station a little along the tunnel (when the request
//! carries its neighbouring sections). Each is found by searching a relaxed request; each
//! change found is kept off its own margin (a hole a millimetre shorter than the deepest that
//! fits, the reach to the braced pose itself plus a centimetre).

use stinger_proto::BodyPose;

pub use crate::change::{Change, Nearest};
use crate::outcome::{PlanOutcome, Reason};
use crate::reach::ArmRegion;
use crate::request::{HoldRegion, PlanRequest};
use crate::search::{nearest_brace, plan_with, plans_found, SearchGrid};

/// How far a body point lies outside the request's region: its box, and the arm's reach.
/// A yaw beyond the range counts as the distance it moves a tip at the legs' longest length.
fn beyond(hold: &HoldRegion, arm: Option<&ArmRegion>, pose: &BodyPose, lever_m: f64) -> f64 {
    let p = pose.position();
    let dx = (hold.x_m[0] - p.x).max(p.x - hold.x_m[1]).max(0.0);
    let dy = (hold.y_m[0] - p.y).max(p.y - hold.y_m[1]).max(0.0);
    let arm = arm.map_or(0.0, |r| (r.distance_m(p) - r.radius_m).max(0.0));
    let dyaw = (hold.yaw_rad[0] - pose.yaw_rad)
        .max(pose.yaw_rad - hold.yaw_rad[1])
        .max(0.0);
    dx.hypot(dy).max(arm).hypot(dyaw * lever_m)
}

/// The yaws a relaxed hold may take: the region's, widened to this on both sides.
pub const FREE_YAW_RAD: f64 = 0.8;

/// The nearest changes that would brace a refused request whose refusal is `reason` (`None`:
/// none found). A shorter hole is looked for only when the drill's reach refused it.
pub fn nearest(req: &PlanRequest, reason: &Reason, grid: &SearchGrid) -> Option<Nearest> {
    let mut changes = Vec::new();
    // A hold elsewhere: anywhere in the section, at yaws up to FREE_YAW_RAD, nearest to the
    // region.
    let mut free = req.clone();
    let (x0, x1) = req.section.x_range();
    let (y0, y1) = req.section.y_range();
    free.set_region(HoldRegion {
        x_m: [x0, x1],
        y_m: [y0, y1],
        yaw_rad: [
            req.hold.yaw_rad[0].min(-FREE_YAW_RAD),
            req.hold.yaw_rad[1].max(FREE_YAW_RAD),
        ],
    });
    let region = req.arm.map(|a| a.region(&req.section, &req.margins));
    let lever = req.spec.legs.max_length_m;
    let key = |p: &BodyPose| beyond(&req.hold, region.as_ref(), p, lever);
    // Kept only when it braces as applied (the region grown to take the pose in): a brace that
    // the compliant check (statics (5)) leaves in small islands may lie off the applied
    // search's grid, and a change that does not brace is no change.
    let braces_there = |pose: &BodyPose| {
        let mut held = req.clone();
        held.neighbours.clear();
        let mut h = req.hold;
        h.x_m = [h.x_m[0].min(pose.x_m), h.x_m[1].max(pose.x_m)];
        h.y_m = [h.y_m[0].min(pose.y_m), h.y_m[1].max(pose.y_m)];
        h.yaw_rad = [
            h.yaw_rad[0].min(pose.yaw_rad),
            h.yaw_rad[1].max(pose.yaw_rad),
        ];
        held.set_region(h);
        !plans_found(&held, grid).is_empty()
    };
    if let Some(plan) = nearest_brace(&free, grid, &key).filter(|p| braces_there(&p.pose)) {
        let p = plan.pose.position();
        changes.push(Change::Hold {
            pose: plan.pose,
            beyond_m: key(&plan.pose),
        });
        if let Some(arm) = &req.arm {
            // The reach that pose needs with the reach margin kept inside it.
            let needed = arm.reach_to_m(&req.section, p) + req.margins.arm_reach_m;
            if needed > arm.reach_m {
                changes.push(Change::ArmReach {
                    reach_m: needed + 0.001,
                });
            }
        }
    }
    // A shorter hole: the deepest the plans found with no hole fit, a millimetre short of it.
    if matches!(reason, Reason::DrillOutOfReach { .. }) {
        let mut shallow = req.clone();
        shallow.depth_m = 0.0;
        let usable = req.spec.drill.stroke_m - req.margins.reach_m;
        let deepest = plans_found(&shallow, grid)
            .iter()
            .map(|p| usable - p.drill.gap_m)
            .fold(f64::NEG_INFINITY, f64::max);
        let depth = ((deepest - 0.001) * 1000.0).floor() / 1000.0;
        if depth >= 0.005 && depth < req.depth_m {
            changes.push(Change::ShorterHole { depth_m: depth });
        }
    }
    // A station along the tunnel, nearest first.
    let mut near = req.neighbours.clone();
    near.sort_by(|a, b| a.offset_m.abs().total_cmp(&b.offset_m.abs()));
    for n in near {
        let mut moved = req.clone();
        moved.neighbours.clear();
        moved.section = n.section;
        match req.arm {
            Some(arm) => moved.set_arm(arm),
            None => moved.hold = req.hold,
        }
        if matches!(plan_with(&moved, grid), Ok(PlanOutcome::Feasible(_))) {
            changes.push(Change::Station {
                offset_m: n.offset_m,
            });
            break;
        }
    }
    if changes.is_empty() {
        return None;
    }
    let words: Vec<String> = changes.iter().map(|c| c.to_string()).collect();
    Some(Nearest {
        message: format!("nearest change: {}", words.join("; or ")),
        changes,
    })
}
