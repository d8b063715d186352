//! What the planner judges and with what: a candidate brace (body pose and side angles), a
//! failed constraint with its severity, the limits derived once from a request, and each leg's
//! ray. A leaf the checks (`evaluate`, `contact`, the screens) share.

use stinger_proto::kinematics::leg_direction_body;
use stinger_proto::{BodyPose, Leg, Side, Vec2};

use crate::outcome::Reason;
use crate::reach::ArmRegion;
use crate::request::{HoldRegion, PlanRequest};

/// Longest step between checked angles of a folded side leg's swing (3 deg).
pub const SWING_STEP_RAD: f64 = 0.0524;

/// How far out rays look for rock, in leg lengths: far enough to say how far the rock is.
pub(crate) const RAY_REACH_FACTOR: f64 = 4.0;

/// A body pose and side angles to check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Body pose.
    pub pose: BodyPose,
    /// Side joint angles, by `Side`.
    pub side_angles_rad: [f64; 2],
}

/// One failed constraint and how far it is violated (normalised; larger is worse).
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// What fails, in numbers.
    pub reason: Reason,
    /// Normalised violation, > 0.
    pub severity: f64,
}

/// Limits of a request, derived once.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Leg length limits of the spec.
    pub lmin: f64,
    /// Longest leg.
    pub lmax: f64,
    /// Usable lengths (stroke margin off both ends).
    pub lmin_use: f64,
    /// Usable longest.
    pub lmax_use: f64,
    /// Joint limits of the spec.
    pub amin: f64,
    /// Upper joint limit.
    pub amax: f64,
    /// Friction cone half-angle, atan(mu).
    pub cone: f64,
    /// Cone half-angle less the margin.
    pub cone_use: f64,
    /// Usable leg force.
    pub force_use: f64,
    /// Weight in the plane.
    pub weight: Vec2,
    /// The deployer arm's region in this section, when the request has an arm.
    pub arm: Option<ArmRegion>,
}

impl Limits {
    /// Derives the limits of a (validated) request.
    pub fn of(req: &PlanRequest) -> Limits {
        let (lmin, lmax) = req.spec.leg_length_range();
        let (amin, amax) = req.spec.side_angle_range(Side::Left);
        let m = &req.margins;
        let cone = req.mu.atan();
        Limits {
            lmin,
            lmax,
            lmin_use: lmin + m.stroke_m,
            lmax_use: lmax - m.stroke_m,
            amin,
            amax,
            cone,
            cone_use: cone - m.cone_rad,
            force_use: req.spec.legs.max_force_n * m.force_fraction,
            weight: req.gravity_mps2 * req.mass_kg,
            arm: req.arm.map(|a| a.region(&req.section, &req.margins)),
        }
    }

    /// True when the deployer can hold the body at `pose` (the box, and the arm's reach).
    pub fn holdable(&self, hold: &HoldRegion, pose: &BodyPose) -> bool {
        hold.contains(pose.x_m, pose.y_m, pose.yaw_rad)
            && self.arm.is_none_or(|a| {
                a.holds(pose.position())
                    && (a.bounds.yaw_rad[0]..=a.bounds.yaw_rad[1]).contains(&pose.yaw_rad)
            })
    }

    pub(crate) fn ray_reach(&self) -> f64 {
        RAY_REACH_FACTOR * self.lmax
    }
}

/// Hip (world) and unit direction (world) of a leg.
pub fn leg_ray(req: &PlanRequest, c: &Candidate, leg: Leg) -> (Vec2, Vec2) {
    let hip = c.pose.to_world(req.spec.hip_offsets_m.of(leg));
    let dir = c.pose.rotate(leg_direction_body(leg, c.side_angles_rad));
    (hip, dir)
}
