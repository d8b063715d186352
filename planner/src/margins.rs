//! What every plan keeps: the box of body poses a deployer may hold ([`HoldRegion`]) and the
//! safety margins ([`Margins`]), with their documented defaults.

use serde::{Deserialize, Serialize};

/// A box of body poses (section frame, metres, radians): a scenario's given hold region, or the
/// bounding box of a deployer arm's region (`DeployerArm::region`).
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
    /// True when the pose lies in the box.
    pub fn contains(&self, x_m: f64, y_m: f64, yaw_rad: f64) -> bool {
        (self.x_m[0]..=self.x_m[1]).contains(&x_m)
            && (self.y_m[0]..=self.y_m[1]).contains(&y_m)
            && (self.yaw_rad[0]..=self.yaw_rad[1]).contains(&yaw_rad)
    }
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
