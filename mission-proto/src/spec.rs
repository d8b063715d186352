//! [`RobotSpec`]: the robot's description and limits, with the paper's numbers as defaults.
//!
//! Loaded from TOML (every section and field optional, unknown fields refused) and validated:
//! an invalid value gets a [`SpecError`] that names the field, its value and the allowed range.

use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

use crate::{Leg, Side, Vec2};

/// Why a robot description was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// The TOML text could not be read (syntax, wrong type, unknown field).
    #[error("robot spec: {0}")]
    Parse(String),
    /// A field is outside its allowed range.
    #[error("robot spec: {field} = {value} is out of range; allowed {allowed}")]
    OutOfRange {
        /// Dotted path of the field, as written in the TOML file.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
}

/// The three prismatic legs (VEVOR linear actuators, paper "Mechatronic Design").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct LegSpec {
    /// Shortest leg length, hip to tip (actuator fully retracted).
    pub min_length_m: f64,
    /// Longest leg length (actuator at the end of its 500 mm stroke).
    pub max_length_m: f64,
    /// Rated push of each actuator; a stalled actuator pushes at most this.
    pub max_force_n: f64,
    /// Top extension speed of an actuator.
    pub max_speed_mps: f64,
    /// Axial stiffness of a leg's structure (its small compliance).
    pub stiffness_n_per_m: f64,
}

impl Default for LegSpec {
    fn default() -> Self {
        Self {
            min_length_m: 0.625,
            max_length_m: 1.125,
            max_force_n: 1000.0,
            max_speed_mps: 0.05,
            stiffness_n_per_m: 2.0e5,
        }
    }
}

/// The two side legs' revolute joints: DC motor through a 1:2 spur and a 1:40 worm gear.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct SideJointSpec {
    /// Lower joint limit (limit switch): folded alongside the central leg.
    pub min_angle_rad: f64,
    /// Upper joint limit (limit switch): pointing straight up.
    pub max_angle_rad: f64,
    /// Overall reduction R of the gearbox (80:1), self-locking.
    pub gear_ratio: f64,
    /// Motor stall torque T_in.
    pub motor_stall_torque_nm: f64,
    /// Lowest gearbox efficiency eta (the conservative bound).
    pub efficiency_min: f64,
    /// Highest gearbox efficiency eta.
    pub efficiency_max: f64,
    /// Top output speed (90 deg in about 2 s).
    pub max_speed_rad_s: f64,
    /// Accuracy of the joint angle from the encoder.
    pub encoder_accuracy_rad: f64,
}

impl Default for SideJointSpec {
    fn default() -> Self {
        Self {
            min_angle_rad: -FRAC_PI_2,
            max_angle_rad: FRAC_PI_2,
            gear_ratio: 80.0,
            motor_stall_torque_nm: 1.765,
            efficiency_min: 0.38,
            efficiency_max: 0.882,
            max_speed_rad_s: 0.8,
            encoder_accuracy_rad: 0.02,
        }
    }
}

impl SideJointSpec {
    /// Conservative output torque T_out = T_in * R * eta_min (53.656 Nm for the paper's joint).
    pub fn output_torque_nm(&self) -> f64 {
        self.motor_stall_torque_nm * self.gear_ratio * self.efficiency_min
    }
}

/// Where each leg is mounted on the body, in the body frame (x right, y up), metres.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct HipOffsets {
    /// Central leg's hip.
    pub central: [f64; 2],
    /// Left leg's hip (its revolute joint axis).
    pub left: [f64; 2],
    /// Right leg's hip.
    pub right: [f64; 2],
}

impl HipOffsets {
    /// The hip of `leg` as a vector in the body frame.
    pub fn of(&self, leg: Leg) -> Vec2 {
        let [x, y] = match leg {
            Leg::Central => self.central,
            Leg::Left => self.left,
            Leg::Right => self.right,
        };
        Vec2::new(x, y)
    }

