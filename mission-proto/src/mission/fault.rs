//! Fault reasons (with the sensor, leg or phase concerned) and safety halts.

use serde::{Deserialize, Serialize};

use super::Phase;
use crate::leg::{Leg, Side};

/// A sensor whose reading can be judged bad.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "sensor", content = "which")]
pub enum Sensor {
    /// A leg tip's force sensor.
    LegForce(Leg),
    /// A leg's length (extension) sensor.
    LegLength(Leg),
    /// A side joint's encoder.
    SideAngle(Side),
    /// The drill bit's force sensor.
    BitForce,
    /// The drill's extension sensor.
    DrillExtension,
    /// The drill's depth reading.
    DrillDepth,
    /// The drill's alignment encoder.
    DrillAlign,
    /// The frame's own time stamp.
    FrameTime,
}

impl std::fmt::Display for Sensor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Sensor::LegForce(l) => write!(f, "{l} leg force sensor"),
            Sensor::LegLength(l) => write!(f, "{l} leg length sensor"),
            Sensor::SideAngle(s) => write!(f, "{s} side joint encoder"),
            Sensor::BitForce => f.write_str("bit force sensor"),
            Sensor::DrillExtension => f.write_str("drill extension sensor"),
            Sensor::DrillDepth => f.write_str("drill depth sensor"),
            Sensor::DrillAlign => f.write_str("drill alignment encoder"),
            Sensor::FrameTime => f.write_str("frame time stamp"),
        }
    }
}

/// How a sensor reading was judged bad.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum SensorProblem {
    /// Not a number or infinite.
    NotFinite,
    /// Outside the physically possible range.
    OutOfRange,
    /// Exactly the same value for longer than the freeze time while the actuator moves.
    Frozen,
    /// Exactly zero frame after frame where noise is expected: the sensor's line is dead.
    Dead,
    /// Jumped while its joint was not driven (a self-locking joint cannot move by itself).
    Jump,
}

impl std::fmt::Display for SensorProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SensorProblem::NotFinite => "not a finite number",
            SensorProblem::OutOfRange => "out of range",
            SensorProblem::Frozen => "frozen",
            SensorProblem::Dead => "dead (reads exactly zero)",
            SensorProblem::Jump => "jumped while its joint was held",
        })
    }
}

/// Which limit switch of a side joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum LimitEnd {
    /// The lower end (folded, -90 deg).
    Min,
    /// The upper end (+90 deg).
    Max,
}

/// What made the load-transfer check refuse the hand-over.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "cause")]
pub enum HandOverCause {
    /// A leg's force fell below what the check allows while the holder eased.
    ForceFell {
        /// The leg.
        leg: Leg,
        /// Its filtered force.
        force_n: f64,
        /// The least it was allowed.
        min_n: f64,
    },
    /// A leg's force was falling fast (a tip sliding on the rock).
    ForceFalling {
        /// The leg.
        leg: Leg,
        /// The force rate (negative).
        force_rate_n_per_s: f64,
    },
    /// A leg had to re-extend further than the legs' and rock's compliance explain: the body is
    /// moving (sliding) as the holder eases.
    LegChased {
        /// The leg.
        leg: Leg,
        /// How far it re-extended since the hand-over began.
        extended_m: f64,
        /// The most allowed.
        limit_m: f64,
    },
    /// The holder felt the body move as it eased (the brace is sliding).
    BodyMoved {
        /// How far the body moved since the hand-over began.
        moved_m: f64,
        /// The most allowed.
        limit_m: f64,
    },
    /// The body turned in the section's plane (IMU attitude change).
    BodyTilted {
        /// The change since the hand-over began.
        change_rad: f64,
        /// The most allowed.
        limit_rad: f64,
    },
}

