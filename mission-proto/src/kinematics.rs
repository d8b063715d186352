//! Forward and inverse kinematics in the tunnel cross-section (see the crate docs for the frame).

use serde::{Deserialize, Serialize};

use crate::{Leg, RobotSpec, Side, Vec2};

/// The body's pose in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct BodyPose {
    /// Body point, x across the tunnel.
    pub x_m: f64,
    /// Body point, y up.
    pub y_m: f64,
    /// Rotation of the body's up axis from world +y, counter-clockwise.
    pub yaw_rad: f64,
}

impl BodyPose {
    /// The body point as a vector.
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x_m, self.y_m)
    }

    /// The body's up axis in the world frame.
    pub fn up(&self) -> Vec2 {
        Vec2::new(-self.yaw_rad.sin(), self.yaw_rad.cos())
    }

    /// A body-frame vector expressed in the world frame (rotation only).
    pub fn rotate(&self, v: Vec2) -> Vec2 {
        let (s, c) = self.yaw_rad.sin_cos();
        Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }

    /// A world-frame vector expressed in the body frame (rotation only).
    pub fn unrotate(&self, v: Vec2) -> Vec2 {
        let (s, c) = self.yaw_rad.sin_cos();
        Vec2::new(c * v.x + s * v.y, -s * v.x + c * v.y)
    }

    /// Where a body-frame point lies in the world.
    pub fn to_world(&self, p: Vec2) -> Vec2 {
        self.position() + self.rotate(p)
    }
}

/// Unit direction of a leg from its hip, in the body frame.
pub fn leg_direction_body(leg: Leg, side_angles_rad: [f64; 2]) -> Vec2 {
    match leg.side() {
        None => Vec2::new(0.0, -1.0),
        Some(side) => {
            let t = side_angles_rad[side.index()];
            Vec2::new(side.outward_sign() * t.cos(), t.sin())
        }
    }
}

/// The three leg tips (and hips) for a body pose, side angles and leg lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardResult {
    /// Hip of each leg in the world, indexed by `Leg`.
    pub hips: [Vec2; 3],
    /// Tip of each leg in the world, indexed by `Leg`.
    pub tips: [Vec2; 3],
}

/// Forward kinematics: body pose, side angles and leg lengths give the leg tips.
pub fn forward(
    spec: &RobotSpec,
    pose: &BodyPose,
    side_angles_rad: [f64; 2],
    leg_lengths_m: [f64; 3],
) -> ForwardResult {
    let mut hips = [Vec2::zeros(); 3];
    let mut tips = [Vec2::zeros(); 3];
    for leg in Leg::ALL {
        let i = leg.index();
        let hip = spec.hip_offsets_m.of(leg);
        let dir = leg_direction_body(leg, side_angles_rad);
        hips[i] = pose.to_world(hip);
        tips[i] = pose.to_world(hip + dir * leg_lengths_m[i]);
    }
    ForwardResult { hips, tips }
}

/// One limit that an inverse solution breaks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "limit", rename_all = "snake_case")]
pub enum LimitViolation {
    /// A leg would have to be shorter than its minimum.
    TooShort {
        /// Which leg.
        leg: Leg,
        /// The length it would need.
        length_m: f64,
        /// Its minimum.
        min_m: f64,
    },
    /// A leg would have to be longer than its maximum.
    TooLong {
        /// Which leg.
        leg: Leg,
        /// The length it would need.
        length_m: f64,
        /// Its maximum.
        max_m: f64,
    },
    /// A side joint would have to turn past a limit.
    AngleOutOfRange {
        /// Which joint.
        side: Side,
        /// The angle it would need.
        angle_rad: f64,
        /// Its lower limit.
        min_rad: f64,
        /// Its upper limit.
        max_rad: f64,
    },
    /// The body sits on the central anchor (or the hip geometry admits no central leg line).
    NoCentralLeg,
}

impl std::fmt::Display for LimitViolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LimitViolation::TooShort {
                leg,
                length_m,
                min_m,
            } => {
                write!(
                    f,
                    "{leg} leg needs {length_m:.4} m, below its minimum {min_m} m"
                )
            }
            LimitViolation::TooLong {
                leg,
                length_m,
                max_m,
            } => {
                write!(
                    f,
                    "{leg} leg needs {length_m:.4} m, above its maximum {max_m} m"
                )
            }
            LimitViolation::AngleOutOfRange {
                side,
                angle_rad,
                min_rad,
                max_rad,
            } => write!(
                f,
                "{side} joint needs {:.2} deg, outside [{:.1}, {:.1}] deg",
                angle_rad.to_degrees(),
                min_rad.to_degrees(),
                max_rad.to_degrees()
            ),
            LimitViolation::NoCentralLeg => {
                f.write_str("the body cannot sit on the central anchor's leg line")
            }
        }
    }
}

/// What an inverse solution implies: the pose, every joint value, and which limits fail.
#[derive(Debug, Clone, PartialEq)]
pub struct InverseResult {
    /// The body pose (its yaw set by the central leg pointing at its anchor).
    pub pose: BodyPose,
    /// Leg lengths, indexed by `Leg`.
    pub leg_lengths_m: [f64; 3],
    /// Side joint angles, indexed by `Side`.
    pub side_angles_rad: [f64; 2],
    /// Every limit that fails; empty when the configuration is reachable.
    pub violations: Vec<LimitViolation>,
}

