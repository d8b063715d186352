//! [`HandOverConfig`]: how the hand-over eases the holder and what it accepts, with its checks.
//! A leaf: the configuration holds it, the hand-over and the compliance model read it.

use serde::{Deserialize, Serialize};
use stinger_proto::compliance;

use super::config_error::ConfigError;

/// How the hand-over eases the holder and what it accepts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HandOverConfig {
    /// Share of the full grip each easing step lets go of.
    pub step_fraction: f64,
    /// How long each step must hold once the holder reports it.
    pub dwell_s: f64,
    /// No leg may fall below this share of its force when the hand-over began.
    pub min_force_ratio: f64,
    /// The holder must report the grip asked of it within this time.
    pub holder_timeout_s: f64,
    /// The most the body may turn during the hand-over (where an IMU is fitted).
    pub tilt_limit_rad: f64,
    /// A leg force falling faster than the slip rate for longer than this is a sliding tip, not
    /// the load settling after an easing step.
    pub falling_s: f64,
    /// The rock's compliance along a tip's push (m/N), in series with the leg's own.
    pub rock_normal_compliance_m_per_n: f64,
    /// The compliance of a stuck tip along the rock (m/N): the leg's bending and the rock's
    /// shear. The softest the project models by default (the paper's scenario, 2e4 N/m).
    pub rock_tangential_compliance_m_per_n: f64,
    /// A leg may re-extend over the whole hand-over this many times what the compliance model
    /// explains (`compliance`: the load it takes on times the tip's compliance) before it counts
    /// as chasing a tip that is moving.
    pub rebrace_margin: f64,
    /// The most the holder may feel the body move during the hand-over.
    pub max_body_motion_m: f64,
}

impl Default for HandOverConfig {
    fn default() -> Self {
        Self {
            step_fraction: 0.25,
            dwell_s: 0.4,
            min_force_ratio: 0.3,
            holder_timeout_s: 3.0,
            tilt_limit_rad: 0.03,
            falling_s: 0.05,
            rock_normal_compliance_m_per_n: 1.0 / compliance::ROCK_NORMAL_STIFFNESS_N_PER_M,
            rock_tangential_compliance_m_per_n: 1.0
                / compliance::SOFTEST_ROCK_TANGENTIAL_STIFFNESS_N_PER_M,
            rebrace_margin: 1.5,
            max_body_motion_m: 0.003,
        }
    }
}

impl HandOverConfig {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let range = |field: &'static str, v: f64, lo: f64, hi: f64, allowed: &str| {
            if v > lo && v <= hi {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    field,
                    value: v,
                    allowed: allowed.into(),
                })
            }
        };
        range(
            "handover.step_fraction",
            self.step_fraction,
            0.0,
            1.0,
            "> 0 and <= 1",
        )?;
        range(
            "handover.dwell_s",
            self.dwell_s,
            0.0,
            60.0,
            "> 0 and <= 60 s",
        )?;
        range(
            "handover.min_force_ratio",
            self.min_force_ratio,
            0.0,
            1.0,
            "> 0 and <= 1",
        )?;
        range(
            "handover.holder_timeout_s",
            self.holder_timeout_s,
            0.0,
            600.0,
            "> 0 and <= 600 s",
        )?;
        range(
            "handover.tilt_limit_rad",
            self.tilt_limit_rad,
            0.0,
            1.0,
            "> 0 and <= 1 rad",
        )?;
        range(
            "handover.falling_s",
            self.falling_s,
            0.0,
            10.0,
            "> 0 and <= 10 s",
        )?;
        range(
            "handover.rock_normal_compliance_m_per_n",
            self.rock_normal_compliance_m_per_n,
            0.0,
            1.0e-3,
            "> 0 and <= 1e-3 m/N",
        )?;
        range(
            "handover.rock_tangential_compliance_m_per_n",
            self.rock_tangential_compliance_m_per_n,
            0.0,
            1.0e-3,
            "> 0 and <= 1e-3 m/N",
        )?;
        if !(self.rebrace_margin >= 1.1 && self.rebrace_margin <= 10.0) {
            return Err(ConfigError::OutOfRange {
                field: "handover.rebrace_margin",
                value: self.rebrace_margin,
                allowed: ">= 1.1 and <= 10 (a threshold at the model's own figure is no margin)"
                    .into(),
            });
        }
        range(
            "handover.max_body_motion_m",
            self.max_body_motion_m,
            0.0,
            0.1,
            "> 0 and <= 0.1 m",
        )
    }
}