impl std::fmt::Display for HandOverCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HandOverCause::ForceFell {
                leg,
                force_n,
                min_n,
            } => write!(
                f,
                "{leg} leg force fell to {force_n:.0} N, below the {min_n:.0} N it must keep"
            ),
            HandOverCause::ForceFalling {
                leg,
                force_rate_n_per_s,
            } => write!(
                f,
                "{leg} leg force falling at {force_rate_n_per_s:.0} N/s (tip sliding)"
            ),
            HandOverCause::LegChased {
                leg,
                extended_m,
                limit_m,
            } => write!(
                f,
                "{leg} leg re-extended {:.1} mm to keep its force, more than the {:.1} mm its \
                 compliance explains: the body is sliding",
                extended_m * 1000.0,
                limit_m * 1000.0
            ),
            HandOverCause::BodyMoved { moved_m, limit_m } => write!(
                f,
                "the holder felt the body move {:.1} mm, more than the {:.1} mm allowed: the \
                 brace is sliding",
                moved_m * 1000.0,
                limit_m * 1000.0
            ),
            HandOverCause::BodyTilted {
                change_rad,
                limit_rad,
            } => write!(
                f,
                "body turned {:.1} deg, more than the {:.1} deg allowed",
                change_rad.to_degrees(),
                limit_rad.to_degrees()
            ),
        }
    }
}

/// Why the controller went to `Fault`.
/// A status bit of the robot's firmware that stops motion (docs/serial-protocol.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum FirmwareBit {
    /// `ESTOP`: the firmware's e-stop latch holds every motor off.
    Estop,
    /// `WATCHDOG`: the firmware's command watchdog stopped the motors.
    Watchdog,
    /// `ENABLED` clear: the motor drivers are disabled.
    MotorsDisabled,
}

impl std::fmt::Display for FirmwareBit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FirmwareBit::Estop => "its e-stop latch holds every motor off",
            FirmwareBit::Watchdog => "its command watchdog stopped the motors",
            FirmwareBit::MotorsDisabled => "its motor drivers are disabled",
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum FaultReason {
    /// A leg reached full extension without touching rock.
    NoContact {
        /// The leg.
        leg: Leg,
        /// The phase it was in.
        phase: Phase,
    },
    /// The drill reached the end of its stroke without the bit touching rock.
    DrillNoContact {
        /// The phase it was in.
        phase: Phase,
    },
    /// A braced leg lost its contact (force fell below the contact threshold).
    ContactLost {
        /// The leg.
        leg: Leg,
        /// The phase it was in.
        phase: Phase,
        /// The force when the loss was detected.
        force_n: f64,
    },
    /// A braced leg is slipping: force falling fast, or length creeping while it should hold.
    LegSlipping {
        /// The leg.
        leg: Leg,
        /// The phase it was in.
        phase: Phase,
        /// The force rate (negative: falling) when detected.
        force_rate_n_per_s: f64,
        /// The length change since the leg latched.
        creep_m: f64,
    },
    /// A sensor reading is NaN, out of range or frozen.
    SensorBad {
        /// The sensor.
        sensor: Sensor,
        /// What is wrong with it.
        problem: SensorProblem,
        /// The phase the controller was in.
        phase: Phase,
    },
    /// A side joint's limit switch was pressed when it should not be.
    UnexpectedLimit {
        /// The side joint.
        side: Side,
        /// Which end.
        end: LimitEnd,
        /// The phase the controller was in.
        phase: Phase,
    },
    /// A phase ran past its time-out.
    Timeout {
        /// The phase.
        phase: Phase,
        /// The time-out it exceeded.
        limit_s: f64,
    },
    /// The backend reports its link lost (or stopped delivering frames).
    LinkLost {
        /// The phase the controller was in.
        phase: Phase,
    },
    /// A leg's actuator does not move although it is driven (its length does not change).
    ActuatorStalled {
        /// The leg.
        leg: Leg,
        /// The phase the controller was in.
        phase: Phase,
    },
    /// A side leg met the wall (or stopped turning) before reaching its opening angle.
    SideBlocked {
        /// The side joint.
        side: Side,
        /// Its angle when it was stopped.
        angle_rad: f64,
        /// The leg's force then.
        force_n: f64,
        /// The phase the controller was in.
        phase: Phase,
    },
    /// The supply voltage fell below the configured minimum.
    SupplyLow {
        /// The voltage read.
        voltage_v: f64,
        /// The configured minimum.
        min_v: f64,
        /// The phase the controller was in.
        phase: Phase,
    },
    /// The load-transfer check refused the hand-over: the holder grips again, the legs hold.
    HandOverRefused {
        /// The holder's load fraction at the step that failed (1 = gripping fully).
        load_fraction: f64,
        /// What failed.
        cause: HandOverCause,
    },
    /// The holder (the deployment robot's grip) did not report the grip asked of it in time.
    HolderSilent {
        /// The load fraction asked (1 = grip fully).
        asked: f64,
        /// How long the controller waited.
        waited_s: f64,
        /// The phase the controller was in.
        phase: Phase,
    },
    /// The holder carrying the body went away (its liveliness token deleted) before the
    /// hand-over verified the brace without it: bracing stops where it is.
    HolderLost {
        /// The phase the controller was in.
        phase: Phase,
    },
    /// A second holder reported while the bound holder carried the body during bracing or the
    /// hand-over (the ids are in the `holder_refused` event beside it): the brace is not
    /// verified and the bound holder is asked to grip fully (it must not let go).
    HolderChanged {
        /// The share of the grip the bound holder was asked for.
        asked: f64,
        /// The phase the controller was in.
        phase: Phase,
    },
    /// A leg force passed the safety limit outside drilling (where it only halts the drill).
    Overload {
        /// The leg.
        leg: Leg,
        /// The phase the controller was in.
        phase: Phase,
        /// The force.
        force_n: f64,
    },
    /// The firmware stopped the motors by itself while the controller commanded motion.
    Firmware {
        /// The status bit that says so.
        bit: FirmwareBit,
        /// The phase the controller was in.
        phase: Phase,
    },
}

