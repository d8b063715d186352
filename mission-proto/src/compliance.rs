//! The brace's compliance figures and the controller's hard-brace force, each in one place: the
//! simulator's default rock and grip, the controller's hand-over model and its hard bracing,
//! and the planner's settle check (`stinger_plan`, the brace as the compliant structure it is)
//! all read these, so the planner judges the brace the controller makes on the rock the
//! simulator models.

use serde::{Deserialize, Serialize};

/// The force each leg is hard-braced to (the controller's `hard_threshold_n` default).
pub const HARD_THRESHOLD_N: f64 = 140.0;
/// The default rock's contact stiffness along a tip's normal (in series with the leg's own).
pub const ROCK_NORMAL_STIFFNESS_N_PER_M: f64 = 1.0e6;
/// The default rock's stick stiffness along the face at a stuck tip (the leg's bending in
/// series with the rock's shear).
pub const ROCK_TANGENTIAL_STIFFNESS_N_PER_M: f64 = 1.0e5;
/// The softest stick stiffness the project models (the paper's scenario).
pub const SOFTEST_ROCK_TANGENTIAL_STIFFNESS_N_PER_M: f64 = 2.0e4;
/// The deployment robot's grip: translational stiffness (the simulator's default holder).
pub const HOLDER_STIFFNESS_N_PER_M: f64 = 1.0e5;
/// The deployment robot's grip: rotational stiffness.
pub const HOLDER_STIFFNESS_NM_PER_RAD: f64 = 1.0e4;

/// What the brace's compliance is made of, beside the legs' own axial stiffness
/// (`RobotSpec::legs`): the rock at the tips, the holder's grip while it holds, and the force
/// the controller hard-braces each leg to. Defaults are the constants above.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct BraceCompliance {
    /// Rock stiffness along a tip's normal (N/m).
    pub rock_normal_stiffness_n_per_m: f64,
    /// Stick stiffness along the face at a stuck tip (N/m).
    pub rock_tangential_stiffness_n_per_m: f64,
    /// The holder's translational grip stiffness (N/m).
    pub holder_stiffness_n_per_m: f64,
    /// The holder's rotational grip stiffness (N m/rad).
    pub holder_stiffness_nm_per_rad: f64,
    /// The force each leg is hard-braced to (N).
    pub hard_threshold_n: f64,
}

impl Default for BraceCompliance {
    fn default() -> Self {
        BraceCompliance {
            rock_normal_stiffness_n_per_m: ROCK_NORMAL_STIFFNESS_N_PER_M,
            rock_tangential_stiffness_n_per_m: ROCK_TANGENTIAL_STIFFNESS_N_PER_M,
            holder_stiffness_n_per_m: HOLDER_STIFFNESS_N_PER_M,
            holder_stiffness_nm_per_rad: HOLDER_STIFFNESS_NM_PER_RAD,
            hard_threshold_n: HARD_THRESHOLD_N,
        }
    }
}

/// The hand-over pushes a leg back to the hard threshold once it falls under this share of it
/// (a tenth below: the hysteresis keeps sensor noise from restarting the dwell).
pub const HANDOVER_REBRACE_FRACTION: f64 = 0.9;
