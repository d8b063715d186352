//! The mission vocabulary shared by the controller and the wire: phases, commands, events, fault
//! reasons, rejections and goal ids. Pure data with serde; field and variant names are
//! snake_case so MessagePack and JSON stay readable (Python's `msgpack` sees dicts).
//!
//! Compatibility: these types only grow additively (new variants, new optional fields).

use serde::{Deserialize, Serialize};

use crate::leg::{Leg, Side};

/// The controller's phase: where the robot is in its mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Idle, side legs folded, legs retracted: the deployment robot may carry it.
    Stowed,
    /// Side legs rotating to their target angles under position control.
    Opening,
    /// Side legs open, legs not yet braced: waiting for a brace command.
    Open,
    /// All legs extending until each touches rock (contact threshold).
    InitialBracing,
    /// All legs pushing on slowly until each holds the hard threshold for the sustain time.
    HardBracing,
    /// Firmly braced: ready to drill.
    Braced,
    /// Drill unit rotating to its alignment angle.
    DrillAligning,
    /// Drill extending until the bit touches rock.
    DrillApproaching,
    /// Bit rotating and advancing into the rock.
    Drilling,
    /// Bit stopped, drill retracting to its home.
    DrillRetracting,
    /// Legs retracting and side legs folding so the deployment robot can take the robot away.
    Releasing,
    /// A goal was aborted: everything stops, then the robot settles in a safe phase.
    Aborting,
    /// Emergency stop: every motor stopped until reset.
    EStop,
    /// A fault stopped every motor; `reset` leaves only once the cause is gone.
    Fault,
}

impl Phase {
    /// Every phase, in mission order.
    pub const ALL: [Phase; 14] = [
        Phase::Stowed,
        Phase::Opening,
        Phase::Open,
        Phase::InitialBracing,
        Phase::HardBracing,
        Phase::Braced,
        Phase::DrillAligning,
        Phase::DrillApproaching,
        Phase::Drilling,
        Phase::DrillRetracting,
        Phase::Releasing,
        Phase::Aborting,
        Phase::EStop,
        Phase::Fault,
    ];

    /// The snake_case name used on the wire and in files.
    pub const fn name(self) -> &'static str {
        match self {
            Phase::Stowed => "stowed",
            Phase::Opening => "opening",
            Phase::Open => "open",
            Phase::InitialBracing => "initial_bracing",
            Phase::HardBracing => "hard_bracing",
            Phase::Braced => "braced",
            Phase::DrillAligning => "drill_aligning",
            Phase::DrillApproaching => "drill_approaching",
            Phase::Drilling => "drilling",
            Phase::DrillRetracting => "drill_retracting",
            Phase::Releasing => "releasing",
            Phase::Aborting => "aborting",
            Phase::EStop => "e_stop",
            Phase::Fault => "fault",
        }
    }

    /// True for the phases where all three legs are braced against rock (drilling allowed).
    pub const fn is_braced_family(self) -> bool {
        matches!(
            self,
            Phase::Braced
                | Phase::DrillAligning
                | Phase::DrillApproaching
                | Phase::Drilling
                | Phase::DrillRetracting
        )
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Identifier of an accepted goal (a command that runs over time), unique per agent run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct GoalId(pub u64);

impl std::fmt::Display for GoalId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "goal-{}", self.0)
    }
}

/// Arguments of `open`: side joint angle targets, or the configured ones when absent.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OpenArgs {
    /// Target angle of each side joint, indexed by `Side`; `None` uses the configuration.
    #[serde(default)]
    pub side_angle_target_rad: Option<[f64; 2]>,
}

/// Arguments of `brace`: as `open` (used when bracing from `Stowed`, which opens first).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BraceArgs {
    /// Target angle of each side joint, indexed by `Side`; `None` uses the configuration.
    #[serde(default)]
    pub side_angle_target_rad: Option<[f64; 2]>,
}

/// Arguments of `drill`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrillArgs {
    /// Depth to drill into the rock.
    pub depth_m: f64,
    /// Axial thrust to hold on the bit while drilling.
    pub thrust_n: f64,
    /// Alignment joint angle from the up axis; `None` keeps the drill on the up axis.
    #[serde(default)]
    pub align_rad: Option<f64>,
}

