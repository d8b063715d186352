//! The deployment robot's configuration: its timings, drive and arm, and the flags that give
//! a `deployment-robot` an arm.

use stinger_plan::DeployerArm;

use crate::drive::DriveSpec;

/// The deployment robot's timings, drive and arm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct DeployerConfig {
    /// Drive and battery.
    pub drive: DriveSpec,
    /// Its arm: the region it can hold a body in, which its placements are planned with
    /// (docs/bracing.md, "The deployer's reach").
    #[serde(default)]
    // A planner type: its schema is left open (the planner crate derives none).
    #[cfg_attr(feature = "schema", schemars(with = "serde_json::Value"))]
    pub arm: DeployerArm,
    /// Closing the gripper on a Stinger, seconds.
    pub grip_s: f64,
    /// Lifting a Stinger onto the robot, seconds.
    pub lift_s: f64,
    /// Setting a Stinger down at a site, seconds.
    pub set_down_s: f64,
    /// Extra drain while gripping a Stinger, Wh per second.
    pub hold_drain_wh_per_s: f64,
}

/// The `deployment-robot` flags that give it `arm` (what a launcher passes it).
pub fn arm_flags(arm: &DeployerArm) -> Vec<String> {
    let pair = |v: [f64; 2]| format!("{},{}", v[0], v[1]);
    [
        ("--arm-base-height-m", arm.base_height_m.to_string()),
        ("--arm-base-x-m", pair(arm.base_x_m)),
        ("--arm-standoff-m", arm.standoff_m.to_string()),
        ("--arm-reach-m", arm.reach_m.to_string()),
        ("--arm-payload-kg", arm.payload_kg.to_string()),
        ("--arm-gripper-kg", arm.gripper_kg.to_string()),
        ("--arm-wrist-yaw-rad", pair(arm.wrist_yaw_rad)),
    ]
    .into_iter()
    // `--flag=value`: a value that starts with a minus is never taken for a flag.
    .map(|(f, v)| format!("{f}={v}"))
    .collect()
}

impl DeployerConfig {
    /// Checks the arm (the timings and drive are the shell's to check); the error names the
    /// field (`arm.reach_m`) and its allowed range.
    pub fn validate(&self) -> Result<(), stinger_plan::PlanError> {
        self.arm.validate()
    }
}

impl Default for DeployerConfig {
    fn default() -> Self {
        DeployerConfig {
            drive: DriveSpec::default(),
            arm: DeployerArm::default(),
            grip_s: 2.0,
            lift_s: 3.0,
            set_down_s: 3.0,
            hold_drain_wh_per_s: 0.01,
        }
    }
}