impl FaultReason {
    /// The snake_case name of the reason (the wire tag).
    pub const fn name(&self) -> &'static str {
        match self {
            FaultReason::NoContact { .. } => "no_contact",
            FaultReason::DrillNoContact { .. } => "drill_no_contact",
            FaultReason::ContactLost { .. } => "contact_lost",
            FaultReason::LegSlipping { .. } => "leg_slipping",
            FaultReason::SensorBad { .. } => "sensor_bad",
            FaultReason::UnexpectedLimit { .. } => "unexpected_limit",
            FaultReason::Timeout { .. } => "timeout",
            FaultReason::LinkLost { .. } => "link_lost",
            FaultReason::Overload { .. } => "overload",
            FaultReason::ActuatorStalled { .. } => "actuator_stalled",
            FaultReason::SupplyLow { .. } => "supply_low",
            FaultReason::SideBlocked { .. } => "side_blocked",
            FaultReason::HandOverRefused { .. } => "hand_over_refused",
            FaultReason::HolderSilent { .. } => "holder_silent",
            FaultReason::HolderLost { .. } => "holder_lost",
            FaultReason::HolderChanged { .. } => "holder_changed",
            FaultReason::Firmware { .. } => "firmware",
        }
    }
}

impl std::fmt::Display for FaultReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FaultReason::NoContact { leg, phase } => {
                write!(
                    f,
                    "{leg} leg reached full extension without contact during {phase}"
                )
            }
            FaultReason::DrillNoContact { phase } => write!(
                f,
                "drill reached the end of its stroke without bit contact during {phase}"
            ),
            FaultReason::ContactLost {
                leg,
                phase,
                force_n,
            } => write!(
                f,
                "{leg} leg lost contact during {phase} (force {force_n:.1} N)"
            ),
            FaultReason::LegSlipping {
                leg,
                phase,
                force_rate_n_per_s,
                creep_m,
            } => write!(
                f,
                "{leg} leg slipping during {phase} (force rate {force_rate_n_per_s:.0} N/s, \
                 creep {:.1} mm)",
                creep_m * 1000.0
            ),
            FaultReason::SensorBad {
                sensor,
                problem,
                phase,
            } => write!(f, "{sensor} {problem} during {phase}"),
            FaultReason::UnexpectedLimit { side, end, phase } => {
                let end = match end {
                    LimitEnd::Min => "lower",
                    LimitEnd::Max => "upper",
                };
                write!(
                    f,
                    "unexpected {end} limit switch on the {side} side joint during {phase}"
                )
            }
            FaultReason::Timeout { phase, limit_s } => {
                write!(f, "phase {phase} ran past its time-out of {limit_s:.1} s")
            }
            FaultReason::LinkLost { phase } => write!(f, "backend link lost during {phase}"),
            FaultReason::ActuatorStalled { leg, phase } => write!(
                f,
                "{leg} leg actuator stalled (driven but not moving) during {phase}"
            ),
            FaultReason::SideBlocked {
                side,
                angle_rad,
                force_n,
                phase,
            } => write!(
                f,
                "{side} side leg blocked at {:.1} deg (force {force_n:.1} N) during {phase}",
                angle_rad.to_degrees()
            ),
            FaultReason::SupplyLow {
                voltage_v,
                min_v,
                phase,
            } => write!(
                f,
                "supply voltage {voltage_v:.1} V below the minimum {min_v:.1} V during {phase}"
            ),
            FaultReason::Overload {
                leg,
                phase,
                force_n,
            } => write!(
                f,
                "{leg} leg force {force_n:.0} N passed the safety limit during {phase}"
            ),
            FaultReason::HolderSilent {
                asked,
                waited_s,
                phase,
            } => write!(
                f,
                "the holder did not report a grip of {:.0} % within {waited_s:.1} s during {phase}",
                asked * 100.0
            ),
            FaultReason::HolderLost { phase } => write!(
                f,
                "the holder carrying the body went away during {phase}, before the hand-over \
                 verified the brace without it; the legs hold as they are"
            ),
            FaultReason::HolderChanged { asked, phase } => write!(
                f,
                "a second holder reported during {phase} while the bound holder was asked for \
                 {:.0} % of its grip (the holder_refused event names both): the brace is not \
                 verified, the bound holder grips fully again, the legs hold as they are",
                asked * 100.0
            ),
            FaultReason::HandOverRefused {
                load_fraction,
                cause,
            } => write!(
                f,
                "hand-over refused with the holder at {:.0} %: {cause}; the holder grips again",
                load_fraction * 100.0
            ),
            FaultReason::Firmware { bit, phase } => {
                write!(f, "the firmware reports that {bit} during {phase}")
            }
        }
    }
}