/// Arguments of `cancel`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CancelArgs {
    /// The goal to cancel.
    pub goal_id: GoalId,
}

/// A command to the controller, as a person, a script or another robot sends it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "verb", content = "args")]
pub enum Command {
    /// Open the side legs to their target angles.
    Open(OpenArgs),
    /// Brace against the rock (opens first from `Stowed`).
    Brace(BraceArgs),
    /// Drill a hole from `Braced`, returning to `Braced`.
    Drill(DrillArgs),
    /// Retract the legs and fold the side legs, back to `Stowed`.
    Release,
    /// Stop the running goal and settle in a safe phase.
    Abort,
    /// Emergency stop: every motor stopped at once.
    Estop,
    /// Leave `EStop` or `Fault` (only once the fault's cause is gone).
    Reset,
    /// Cancel a running goal by id.
    Cancel(CancelArgs),
}

impl Command {
    /// The command's verb.
    pub const fn verb(&self) -> Verb {
        match self {
            Command::Open(_) => Verb::Open,
            Command::Brace(_) => Verb::Brace,
            Command::Drill(_) => Verb::Drill,
            Command::Release => Verb::Release,
            Command::Abort => Verb::Abort,
            Command::Estop => Verb::Estop,
            Command::Reset => Verb::Reset,
            Command::Cancel(_) => Verb::Cancel,
        }
    }
}

/// Machine-readable class of a refused command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RejectionCode {
    /// The command is not valid in the current phase.
    WrongPhase,
    /// An argument is outside its allowed range.
    InvalidArgument,
    /// `reset` was sent while the fault's cause is still present.
    FaultPersists,
    /// `cancel` named a goal that is not running.
    UnknownGoal,
}

/// Why a command was refused; nothing changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rejection {
    /// Machine-readable class.
    pub code: RejectionCode,
    /// The phase the controller was in.
    pub phase: Phase,
    /// Human-readable reason, naming the phase, field or value concerned.
    pub reason: String,
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "refused in phase {}: {}", self.phase, self.reason)
    }
}

impl std::error::Error for Rejection {}

/// A sensor whose reading can be judged bad.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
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
#[serde(rename_all = "snake_case")]
pub enum LimitEnd {
    /// The lower end (folded, -90 deg).
    Min,
    /// The upper end (+90 deg).
    Max,
}

/// Why the controller went to `Fault`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
    /// A leg force passed the safety limit outside drilling (where it only halts the drill).
    Overload {
        /// The leg.
        leg: Leg,
        /// The phase the controller was in.
        phase: Phase,
        /// The force.
        force_n: f64,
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
        }
    }
}

/// Why a drilling run stopped before its target depth, or why the drill halted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
        }
    }
}

/// How a goal ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "outcome")]
pub enum GoalOutcome {
    /// Reached its end state.
    Succeeded,
    /// Ended early for a safety reason, robot in a safe state (e.g. drill halted at the limit).
    Halted {
        /// Why.
        halt: SafetyHalt,
    },
    /// Ended by a fault.
    Failed {
        /// The fault.
        fault: FaultReason,
    },
    /// Ended by cancel, abort or estop.
    Cancelled,
}

/// What happened, as the controller reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum EventKind {
    /// The phase changed.
    PhaseChanged {
        /// The phase left.
        from: Phase,
        /// The phase entered.
        to: Phase,
    },
    /// A leg's filtered force passed the contact threshold: it touched rock and stopped.
    LegContact {
        /// The leg.
        leg: Leg,
        /// Its filtered force.
        force_n: f64,
    },
    /// A leg held the hard threshold for the sustain time (or was pushed past it by its partners).
    LegHardBraced {
        /// The leg.
        leg: Leg,
        /// Its filtered force.
        force_n: f64,
    },
    /// The bit touched rock.
    DrillContact {
        /// Bit force.
        force_n: f64,
    },
    /// The drill reached the target depth.
    DrillDepthReached {
        /// Depth drilled.
        depth_m: f64,
    },
    /// The drill halted for safety.
    SafetyHalt {
        /// Why.
        halt: SafetyHalt,
    },
    /// A command was accepted as a goal.
    GoalAccepted {
        /// The goal id.
        goal_id: GoalId,
        /// The command's verb.
        verb: Verb,
    },
    /// A goal ended (see the outcome).
    GoalFinished {
        /// The goal id.
        goal_id: GoalId,
        /// How it ended.
        outcome: GoalOutcome,
    },
    /// A fault stopped the robot.
    Fault {
        /// The reason.
        reason: FaultReason,
    },
    /// The fault's cause is gone and `reset` cleared it.
    FaultCleared,
}

