//! One more hole from a planned brace: the same pose and side angles, the drill aimed at another
//! rock point (a pattern of holes per site). Every check of [`crate::evaluate`] runs again along
//! that hole's line (the drill's reach, the bit meeting its face inside the friction cone, the
//! statics and the whole load path), so the hole gets its own thrust capacity or a reason.

use stinger_proto::{Leg, Vec2};

use crate::evaluate::{evaluate, Candidate, Evaluation, Limits};
use crate::outcome::Plan;
use crate::request::{DrillTarget, PlanRequest};

/// Why a hole cannot be drilled from the brace.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HoleRefused {
    /// Outside the drill's alignment range.
    #[error("align_rad = {align_rad:.3} is out of range: allowed -{max_rad:.3} ..= {max_rad:.3}")]
    OutOfRange {
        /// The alignment asked.
        align_rad: f64,
        /// The drill's range.
        max_rad: f64,
    },
    /// The drill's line meets no rock within its reach.
    #[error("the drill's line at {align_rad:.3} rad meets no rock")]
    NoRock {
        /// The alignment asked.
        align_rad: f64,
    },
    /// The planner's checks fail along that line (its reasons, joined).
    #[error("the hole at {align_rad:.3} rad: {reasons}")]
    Checks {
        /// The alignment asked.
        align_rad: f64,
        /// Why, in the planner's words.
        reasons: String,
    },
}

/// The brace `plan` (made for `req`) checked for a hole at `align_rad` from the body's up axis
/// (positive towards the left, as the drill's alignment joint), `req.depth_m` deep: the plan it
/// returns is that hole's (its drill line, capacity and load path).
pub fn check_hole(req: &PlanRequest, plan: &Plan, align_rad: f64) -> Result<Plan, HoleRefused> {
    let max_rad = req.spec.drill.max_align_rad;
    if align_rad.is_nan() || align_rad.abs() > max_rad {
        return Err(HoleRefused::OutOfRange { align_rad, max_rad });
    }
    let pose = plan.pose;
    let origin = pose.to_world(req.spec.hip_offsets_m.of(Leg::Central));
    let axis = pose.rotate(Vec2::new(-align_rad.sin(), align_rad.cos()));
    let reach = req.spec.drill.base_reach_m + req.spec.drill.stroke_m + 1.0;
    let hit = req
        .section
        .ray(origin, axis, reach)
        .ok_or(HoleRefused::NoRock { align_rad })?;
    let mut hole = req.clone();
    hole.drill = DrillTarget::RockPoint {
        point_m: [hit.point.x, hit.point.y],
    };
    let candidate = Candidate {
        pose,
        side_angles_rad: plan.side_angles_rad,
    };
    match evaluate(&hole, &Limits::of(&hole), &candidate) {
        Evaluation::Feasible(p) => Ok(*p),
        Evaluation::Infeasible { failures, .. } => Err(HoleRefused::Checks {
            align_rad,
            reasons: failures
                .iter()
                .map(|f| f.reason.to_string())
                .collect::<Vec<_>>()
                .join("; "),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::section::Section;
    use crate::sections::{generate, Family};
    use stinger_proto::RobotSpec;

    #[test]
    fn the_up_axis_hole_is_the_plan_s_own_and_a_hole_past_the_range_is_refused() {
        let section = Section::new(&generate(Family::TooNarrow, 0)).unwrap();
        let mut req = PlanRequest::new(RobotSpec::default(), section);
        req.gravity_mps2 = Vec2::new(0.0, -9.81);
        let outcome = crate::plan(&req).unwrap();
        let plan = outcome.plan().expect("a too-narrow section braces").clone();
        let same = check_hole(&req, &plan, 0.0).unwrap();
        let rel = (same.thrust_capacity_n / plan.thrust_capacity_n - 1.0).abs();
        assert!(
            rel < 0.02,
            "{} vs {}",
            same.thrust_capacity_n,
            plan.thrust_capacity_n
        );
        let max = req.spec.drill.max_align_rad;
        match check_hole(&req, &plan, max + 0.01) {
            Err(HoleRefused::OutOfRange { max_rad, .. }) => assert_eq!(max_rad, max),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            check_hole(&req, &plan, f64::NAN),
            Err(HoleRefused::OutOfRange { .. })
        ));
    }
}
