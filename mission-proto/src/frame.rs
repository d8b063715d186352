//! The backend interface types: what a backend reports ([`SensorFrame`]) and what the controller
//! asks of it ([`Setpoints`]). The simulator, the serial link and the Zenoh telemetry all carry
//! these, so they live here, in the crate every other crate shares.

use serde::{Deserialize, Serialize};

/// The drill unit's readings.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DrillReading {
    /// Alignment joint angle from the up axis (positive towards the left).
    pub align_angle_rad: f64,
    /// Extension of the drill's prismatic joint, 0 = retracted.
    pub extension_m: f64,
    /// Axial force on the bit (compression positive).
    pub bit_force_n: f64,
    /// Whether the bit is rotating.
    pub spinning: bool,
    /// Depth drilled into the rock in this hole.
    pub depth_m: f64,
}

/// What the support robot tops up.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Consumables {
    /// Battery energy left.
    pub battery_energy_j: f64,
    /// Drilling fluid left.
    pub drilling_fluid_l: f64,
    /// Bit wear, 0 = new, 1 = worn out.
    pub bit_wear: f64,
}

/// An inertial measurement unit on the body: beyond the paper's hardware, an option a robot may
/// carry so the hand-over and bracing see the body turn, not only the legs' forces.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ImuReading {
    /// The body's attitude in the section's plane (its yaw in the kinematics convention).
    pub attitude_rad: f64,
    /// Its rate of turn.
    pub rate_rad_per_s: f64,
}

/// What the holder (the deployment robot's grip) reports about itself: not a sensor of the
/// Stinger's, but of the robot that holds it (its gripper's load and its arm's encoders).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct HolderReport {
    /// The share of its full grip it carries: 1 grips, 0 has let go, in between eased.
    pub load_fraction: f64,
    /// How far the body has moved from where the holder last gripped it or began to ease.
    pub moved_m: f64,
}

/// One time-stamped reading of every sensor, as a backend reports it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SensorFrame {
    /// Backend time of the reading (simulated or firmware clock).
    pub time_s: f64,
    /// Axial force at each leg tip, compression positive, indexed by `Leg`.
    pub leg_force_n: [f64; 3],
    /// Each leg's length, hip to tip, indexed by `Leg`.
    pub leg_length_m: [f64; 3],
    /// Side joint angles from the encoders, indexed by `Side`.
    pub side_angle_rad: [f64; 2],
    /// Limit switch at the lower end (-90 deg) of each side joint is pressed.
    pub side_limit_min: [bool; 2],
    /// Limit switch at the upper end (+90 deg) of each side joint is pressed.
    pub side_limit_max: [bool; 2],
    /// The drill unit.
    pub drill: DrillReading,
    /// Supply voltage.
    pub supply_voltage_v: f64,
    /// Energy used since start.
    pub energy_used_j: f64,
    /// Battery, fluid and bit wear, where a sensor reports them (`None` on a robot whose
    /// firmware does not: serial protocol v1 sends none).
    #[serde(default)]
    pub consumables: Option<Consumables>,
    /// The body's IMU, where one is fitted.
    #[serde(default)]
    pub imu: Option<ImuReading>,
    /// What the robot's firmware reports about itself (all clear where there is no firmware).
    #[serde(default)]
    pub firmware: FirmwareFlags,
}

/// The firmware's own status bits (docs/serial-protocol.md, telemetry `status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FirmwareFlags {
    /// The firmware's e-stop latch holds every motor off until `ClearEStop`.
    pub estop_latched: bool,
    /// The firmware's command watchdog stopped the motors.
    pub watchdog_tripped: bool,
    /// The motor drivers are disabled.
    pub motors_disabled: bool,
}

/// What the controller commands each actuator to do for the next step.
///
/// `Setpoints::default()` is the safe state: every motor stopped, worm gears holding, the drill
/// still.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Setpoints {
    /// Extension speed of each leg (positive extends), indexed by `Leg`.
    pub leg_velocity_mps: [f64; 3],
    /// Position target of each side joint; `None` leaves the motor off (the worm gear holds).
    pub side_angle_target_rad: [Option<f64>; 2],
    /// Position target of the drill's alignment joint; `None` holds it.
    pub drill_align_target_rad: Option<f64>,
    /// Extension speed of the drill (positive towards the rock).
    pub drill_velocity_mps: f64,
    /// Rotate the bit.
    pub drill_spin: bool,
}

impl Setpoints {
    /// Every motor stopped: the safe state.
    pub const STOP: Setpoints = Setpoints {
        leg_velocity_mps: [0.0; 3],
        side_angle_target_rad: [None; 2],
        drill_align_target_rad: None,
        drill_velocity_mps: 0.0,
        drill_spin: false,
    };

    /// True when nothing moves.
    pub fn is_stopped(&self) -> bool {
        self.leg_velocity_mps.iter().all(|v| *v == 0.0)
            && self.side_angle_target_rad.iter().all(Option::is_none)
            && self.drill_align_target_rad.is_none()
            && self.drill_velocity_mps == 0.0
            && !self.drill_spin
    }
}