/// The verb of a command, as used in key expressions (`cmd/{verb}`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verb {
    /// `open`.
    Open,
    /// `brace`.
    Brace,
    /// `drill`.
    Drill,
    /// `release`.
    Release,
    /// `abort`.
    Abort,
    /// `estop`.
    Estop,
    /// `reset`.
    Reset,
    /// `cancel`.
    Cancel,
}

impl Verb {
    /// Every verb.
    pub const ALL: [Verb; 8] = [
        Verb::Open,
        Verb::Brace,
        Verb::Drill,
        Verb::Release,
        Verb::Abort,
        Verb::Estop,
        Verb::Reset,
        Verb::Cancel,
    ];

    /// The snake_case name.
    pub const fn name(self) -> &'static str {
        match self {
            Verb::Open => "open",
            Verb::Brace => "brace",
            Verb::Drill => "drill",
            Verb::Release => "release",
            Verb::Abort => "abort",
            Verb::Estop => "estop",
            Verb::Reset => "reset",
            Verb::Cancel => "cancel",
        }
    }
}

impl std::fmt::Display for Verb {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One event with its time stamp and sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Controller time of the event (the time passed to `step`).
    pub time_s: f64,
    /// Sequence number, increasing by one per event from 0.
    pub seq: u64,
    /// What happened.
    pub kind: EventKind,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_json_is_readable_and_strict() {
        let c = Command::Drill(DrillArgs {
            depth_m: 0.05,
            thrust_n: 200.0,
            align_rad: None,
        });
        let j = serde_json::to_string(&c).unwrap();
        assert!(j.contains("\"verb\":\"drill\""), "{j}");
        assert!(j.contains("\"depth_m\":0.05"), "{j}");
        let back: Command = serde_json::from_str(&j).unwrap();
        assert_eq!(back, c);
        let bad = r#"{"verb":"drill","args":{"depth_m":0.1,"thrust_n":1,"speed":3}}"#;
        assert!(serde_json::from_str::<Command>(bad).is_err());
        let open: Command = serde_json::from_str(r#"{"verb":"open","args":{}}"#).unwrap();
        assert_eq!(open, Command::Open(OpenArgs::default()));
        let rel: Command = serde_json::from_str(r#"{"verb":"release"}"#).unwrap();
        assert_eq!(rel, Command::Release);
    }

    #[test]
    fn events_and_faults_round_trip_with_names() {
        let e = Event {
            time_s: 1.5,
            seq: 3,
            kind: EventKind::Fault {
                reason: FaultReason::SensorBad {
                    sensor: Sensor::LegForce(Leg::Left),
                    problem: SensorProblem::Frozen,
                    phase: Phase::HardBracing,
                },
            },
        };
        let j = serde_json::to_string(&e).unwrap();
        assert!(j.contains("\"kind\":\"fault\""), "{j}");
        assert!(j.contains("\"reason\":\"sensor_bad\""), "{j}");
        assert!(j.contains("\"phase\":\"hard_bracing\""), "{j}");
        assert_eq!(serde_json::from_str::<Event>(&j).unwrap(), e);
        let g = EventKind::GoalAccepted {
            goal_id: GoalId(7),
            verb: Verb::Brace,
        };
        let j = serde_json::to_string(&g).unwrap();
        assert_eq!(serde_json::from_str::<EventKind>(&j).unwrap(), g);
        assert!(serde_json::from_str::<EventKind>(&j.replace("brace", "fly")).is_err());
    }

    #[test]
    fn fault_display_names_leg_and_phase() {
        let f = FaultReason::NoContact {
            leg: Leg::Right,
            phase: Phase::InitialBracing,
        };
        let s = f.to_string();
        assert!(s.contains("right") && s.contains("initial_bracing"), "{s}");
    }

    #[test]
    fn phase_names_match_serde() {
        for p in Phase::ALL {
            let j = serde_json::to_string(&p).unwrap();
            assert_eq!(j, format!("\"{}\"", p.name()));
        }
    }
}
