//! [`PlanRequest`]: what the planner is asked (robot, section, gravity, friction, hold region,
//! drill target, hole) with documented defaults, and its validation into [`PlanError`].

use serde::{Deserialize, Serialize};
use stinger_proto::compliance::BraceCompliance;
use stinger_proto::{RobotSpec, Vec2};

pub use crate::error::PlanError;
pub use crate::margins::{HoldRegion, Margins};

use crate::error::range;
use crate::reach::DeployerArm;
use crate::section::Section;

/// Where the drill points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DrillTarget {
    /// Along the body's up axis, coaxial with the central leg (the robot as built).
    UpAxis,
    /// At a rock point, within the drill's alignment range of the up axis.
    RockPoint {
        /// The point, section frame.
        point_m: [f64; 2],
    },
}

/// Default hole depth (100 mm, as the missions ask).
pub const DEFAULT_DEPTH_M: f64 = 0.1;
/// Default thrust the brace must hold: 300 N, above the default rock's 100 N cutting threshold.
pub const DEFAULT_THRUST_N: f64 = 300.0;
/// Least forces of the planned preload, statics (1) (central, left, right): the paper's
/// 280/140/140 N. The brace the controller really makes (each leg hard-braced to
/// `compliance.hard_threshold_n`) is the one statics (5) follows (`Plan::brace_preload_n`).
pub const DEFAULT_PRELOAD_N: [f64; 3] = [280.0, 140.0, 140.0];

/// A section near the site along the tunnel, for a refusal's nearest change.
#[derive(Debug, Clone, PartialEq)]
pub struct Neighbour {
    /// Its station less the site's, along the tunnel.
    pub offset_m: f64,
    /// Its cross-section.
    pub section: Section,
}

/// Everything the planner needs for one section.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// The robot.
    pub spec: RobotSpec,
    /// The cross-section (closed, counter-clockwise, metres, x across, y up).
    pub section: Section,
    /// Gravity in the section's plane; zero when it acts along the tunnel.
    pub gravity_mps2: Vec2,
    /// Mass the gravity acts on (default: the spec's body mass).
    pub mass_kg: f64,
    /// Coulomb friction coefficient between a tip and the rock.
    pub mu: f64,
    /// Box of body poses the plan keeps to.
    pub hold: HoldRegion,
    /// The deployer's arm: when set, the body point must also lie within its reach (and its
    /// payload carry the body); `None` for a given region alone.
    pub arm: Option<DeployerArm>,
    /// Where the drill points.
    pub drill: DrillTarget,
    /// Hole depth asked.
    pub depth_m: f64,
    /// Drill thrust the brace must hold.
    pub thrust_n: f64,
    /// Least leg forces of the planned preload (hard brace), central, left, right.
    pub preload_n: [f64; 3],
    /// Safety margins.
    pub margins: Margins,
    /// The rock's and the grip's stiffness and the controller's hard-brace force, for the
    /// compliant brace's check (statics (5)); a scenario's rock and holder, else the defaults.
    pub compliance: BraceCompliance,
    /// Sections a little along the tunnel (none by default): a refusal says whether one of them
    /// braces.
    pub neighbours: Vec<Neighbour>,
}

impl PlanRequest {
    /// A request with every default: real gravity, mu 0.6, the default deployer arm's reach,
    /// the drill on the up axis, a 100 mm hole at 300 N.
    pub fn new(spec: RobotSpec, section: Section) -> PlanRequest {
        let arm = DeployerArm::default();
        let margins = Margins::default();
        let hold = arm.region(&section, &margins).bounds;
        PlanRequest {
            arm: Some(arm),
            mass_kg: spec.body.mass_kg,
            spec,
            section,
            gravity_mps2: Vec2::new(0.0, -9.81),
            mu: 0.6,
            hold,
            drill: DrillTarget::UpAxis,
            depth_m: DEFAULT_DEPTH_M,
            thrust_n: DEFAULT_THRUST_N,
            preload_n: DEFAULT_PRELOAD_N,
            margins,
            compliance: BraceCompliance::default(),
            neighbours: Vec::new(),
        }
    }

    /// Holds the body with `arm`: its reach's box and its reach, each kept inside its limit
    /// by the margins (`Margins::arm_reach_m`, `Margins::wrist_yaw_rad`); set the margins first.
    pub fn set_arm(&mut self, arm: DeployerArm) {
        self.hold = arm.region(&self.section, &self.margins).bounds;
        self.arm = Some(arm);
    }

    /// Holds the body anywhere in a given box (a scenario's `[placement.reach]`), no arm.
    pub fn set_region(&mut self, hold: HoldRegion) {
        self.hold = hold;
        self.arm = None;
    }

    /// True when the deployer can hold the body at this pose (box, and the arm's reach).
    pub fn holdable(&self, x_m: f64, y_m: f64, yaw_rad: f64) -> bool {
        self.hold.contains(x_m, y_m, yaw_rad)
            && self.arm.is_none_or(|a| {
                let r = a.region(&self.section, &self.margins);
                r.holds(Vec2::new(x_m, y_m)) && r.bounds.contains(x_m, y_m, yaw_rad)
            })
    }

