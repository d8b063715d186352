//! [`DeployerArm`]: the deployment robot's arm, from which the region of body poses it can hold
//! follows (the planner's hold region), with its documented default (a 35 kg class collaborative
//! arm on a tracked base, see docs/bracing.md) and its validation.
//!
//! Geometry: the deployer stands on the floor behind the section, its arm's shoulder
//! `base_height_m` above the floor and `standoff_m` back along the tunnel from the section's
//! plane, anywhere across the drift within `base_x_m` of its middle. The body point is held
//! within `reach_m` of the shoulder (the arm's reach less the grip's offset from the flange), so
//! in the section's plane within `sqrt(reach^2 - standoff^2)` of the line of shoulder positions:
//! a capsule. Its yaw is the wrist's, within `wrist_yaw_rad`.

use serde::{Deserialize, Serialize};
use stinger_proto::Vec2;

use crate::error::{range, PlanError};
use crate::margins::{HoldRegion, Margins};
use crate::section::Section;

/// The deployment robot's arm as the planner needs it (metres, radians, kilograms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeployerArm {
    /// Height of the arm's shoulder axis above the floor under it (base deck plus arm base).
    pub base_height_m: f64,
    /// Where across the drift the deployer can put its shoulder, from the section's middle.
    pub base_x_m: [f64; 2],
    /// Distance along the tunnel from the shoulder to the section's plane: the deployer's front
    /// and the gripped body's depth keep it back from the braced legs.
    pub standoff_m: f64,
    /// Reach from the shoulder to the held body point (the arm's rated reach less the grip's
    /// offset from the flange to the body point).
    pub reach_m: f64,
    /// Rated payload at the grip's centre-of-gravity offset.
    pub payload_kg: f64,
    /// Mass of the gripper on the flange, counted against the payload.
    pub gripper_kg: f64,
    /// Yaw of the body the wrist can hold (the body's up axis from world up).
    pub wrist_yaw_rad: [f64; 2],
}

impl Default for DeployerArm {
    /// A 35 kg class collaborative arm (rated 35 kg at 1.70 m reach, e.g. Techman TM30S) on a
    /// tracked base: shoulder 0.60 m up, within +-0.20 m of the drift's middle, 0.70 m behind
    /// the section, 1.45 m from shoulder to body point (1.70 m less a 0.25 m grip), a 3 kg
    /// gripper, wrist yaw +-20 deg (docs/bracing.md argues each).
    fn default() -> Self {
        DeployerArm {
            base_height_m: 0.6,
            base_x_m: [-0.2, 0.2],
            standoff_m: 0.7,
            reach_m: 1.45,
            payload_kg: 35.0,
            gripper_kg: 3.0,
            wrist_yaw_rad: [-20f64.to_radians(), 20f64.to_radians()],
        }
    }
}

/// The body positions an arm can hold in one section: within `radius_m` of the segment from
/// `a` to `b` (the shoulder's positions), in the box `bounds`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmRegion {
    /// Shoulder at the left end of the deployer's track.
    pub a: Vec2,
    /// Shoulder at the right end.
    pub b: Vec2,
    /// Reach in the section's plane.
    pub radius_m: f64,
    /// Bounding box and yaw range.
    pub bounds: HoldRegion,
}

