//! [`Timeouts`]: how long each phase may run. A motion phase's limit is derived from the robot's
//! stroke or angle range and the configured speed (the longest the motion can need), times
//! [`Timeouts::factor`], plus [`Timeouts::floor_s`]; a configured limit shorter than the motion
//! is refused, so no reachable target can time out.

use serde::{Deserialize, Serialize};
use stinger_proto::mission::Phase;
use stinger_proto::RobotSpec;

use super::config::{ConfigError, ControllerConfig};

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

/// The longest time `phase`'s motion can take at `config`'s speeds on `spec`'s robot: the full
/// stroke or angle range at the commanded speed. `None` for phases that do not time out.
pub fn motion_s(config: &ControllerConfig, spec: &RobotSpec, phase: Phase) -> Option<f64> {
    let stroke_m = spec.legs.max_length_m - spec.legs.min_length_m;
    let swing_s = (spec.side_joints.max_angle_rad - spec.side_joints.min_angle_rad)
        / spec.side_joints.max_speed_rad_s;
    let drill_out_s = |speed_mps: f64| spec.drill.stroke_m / speed_mps;
    Some(match phase {
        Phase::Opening => swing_s,
        // Every leg may need its whole stroke; the dwell is held once all touch.
        Phase::InitialBracing => stroke_m / config.contact_speed_mps + config.settle_s,
        Phase::HardBracing => stroke_m / config.hard_speed_mps + config.hard_sustain_s,
        Phase::DrillAligning => 2.0 * spec.drill.max_align_rad / config.drill_align_speed_rad_s,
        Phase::DrillApproaching => drill_out_s(config.drill_approach_speed_mps),
        // The whole stroke at the top feed speed (the rock may cut slower: then the limit, not
        // the motion, ends the phase).
        Phase::Drilling => drill_out_s(config.drill_feed_max_mps),
        // Retract, then give the preload back at the re-brace speed (at most the slack a hole
        // can add: the leg's share of the drill stroke is far less than a full leg stroke).
        Phase::DrillRetracting => {
            drill_out_s(config.drill_retract_speed_mps) + config.preload_restore_max_s
        }
        Phase::Releasing => stroke_m / config.release_speed_mps + swing_s,
        Phase::Aborting => drill_out_s(config.drill_retract_speed_mps),
        _ => return None,
    })
}

/// The time-out in force for `phase`: the configured override, else derived from the motion.
pub fn timeout_s(config: &ControllerConfig, spec: &RobotSpec, phase: Phase) -> Option<f64> {
    let motion = motion_s(config, spec, phase)?;
    let t = &config.timeouts;
    Some(t.configured(phase).unwrap_or(motion * t.factor + t.floor_s))
}

/// Refuse a factor below 1, a negative floor, or an override shorter than its motion.
pub fn validate(config: &ControllerConfig, spec: &RobotSpec) -> Result<(), ConfigError> {
    let t = &config.timeouts;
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
        let (Some(motion), Some(v)) = (motion_s(config, spec, phase), t.configured(phase)) else {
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