/// Why a drilling run stopped before its target depth, or why the drill halted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "cause")]
pub enum SafetyHalt {
    /// A leg force passed the safety limit.
    LegOverload {
        /// The leg.
        leg: Leg,
        /// The force.
        force_n: f64,
    },
    /// The bit force passed the drill's thrust limit.
    BitOverload {
        /// The force.
        force_n: f64,
    },
    /// The bit stopped advancing: the thrust the brace allows does not cut this rock.
    DrillStalled {
        /// The thrust the brace allowed (below the requested one).
        allowed_thrust_n: f64,
        /// How long the depth did not advance.
        stalled_s: f64,
    },
}

impl std::fmt::Display for SafetyHalt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SafetyHalt::LegOverload { leg, force_n } => {
                write!(f, "{leg} leg force {force_n:.0} N passed the safety limit")
            }
            SafetyHalt::BitOverload { force_n } => {
                write!(
                    f,
                    "bit force {force_n:.0} N passed the drill's thrust limit"
                )
            }
            SafetyHalt::DrillStalled {
                allowed_thrust_n,
                stalled_s,
            } => write!(
                f,
                "the bit did not advance for {stalled_s:.0} s at the {allowed_thrust_n:.0} N \
                 thrust the brace allows"
            ),
        }
    }
}