impl ArmRegion {
    /// Distance from `p` to the shoulder's segment.
    pub fn distance_m(&self, p: Vec2) -> f64 {
        let ab = self.b - self.a;
        let t = if ab.norm_squared() < 1e-12 {
            0.0
        } else {
            ((p - self.a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
        };
        (self.a + ab * t - p).norm()
    }

    /// True when the arm can hold the body point at `p` (yaw aside).
    pub fn holds(&self, p: Vec2) -> bool {
        self.distance_m(p) <= self.radius_m
    }
}

impl DeployerArm {
    /// Checks every field; the error names the field and its allowed range.
    pub fn validate(&self) -> Result<(), PlanError> {
        range("arm.base_height_m", self.base_height_m, 0.0, 5.0)?;
        range("arm.base_x_m[0]", self.base_x_m[0], -5.0, 5.0)?;
        range("arm.base_x_m[1]", self.base_x_m[1], self.base_x_m[0], 5.0)?;
        range("arm.standoff_m", self.standoff_m, 0.0, 5.0)?;
        // The arm must reach past the section's plane to hold anything in it.
        range(
            "arm.reach_m",
            self.reach_m,
            self.standoff_m + 0.05,
            self.standoff_m + 5.0,
        )?;
        range("arm.payload_kg", self.payload_kg, 0.0, 1.0e4)?;
        range("arm.gripper_kg", self.gripper_kg, 0.0, self.payload_kg)?;
        range("arm.wrist_yaw_rad[0]", self.wrist_yaw_rad[0], -1.5, 1.5)?;
        range(
            "arm.wrist_yaw_rad[1]",
            self.wrist_yaw_rad[1],
            self.wrist_yaw_rad[0],
            1.5,
        )?;
        Ok(())
    }

    /// Reach in the section's plane, from the shoulder's line, at the rated reach.
    pub fn plane_radius_m(&self) -> f64 {
        self.plane_radius_within_m(0.0)
    }

    /// Reach in the section's plane with `margin_m` kept inside the rated reach.
    pub fn plane_radius_within_m(&self, margin_m: f64) -> f64 {
        let reach = (self.reach_m - margin_m).max(0.0);
        (reach.powi(2) - self.standoff_m.powi(2)).max(0.0).sqrt()
    }

    /// Reach from the shoulder's track to the body point at `p` in `section` (3D: the
    /// standoff included).
    pub fn reach_to_m(&self, section: &Section, p: Vec2) -> f64 {
        let r = self.region(section, &Margins::default());
        (r.distance_m(p).powi(2) + self.standoff_m.powi(2)).sqrt()
    }

    /// Mass the arm would carry holding a body of `body_kg`.
    pub fn load_kg(&self, body_kg: f64) -> f64 {
        body_kg + self.gripper_kg
    }

    /// The region of body poses this arm can hold in `section` with the margins' room kept
    /// inside its limits: the capsule around the shoulder's track (the reach less
    /// `margins.arm_reach_m`), its bounding box clipped to the section, the wrist's yaw range
    /// less `margins.wrist_yaw_rad` at each end.
    pub fn region(&self, section: &Section, margins: &Margins) -> ArmRegion {
        let (x0, x1) = section.x_range();
        let (y0, y1) = section.y_range();
        let xc = 0.5 * (x0 + x1);
        let shoulder = |dx: f64| {
            let x = xc + dx;
            let floor = section.floor_below(x).unwrap_or(y0);
            Vec2::new(x, floor + self.base_height_m)
        };
        let (a, b) = (shoulder(self.base_x_m[0]), shoulder(self.base_x_m[1]));
        let r = self.plane_radius_within_m(margins.arm_reach_m);
        let yaw = self.wrist_yaw_rad;
        let keep = margins.wrist_yaw_rad.min(0.5 * (yaw[1] - yaw[0]).max(0.0));
        let bounds = HoldRegion {
            x_m: [(a.x - r).max(x0), (b.x + r).min(x1).max((a.x - r).max(x0))],
            y_m: [
                (a.y.min(b.y) - r).max(y0),
                (a.y.max(b.y) + r).min(y1).max((a.y.min(b.y) - r).max(y0)),
            ],
            yaw_rad: [yaw[0] + keep, yaw[1] - keep],
        };
        ArmRegion {
            a,
            b,
            radius_m: r,
            bounds,
        }
    }
}

impl HoldRegion {
    /// The default region for a section: the default deployer arm's bounding box
    /// ([`DeployerArm::default`]); the arm's own reach also bounds the plan (`PlanRequest::arm`).
    pub fn default_for(section: &Section) -> HoldRegion {
        DeployerArm::default()
            .region(section, &Margins::default())
            .bounds
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_arm_holds_its_body_and_reaches_a_roof_drill_height() {
        let arm = DeployerArm::default();
        arm.validate().unwrap();
        // Not at the margin: the default holds the paper's 30 kg robot with its gripper and
        // kilograms to spare.
        assert!(arm.payload_kg - arm.load_kg(30.0) >= 1.0);
        let s = Section::from_pairs(&[[-0.9, 0.0], [0.9, 0.0], [0.9, 2.3], [-0.9, 2.3]]).unwrap();
        let m = Margins::default();
        let reg = arm.region(&s, &m);
        assert!(reg.holds(Vec2::new(0.0, 1.7)), "{reg:?}");
        assert!(!reg.holds(Vec2::new(0.0, 0.6 + arm.plane_radius_m() + 0.01)));
        // The margins are kept inside the arm's limits, not at them.
        let top = 0.6 + arm.plane_radius_within_m(m.arm_reach_m);
        assert!(!reg.holds(Vec2::new(0.0, top + 1e-3)) && reg.holds(Vec2::new(0.0, top - 1e-3)));
        assert!(
            (arm.reach_to_m(&s, Vec2::new(0.0, top)) - (arm.reach_m - m.arm_reach_m)).abs() < 1e-9
        );
        assert_eq!(
            reg.bounds.yaw_rad,
            [
                arm.wrist_yaw_rad[0] + m.wrist_yaw_rad,
                arm.wrist_yaw_rad[1] - m.wrist_yaw_rad
            ]
        );
        assert!(reg.bounds.y_m[1] <= 2.3 && reg.bounds.x_m[0] >= -0.9);
    }

    #[test]
    fn each_field_out_of_range_is_named() {
        type Spoil = fn(&mut DeployerArm);
        let bad: [(&str, Spoil); 5] = [
            ("arm.base_height_m", |a| a.base_height_m = -0.1),
            ("arm.base_x_m[1]", |a| a.base_x_m = [0.2, -0.2]),
            ("arm.reach_m", |a| a.reach_m = a.standoff_m),
            ("arm.gripper_kg", |a| a.gripper_kg = f64::NAN),
            ("arm.wrist_yaw_rad[0]", |a| a.wrist_yaw_rad[0] = -2.0),
        ];
        for (field, spoil) in bad {
            let mut arm = DeployerArm::default();
            spoil(&mut arm);
            let err = arm.validate().unwrap_err().to_string();
            assert!(err.contains(field), "{field}: {err}");
        }
    }
}