    /// True when every hip sits at the body point, as in the paper's simplified analysis.
    pub fn all_zero(&self) -> bool {
        Leg::ALL.iter().all(|&l| self.of(l) == Vec2::zeros())
    }
}

/// The body (with the drill unit mounted) as a rigid body in the cross-section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct BodySpec {
    /// Mass of the whole robot.
    pub mass_kg: f64,
    /// Moment of inertia about the body point, in the cross-section's plane.
    pub inertia_kg_m2: f64,
}

impl Default for BodySpec {
    fn default() -> Self {
        Self {
            mass_kg: 30.0,
            inertia_kg_m2: 1.5,
        }
    }
}

/// The drill unit: alignment joint, prismatic extension, rotating bit, on the central leg's axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct DrillSpec {
    /// Distance from the body point to the bit with the extension retracted, along up.
    pub base_reach_m: f64,
    /// Stroke of the extension joint.
    pub stroke_m: f64,
    /// Top extension speed.
    pub max_speed_mps: f64,
    /// Highest thrust the extension can push with.
    pub max_thrust_n: f64,
    /// Alignment joint range, symmetric about the up axis.
    pub max_align_rad: f64,
}

impl Default for DrillSpec {
    fn default() -> Self {
        Self {
            // Long enough for the bit to reach the roof of a ~2.2 m drift from a body braced
            // about 1 m above the floor (the simulator's built-in and Koutzi scenarios).
            base_reach_m: 0.45,
            stroke_m: 0.75,
            max_speed_mps: 0.02,
            max_thrust_n: 1500.0,
            max_align_rad: FRAC_PI_2 / 3.0,
        }
    }
}

/// The whole robot description. `Default` is the paper's robot.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct RobotSpec {
    /// The three prismatic legs.
    pub legs: LegSpec,
    /// The two side joints.
    pub side_joints: SideJointSpec,
    /// Hip offsets, zero by default.
    pub hip_offsets_m: HipOffsets,
    /// Mass and inertia.
    pub body: BodySpec,
    /// The drill unit.
    pub drill: DrillSpec,
}

fn check(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), SpecError> {
    crate::range::within(value, lo, hi).map_err(|allowed| SpecError::OutOfRange {
        field,
        value,
        allowed,
    })
}

fn check_above(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), SpecError> {
    if value.is_finite() && value > lo && value <= hi {
        Ok(())
    } else {
        Err(SpecError::OutOfRange {
            field,
            value,
            allowed: format!("({lo}, {hi}]"),
        })
    }
}

