//! Faults the scenario can schedule (by time or by event) or a test can inject at once.

use serde::{Deserialize, Serialize};
use stinger_proto::Leg;
use stinger_proto::Side;

use crate::error::{check_range, ScenarioError};

/// A force sensor: one per leg tip and one at the drill bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceSensor {
    /// The central leg's tip.
    Central,
    /// The left leg's tip.
    Left,
    /// The right leg's tip.
    Right,
    /// The drill bit.
    Bit,
}

impl ForceSensor {
    /// Index into `[_; 4]` arrays: legs in `Leg` order, then the bit.
    pub const fn index(self) -> usize {
        match self {
            ForceSensor::Central => 0,
            ForceSensor::Left => 1,
            ForceSensor::Right => 2,
            ForceSensor::Bit => 3,
        }
    }

    /// The sensor at a leg's tip.
    pub const fn of_leg(leg: Leg) -> ForceSensor {
        match leg {
            Leg::Central => ForceSensor::Central,
            Leg::Left => ForceSensor::Left,
            Leg::Right => ForceSensor::Right,
        }
    }
}

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultKind {
    /// The sensor's line goes dead: it reads 0 N from now on.
    ForceSensorDropout {
        /// Which sensor.
        sensor: ForceSensor,
    },
    /// The sensor keeps reporting its last reading.
    ForceSensorFreeze {
        /// Which sensor.
        sensor: ForceSensor,
    },
    /// The sensor reads NaN.
    ForceSensorNan {
        /// Which sensor.
        sensor: ForceSensor,
    },
    /// A leg's actuator stops moving whatever it is commanded (it still holds its length).
    ActuatorStall {
        /// Which leg.
        leg: Leg,
    },
    /// The wall crumbles under a leg's tip: the rock there recedes by `depth_m` and its friction
    /// falls to a tenth, so the tip slips.
    TipSlip {
        /// Which leg.
        leg: Leg,
        /// How far the rock surface recedes under the tip.
        #[serde(default = "default_crumble_m")]
        depth_m: f64,
    },
    /// A side joint's encoder reads `offset_rad` off for `duration_s`.
    EncoderGlitch {
        /// Which joint.
        side: Side,
        /// The error added to the reading.
        #[serde(default = "default_glitch_rad")]
        offset_rad: f64,
        /// How long the glitch lasts.
        #[serde(default = "default_glitch_s")]
        duration_s: f64,
    },
    /// The supply voltage sags by `drop_v` for `duration_s` (forever if `None`).
    SupplyVoltageDrop {
        /// Volts lost.
        drop_v: f64,
        /// How long the sag lasts.
        #[serde(default)]
        duration_s: Option<f64>,
    },
}

fn default_crumble_m() -> f64 {
    0.01
}
fn default_glitch_rad() -> f64 {
    0.5
}
fn default_glitch_s() -> f64 {
    0.2
}

/// A mission event a fault can wait for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultEvent {
    /// Some leg tip first presses on rock (true normal force above 1 N).
    AnyLegContact,
    /// All three leg tips press on rock.
    AllLegsContact,
    /// The bit presses on rock.
    BitContact,
    /// The bit starts cutting (depth above zero).
    Drilling,
    /// The deployment robot lets go.
    HolderReleased,
}

/// A fault the scenario schedules: at a time, or when an event first happens.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduledFault {
    /// Fire at this simulated time.
    #[serde(default)]
    pub at_s: Option<f64>,
    /// Fire when this event first happens (after `at_s`, if both are given).
    #[serde(default)]
    pub on_event: Option<FaultEvent>,
    /// The fault.
    pub fault: FaultKind,
}

impl FaultKind {
    /// Checks the fault's numbers, naming the field of fault `i` in the scenario.
    pub(crate) fn check(&self, prefix: &str) -> Result<(), ScenarioError> {
        match *self {
            FaultKind::TipSlip { depth_m, .. } => {
                check_range(&format!("{prefix}.depth_m"), depth_m, 0.0, 0.5)
            }
            FaultKind::EncoderGlitch {
                offset_rad,
                duration_s,
                ..
            } => {
                check_range(&format!("{prefix}.offset_rad"), offset_rad, -10.0, 10.0)?;
                check_range(&format!("{prefix}.duration_s"), duration_s, 0.0, 1.0e6)
            }
            FaultKind::SupplyVoltageDrop { drop_v, duration_s } => {
                check_range(&format!("{prefix}.drop_v"), drop_v, 0.0, 100.0)?;
                match duration_s {
                    Some(d) => check_range(&format!("{prefix}.duration_s"), d, 0.0, 1.0e6),
                    None => Ok(()),
                }
            }
            _ => Ok(()),
        }
    }
}

/// Checks scheduled fault `i`: a trigger, and sane numbers.
pub(crate) fn check_scheduled(i: usize, f: &ScheduledFault) -> Result<(), ScenarioError> {
    if f.at_s.is_none() && f.on_event.is_none() {
        return Err(ScenarioError::OutOfRange {
            field: format!("faults[{i}]"),
            value: f64::NAN,
            allowed: "a trigger: at_s, on_event or both".into(),
        });
    }
    if let Some(t) = f.at_s {
        check_range(&format!("faults[{i}].at_s"), t, 0.0, 1.0e6)?;
    }
    f.fault.check(&format!("faults[{i}].fault"))
}