    /// Checks every field; the error names the field and its allowed range.
    pub fn validate(&self) -> Result<(), PlanError> {
        self.spec.validate()?;
        if let Some(arm) = &self.arm {
            arm.validate()?;
        }
        let g = self.gravity_mps2;
        range("gravity_mps2.x", g.x, -100.0, 100.0)?;
        range("gravity_mps2.y", g.y, -100.0, 100.0)?;
        range("mass_kg", self.mass_kg, 0.0, 1.0e4)?;
        range("mu", self.mu, 0.0, 5.0)?;
        let h = &self.hold;
        range("hold.x_m[0]", h.x_m[0], -1.0e3, 1.0e3)?;
        range("hold.x_m[1]", h.x_m[1], h.x_m[0], 1.0e3)?;
        range("hold.y_m[0]", h.y_m[0], -1.0e3, 1.0e3)?;
        range("hold.y_m[1]", h.y_m[1], h.y_m[0], 1.0e3)?;
        range("hold.yaw_rad[0]", h.yaw_rad[0], -1.5, 1.5)?;
        range("hold.yaw_rad[1]", h.yaw_rad[1], h.yaw_rad[0], 1.5)?;
        if let DrillTarget::RockPoint { point_m } = self.drill {
            range("drill.point_m[0]", point_m[0], -1.0e3, 1.0e3)?;
            range("drill.point_m[1]", point_m[1], -1.0e3, 1.0e3)?;
        }
        range("depth_m", self.depth_m, 0.0, self.spec.drill.stroke_m)?;
        range("thrust_n", self.thrust_n, 0.0, self.spec.drill.max_thrust_n)?;
        let fmax = self.spec.legs.max_force_n * self.margins.force_fraction;
        for (i, field) in ["preload_n[0]", "preload_n[1]", "preload_n[2]"]
            .into_iter()
            .enumerate()
        {
            range(field, self.preload_n[i], 0.0, fmax)?;
        }
        let m = &self.margins;
        let (lmin, lmax) = self.spec.leg_length_range();
        range("margins.stroke_m", m.stroke_m, 0.0, 0.25 * (lmax - lmin))?;
        range("margins.joint_rad", m.joint_rad, 0.0, 0.5)?;
        range("margins.cone_rad", m.cone_rad, 0.0, 0.5)?;
        range("margins.reach_m", m.reach_m, 0.0, self.spec.drill.stroke_m)?;
        range("margins.force_fraction", m.force_fraction, 0.1, 1.0)?;
        range(
            "margins.contact_floor_n",
            m.contact_floor_n,
            0.0,
            0.5 * self.spec.legs.max_force_n,
        )?;
        range("margins.swing_clearance_m", m.swing_clearance_m, 0.0, 0.2)?;
        range(
            "margins.lateral_disturbance_n",
            m.lateral_disturbance_n,
            0.0,
            self.spec.legs.max_force_n,
        )?;
        range(
            "margins.retract_pull_fraction",
            m.retract_pull_fraction,
            0.0,
            1.0,
        )?;
        range("margins.sag_fraction", m.sag_fraction, 0.0, 0.9)?;
        range("margins.arm_reach_m", m.arm_reach_m, 0.0, 0.2)?;
        range("margins.wrist_yaw_rad", m.wrist_yaw_rad, 0.0, 0.2)?;
        range("margins.edge_m", m.edge_m, 0.0, 0.1)?;
        range("margins.drill_clearance_m", m.drill_clearance_m, 0.0, 0.1)?;
        range(
            "margins.tip_friction_fraction",
            m.tip_friction_fraction,
            0.1,
            1.0,
        )?;
        let k = &self.compliance;
        range(
            "compliance.rock_normal_stiffness_n_per_m",
            k.rock_normal_stiffness_n_per_m,
            1.0e3,
            1.0e10,
        )?;
        range(
            "compliance.rock_tangential_stiffness_n_per_m",
            k.rock_tangential_stiffness_n_per_m,
            1.0e2,
            1.0e10,
        )?;
        range(
            "compliance.holder_stiffness_n_per_m",
            k.holder_stiffness_n_per_m,
            0.0,
            1.0e10,
        )?;
        range(
            "compliance.holder_stiffness_nm_per_rad",
            k.holder_stiffness_nm_per_rad,
            0.0,
            1.0e10,
        )?;
        range("compliance.hard_threshold_n", k.hard_threshold_n, 1.0, fmax)?;
        if let Some(arm) = &self.arm {
            // What is left of the arm inside its margins must still hold something.
            range(
                "margins.arm_reach_m",
                m.arm_reach_m,
                0.0,
                arm.reach_m - arm.standoff_m - 0.05,
            )?;
            range(
                "margins.wrist_yaw_rad",
                m.wrist_yaw_rad,
                0.0,
                0.5 * (arm.wrist_yaw_rad[1] - arm.wrist_yaw_rad[0]),
            )?;
        }
        Ok(())
    }
}
