//! [`Timeouts`]: how long each phase may run. A motion phase's limit is derived from the robot's
//! stroke or angle range and the configured speed (the longest the motion can need), times
//! [`Timeouts::factor`], plus [`Timeouts::floor_s`]; a configured limit shorter than the motion
//! is refused, so no reachable target can time out. The motion itself is the configuration's
//! ([`super::ControllerConfig::motion_s`]).

use serde::{Deserialize, Serialize};
use stinger_proto::mission::Phase;

use super::config_error::ConfigError;

/// Per-phase time-outs: a phase running longer goes to `Fault` (`Timeout`). `None` (the default)
/// takes the limit derived from the motion; a value overrides it but may not be shorter than
/// the motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Timeouts {
    /// A derived limit is the motion's longest duration times this (room for slow-downs,
    /// settling and sensor noise).
    pub factor: f64,
    /// Added to every derived limit (start-up, filters, the last millimetres).
    pub floor_s: f64,
    /// Opening the side legs.
    pub opening_s: Option<f64>,
    /// Initial bracing (all legs to contact).
    pub initial_bracing_s: Option<f64>,
    /// Hard bracing.
    pub hard_bracing_s: Option<f64>,
    /// Aligning the drill.
    pub drill_aligning_s: Option<f64>,
    /// Extending the drill to the rock.
    pub drill_approaching_s: Option<f64>,
    /// Drilling itself.
    pub drilling_s: Option<f64>,
    /// Retracting the drill and restoring the brace's preload.
    pub drill_retracting_s: Option<f64>,
    /// Releasing (retract legs, fold side legs).
    pub releasing_s: Option<f64>,
    /// Aborting (retract the drill, stop).
    pub aborting_s: Option<f64>,
}

impl Default for Timeouts {
    fn default() -> Self {
        Self {
            factor: 2.0,
            floor_s: 5.0,
            opening_s: None,
            initial_bracing_s: None,
            hard_bracing_s: None,
            drill_aligning_s: None,
            drill_approaching_s: None,
            drilling_s: None,
            drill_retracting_s: None,
            releasing_s: None,
            aborting_s: None,
        }
    }
}

/// The phases that have a time-out, with their override field's name.
const TIMED: [(Phase, &str); 9] = [
    (Phase::Opening, "timeouts.opening_s"),
    (Phase::InitialBracing, "timeouts.initial_bracing_s"),
    (Phase::HardBracing, "timeouts.hard_bracing_s"),
    (Phase::DrillAligning, "timeouts.drill_aligning_s"),
    (Phase::DrillApproaching, "timeouts.drill_approaching_s"),
    (Phase::Drilling, "timeouts.drilling_s"),
    (Phase::DrillRetracting, "timeouts.drill_retracting_s"),
    (Phase::Releasing, "timeouts.releasing_s"),
    (Phase::Aborting, "timeouts.aborting_s"),
];

impl Timeouts {
    fn configured(&self, phase: Phase) -> Option<f64> {
        match phase {
            Phase::Opening => self.opening_s,
            Phase::InitialBracing => self.initial_bracing_s,
            Phase::HardBracing => self.hard_bracing_s,
            Phase::DrillAligning => self.drill_aligning_s,
            Phase::DrillApproaching => self.drill_approaching_s,
            Phase::Drilling => self.drilling_s,
            Phase::DrillRetracting => self.drill_retracting_s,
            Phase::Releasing => self.releasing_s,
            Phase::Aborting => self.aborting_s,
            _ => None,
        }
    }
}

impl Timeouts {
    /// The limit for `phase` whose motion takes at most `motion_s`: the override, else the
    /// motion times the factor plus the floor.
    pub fn limit_s(&self, phase: Phase, motion_s: f64) -> f64 {
        self.configured(phase)
            .unwrap_or(motion_s * self.factor + self.floor_s)
    }

    /// Refuse a factor below 1, a negative floor, or an override shorter than its motion
    /// (`motion_s(phase)`, the longest it takes at the configured speeds).
    pub fn validate(&self, motion_s: impl Fn(Phase) -> Option<f64>) -> Result<(), ConfigError> {
        let t = self;
        if !(t.factor >= 1.0 && t.factor <= 100.0) {
            return Err(ConfigError::OutOfRange {
                field: "timeouts.factor",
                value: t.factor,
                allowed: "1 ..= 100 (a time-out may not be shorter than its motion)".into(),
            });
        }
        if !(t.floor_s >= 0.0 && t.floor_s <= 3600.0) {
            return Err(ConfigError::OutOfRange {
                field: "timeouts.floor_s",
                value: t.floor_s,
                allowed: "0 ..= 3600".into(),
            });
        }
        for (phase, field) in TIMED {
            let (Some(motion), Some(v)) = (motion_s(phase), t.configured(phase)) else {
                continue;
            };
            if !(v.is_finite() && v >= motion) {
                return Err(ConfigError::OutOfRange {
                    field,
                    value: v,
                    allowed: format!(
                        ">= {motion:.1} s, the longest its motion takes at the configured speed"
                    ),
                });
            }
        }
        Ok(())
    }
}
