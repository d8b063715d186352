//! [`PlanRequest`]: what the planner is asked (robot, section, gravity, friction, hold region,
//! drill target, hole) with documented defaults, and its validation into [`PlanError`].

use serde::{Deserialize, Serialize};
use stinger_proto::compliance::BraceCompliance;
use stinger_proto::{RobotSpec, Vec2};

use crate::reach::DeployerArm;
use crate::section::Section;

/// Why a request was refused before any planning (bad input never panics).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A number is outside its allowed range (or not finite).
    #[error("plan request: {field} = {value} is out of range; allowed {allowed}")]
    OutOfRange {
        /// Dotted name of the field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The cross-section polygon is unusable.
    #[error("plan request: section polygon {0}")]
    BadSection(String),
    /// The robot spec is invalid.
    #[error("plan request: {0}")]
    Spec(#[from] stinger_proto::SpecError),
}

/// A box of body poses (section frame, metres, radians): a scenario's given hold region, or the
/// bounding box of a deployer arm's region ([`DeployerArm::region`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HoldRegion {
    /// Body point x range, across the section.
    pub x_m: [f64; 2],
    /// Body point y range, up.
    pub y_m: [f64; 2],
    /// Yaw range of the body's up axis from world up, counter-clockwise.
    pub yaw_rad: [f64; 2],
}

impl HoldRegion {
    /// The default region for a section: the default deployer arm's bounding box
    /// ([`DeployerArm::default`]); the arm's own reach also bounds the plan (`PlanRequest::arm`).
    pub fn default_for(section: &Section) -> HoldRegion {
        DeployerArm::default()
            .region(section, &Margins::default())
            .bounds
    }

    /// True when the pose lies in the box.
    pub fn contains(&self, x_m: f64, y_m: f64, yaw_rad: f64) -> bool {
        (self.x_m[0]..=self.x_m[1]).contains(&x_m)
            && (self.y_m[0]..=self.y_m[1]).contains(&y_m)
            && (self.yaw_rad[0]..=self.yaw_rad[1]).contains(&yaw_rad)
    }
}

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

/// Safety margins every plan must keep (all positive; defaults documented per field).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Margins {
    /// Leg stroke kept free at both ends (20 mm): the brace still extends and retracts.
    pub stroke_m: f64,
    /// Joint angle kept from each limit switch (0.05 rad, 2.5 x the encoder's accuracy).
    pub joint_rad: f64,
    /// Angle kept inside the edge of every friction cone (3 deg).
    pub cone_rad: f64,
    /// Drill stroke kept after the hole is at depth (20 mm).
    pub reach_m: f64,
    /// Fraction of the actuators' rated force a leg may carry (0.9).
    pub force_fraction: f64,
    /// Least force a leg keeps on the rock under any planned load (20 N, twice the
    /// controller's 10 N contact threshold): no leg goes off the rock while drilling.
    pub contact_floor_n: f64,
    /// Swept clearance of a folded side leg's tip from the rock while it opens (10 mm).
    pub swing_clearance_m: f64,
    /// Lateral force (across the up axis, both ways) the preloaded brace must also hold (30 N).
    pub lateral_disturbance_n: f64,
    /// Pull on the bit while it is retracted out of its hole, as a fraction of the thrust asked
    /// (0.1): the load on the brace reversed.
    #[serde(default = "default_retract_pull")]
    pub retract_pull_fraction: f64,
    /// How far under its preload a side leg sags before the controller re-braces it (0.1, the
    /// controller's `preload_tolerance`).
    #[serde(default = "default_sag")]
    pub sag_fraction: f64,
    /// Reach kept inside the deployer arm's, shoulder to body point (30 mm): the tracked base
    /// stops within about 2 cm of where it is sent and the arm sags under the held body, so a
    /// pose at the rated reach may not be reached.
    #[serde(default = "default_arm_reach")]
    pub arm_reach_m: f64,
    /// Yaw kept inside each end of the wrist's range (2 deg, the brute-force oracle's yaw step
    /// and twice the planner's): the body settles a little as the legs take it.
    #[serde(default = "default_wrist_yaw")]
    pub wrist_yaw_rad: f64,
    /// How far aside of each leg's tip the rock must also lie within the leg's stroke (15 mm):
    /// the body settles a few millimetres in the grip as the legs take it and a side joint
    /// holds its angle to 0.02 rad (2 cm at a leg's length), so a tip next to a ledge's edge
    /// would slip past it (koutzi-x+050.5 faulted so: the right leg missed a ledge 1 cm away).
    #[serde(default = "default_edge")]
    pub edge_m: f64,
    /// Share of a tip's friction (`mu`) the compliant brace may use in any state of the
    /// hand-over and drilling (0.8; statics (5)): the linear model leaves out the legs' dynamics,
    /// the soft-bracing forces and the grip's easing steps, so a fifth of the friction is kept.
    #[serde(default = "default_tip_friction")]
    pub tip_friction_fraction: f64,
    /// Clearance the drill's line keeps from every rock but its face, from the body point to
    /// where it meets the face (10 mm): the body moves up to 6 mm in the grip as the legs take
    /// it and let it go (the simulator's worst), and the drill must stay clear of the rock then
    /// (koutzi-x+050.5's line passed 1.7 mm from a rock spike: as the legs let go the body sank
    /// 5.7 mm, the spike crossed the line and pressed the retracted bit with 4 kN).
    #[serde(default = "default_drill_clearance")]
    pub drill_clearance_m: f64,
}

fn default_drill_clearance() -> f64 {
    0.01
}

fn default_tip_friction() -> f64 {
    0.8
}

fn default_edge() -> f64 {
    0.015
}

fn default_arm_reach() -> f64 {
    0.03
}

fn default_wrist_yaw() -> f64 {
    2f64.to_radians()
}

fn default_retract_pull() -> f64 {
    0.1
}

fn default_sag() -> f64 {
    0.1
}

impl Default for Margins {
    fn default() -> Self {
        Margins {
            stroke_m: 0.02,
            joint_rad: 0.05,
            cone_rad: 3f64.to_radians(),
            reach_m: 0.02,
            force_fraction: 0.9,
            contact_floor_n: 20.0,
            swing_clearance_m: 0.01,
            lateral_disturbance_n: 30.0,
            retract_pull_fraction: default_retract_pull(),
            sag_fraction: default_sag(),
            arm_reach_m: default_arm_reach(),
            wrist_yaw_rad: default_wrist_yaw(),
            edge_m: default_edge(),
            tip_friction_fraction: default_tip_friction(),
            drill_clearance_m: default_drill_clearance(),
        }
    }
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

pub(crate) fn range(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), PlanError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(PlanError::OutOfRange {
            field,
            value,
            allowed: format!("[{lo}, {hi}]"),
        })
    }
}