impl RobotSpec {
    /// Reads a spec from TOML text (missing fields take the paper's values) and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self, SpecError> {
        let spec: RobotSpec = toml::from_str(text).map_err(|e| SpecError::Parse(e.to_string()))?;
        spec.validate()?;
        Ok(spec)
    }

    /// Writes the spec as TOML (the format `from_toml_str` reads).
    pub fn to_toml_string(&self) -> String {
        // A struct of plain numbers always serialises.
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks every field against its allowed range, and the fields against each other.
    pub fn validate(&self) -> Result<(), SpecError> {
        let l = &self.legs;
        check_above("legs.min_length_m", l.min_length_m, 0.0, 10.0)?;
        check_above("legs.max_length_m", l.max_length_m, l.min_length_m, 10.0)?;
        check_above("legs.max_force_n", l.max_force_n, 0.0, 1.0e5)?;
        check_above("legs.max_speed_mps", l.max_speed_mps, 0.0, 2.0)?;
        check_above("legs.stiffness_n_per_m", l.stiffness_n_per_m, 0.0, 1.0e9)?;
        let j = &self.side_joints;
        check(
            "side_joints.min_angle_rad",
            j.min_angle_rad,
            -std::f64::consts::PI,
            0.0,
        )?;
        check(
            "side_joints.max_angle_rad",
            j.max_angle_rad,
            0.0,
            std::f64::consts::PI,
        )?;
        check_above("side_joints.gear_ratio", j.gear_ratio, 0.0, 1.0e4)?;
        check_above(
            "side_joints.motor_stall_torque_nm",
            j.motor_stall_torque_nm,
            0.0,
            1.0e3,
        )?;
        check_above("side_joints.efficiency_min", j.efficiency_min, 0.0, 1.0)?;
        check(
            "side_joints.efficiency_max",
            j.efficiency_max,
            j.efficiency_min,
            1.0,
        )?;
        check_above("side_joints.max_speed_rad_s", j.max_speed_rad_s, 0.0, 20.0)?;
        check_above(
            "side_joints.encoder_accuracy_rad",
            j.encoder_accuracy_rad,
            0.0,
            0.5,
        )?;
        for (field, [x, y]) in [
            ("hip_offsets_m.central", self.hip_offsets_m.central),
            ("hip_offsets_m.left", self.hip_offsets_m.left),
            ("hip_offsets_m.right", self.hip_offsets_m.right),
        ] {
            check(field, x, -0.5, 0.5)?;
            check(field, y, -0.5, 0.5)?;
        }
        check_above("body.mass_kg", self.body.mass_kg, 0.0, 1.0e4)?;
        check_above("body.inertia_kg_m2", self.body.inertia_kg_m2, 0.0, 1.0e4)?;
        let d = &self.drill;
        check("drill.base_reach_m", d.base_reach_m, 0.0, 5.0)?;
        check_above("drill.stroke_m", d.stroke_m, 0.0, 5.0)?;
        check_above("drill.max_speed_mps", d.max_speed_mps, 0.0, 2.0)?;
        check_above("drill.max_thrust_n", d.max_thrust_n, 0.0, 1.0e5)?;
        check("drill.max_align_rad", d.max_align_rad, 0.0, FRAC_PI_2)?;
        Ok(())
    }

    /// The allowed angle range of a side joint (both sides share the spec's limits).
    pub fn side_angle_range(&self, _side: Side) -> (f64, f64) {
        (
            self.side_joints.min_angle_rad,
            self.side_joints.max_angle_rad,
        )
    }

    /// The allowed leg length range.
    pub fn leg_length_range(&self) -> (f64, f64) {
        (self.legs.min_length_m, self.legs.max_length_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_robot_and_valid() {
        let s = RobotSpec::default();
        s.validate().unwrap();
        assert_eq!(s.legs.min_length_m, 0.625);
        assert_eq!(s.legs.max_length_m, 1.125);
        assert_eq!(s.legs.max_force_n, 1000.0);
        assert!((s.side_joints.output_torque_nm() - 53.656).abs() < 1e-3);
        assert!(s.hip_offsets_m.all_zero());
    }

    #[test]
    fn empty_file_gives_defaults_and_round_trips() {
        assert_eq!(RobotSpec::from_toml_str("").unwrap(), RobotSpec::default());
        let s = RobotSpec::default();
        assert_eq!(RobotSpec::from_toml_str(&s.to_toml_string()).unwrap(), s);
    }

    #[test]
    fn out_of_range_field_is_named_with_value_and_range() {
        let err = RobotSpec::from_toml_str("[legs]\nmax_length_m = 0.5\n").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("legs.max_length_m"), "{msg}");
        assert!(msg.contains("0.5"), "{msg}");
        assert!(msg.contains("(0.625, 10]"), "{msg}");
    }

    #[test]
    fn unknown_field_and_bad_type_are_refused() {
        let err = RobotSpec::from_toml_str("[legs]\nmax_lenght_m = 1.0\n").unwrap_err();
        assert!(err.to_string().contains("max_lenght_m"), "{err}");
        let err = RobotSpec::from_toml_str("[legs]\nmax_length_m = \"long\"\n").unwrap_err();
        assert!(matches!(err, SpecError::Parse(_)));
        let err = RobotSpec::from_toml_str("[side_joints]\nmax_angle_rad = nan\n").unwrap_err();
        assert!(
            err.to_string().contains("side_joints.max_angle_rad"),
            "{err}"
        );
    }
}