impl InverseResult {
    /// True when every limit holds.
    pub fn is_reachable(&self) -> bool {
        self.violations.is_empty()
    }
}

/// Inverse kinematics: for a body point and three anchors (central, left, right), the leg
/// lengths and side angles the robot needs, and the limits that fail.
///
/// The central leg is rigid to the body, so the anchor fixes the yaw: the body turns until the
/// central leg's line (through its hip) passes through the central anchor, anchor below the body.
pub fn inverse(spec: &RobotSpec, body: Vec2, anchors: [Vec2; 3]) -> InverseResult {
    let hc = spec.hip_offsets_m.of(Leg::Central);
    let d = anchors[Leg::Central.index()] - body;
    let r = d.norm();
    let mut violations = Vec::new();
    // In the body frame the anchor must be at (hc.x, y < hc.y): |d| cos(beta - yaw) = hc.x.
    let yaw = if r > 1e-12 && hc.x.abs() <= r {
        let beta = d.y.atan2(d.x);
        beta + (hc.x / r).acos()
    } else {
        violations.push(LimitViolation::NoCentralLeg);
        0.0
    };
    let pose = BodyPose {
        x_m: body.x,
        y_m: body.y,
        yaw_rad: yaw,
    };
    let mut lengths = [0.0; 3];
    let mut angles = [0.0; 2];
    for leg in Leg::ALL {
        let v = pose.unrotate(anchors[leg.index()] - body) - spec.hip_offsets_m.of(leg);
        lengths[leg.index()] = v.norm();
        if let Some(side) = leg.side() {
            angles[side.index()] = v.y.atan2(side.outward_sign() * v.x);
        }
    }
    if !violations.contains(&LimitViolation::NoCentralLeg) {
        let central_along = hc.y - pose.unrotate(d).y;
        if central_along <= 0.0 {
            violations.push(LimitViolation::NoCentralLeg);
        }
    }
    let (lmin, lmax) = spec.leg_length_range();
    for leg in Leg::ALL {
        let l = lengths[leg.index()];
        if l < lmin {
            violations.push(LimitViolation::TooShort {
                leg,
                length_m: l,
                min_m: lmin,
            });
        } else if l > lmax {
            violations.push(LimitViolation::TooLong {
                leg,
                length_m: l,
                max_m: lmax,
            });
        }
    }
    for side in Side::ALL {
        let (amin, amax) = spec.side_angle_range(side);
        let a = angles[side.index()];
        if !(amin..=amax).contains(&a) {
            violations.push(LimitViolation::AngleOutOfRange {
                side,
                angle_rad: a,
                min_rad: amin,
                max_rad: amax,
            });
        }
    }
    InverseResult {
        pose,
        leg_lengths_m: lengths,
        side_angles_rad: angles,
        violations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn convention_stowed_horizontal_and_up() {
        let s = RobotSpec::default();
        let pose = BodyPose::default();
        let f = forward(&s, &pose, [-FRAC_PI_2, 0.0], [1.0, 1.0, 1.0]);
        assert!((f.tips[0] - Vec2::new(0.0, -1.0)).norm() < 1e-12);
        assert!(
            (f.tips[1] - Vec2::new(0.0, -1.0)).norm() < 1e-12,
            "left stowed"
        );
        assert!(
            (f.tips[2] - Vec2::new(1.0, 0.0)).norm() < 1e-12,
            "right horizontal"
        );
        let f = forward(&s, &pose, [FRAC_PI_2, 0.0], [1.0, 1.0, 1.0]);
        assert!((f.tips[1] - Vec2::new(0.0, 1.0)).norm() < 1e-12, "left up");
        let f = forward(&s, &pose, [0.0, 0.0], [1.0, 1.0, 1.0]);
        assert!(
            (f.tips[1] - Vec2::new(-1.0, 0.0)).norm() < 1e-12,
            "left on the left"
        );
    }

    #[test]
    fn inverse_names_the_failing_limits() {
        let s = RobotSpec::default();
        let anchors = [
            Vec2::new(0.0, 0.0),
            Vec2::new(-2.0, 0.8),
            Vec2::new(0.3, 0.8),
        ];
        let inv = inverse(&s, Vec2::new(0.0, 0.8), anchors);
        assert!(inv
            .violations
            .iter()
            .any(|v| matches!(v, LimitViolation::TooLong { leg: Leg::Left, .. })));
        assert!(inv.violations.iter().any(|v| matches!(
            v,
            LimitViolation::TooShort {
                leg: Leg::Right,
                ..
            }
        )));
        // The right anchor on the left of the up axis breaks the right joint's range.
        let anchors = [
            Vec2::new(0.0, 0.0),
            Vec2::new(-0.8, 0.8),
            Vec2::new(-0.1, 1.7),
        ];
        let inv = inverse(&s, Vec2::new(0.0, 0.8), anchors);
        assert!(inv.violations.iter().any(|v| matches!(
            v,
            LimitViolation::AngleOutOfRange {
                side: Side::Right,
                ..
            }
        )));
    }
}
