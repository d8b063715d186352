//! [`ControllerConfig`]: thresholds, speeds and time-outs of the bracing and drilling policy, with
//! validation against the robot's limits. `Default` is the paper scenario's configuration.

use serde::{Deserialize, Serialize};
use stinger_proto::mission::Phase;
use stinger_proto::RobotSpec;

pub use super::config_error::ConfigError;
use super::handover_config::HandOverConfig;
use super::needs::NeedsConfig;
use super::timeouts::Timeouts;

/// The bracing and drilling policy's parameters. SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Default side joint targets for opening, indexed by `Side`.
    pub open_angle_rad: [f64; 2],
    /// Side joint angle the legs fold to on release (kept off the limit switch).
    pub stow_angle_rad: f64,
    /// Targets must stay this far inside the joint limits, so no joint is driven into a switch.
    pub limit_margin_rad: f64,
    /// A joint counts as at its target within this error.
    pub angle_tolerance_rad: f64,
    /// Filtered leg force that counts as contact (initial bracing stops each leg here).
    pub contact_threshold_n: f64,
    /// Fraction above the contact threshold a touched leg may press with: where the force
    /// readings lag, a leg stopped late eases back into this band before the body settles.
    pub contact_band: f64,
    /// Filtered leg force each leg must hold in hard bracing.
    pub hard_threshold_n: f64,
    /// Leg force at which drilling halts (and, outside drilling, a fault).
    pub safety_limit_n: f64,
    /// Time a leg's force must stay above the hard threshold before it is hard-braced.
    pub hard_sustain_s: f64,
    /// Once all legs touch, hold still this long so the body settles on its three contacts
    /// before hard bracing (the forces at the end of initial bracing are then the settled ones).
    pub settle_s: f64,
    /// Leg extension speed in initial bracing.
    pub contact_speed_mps: f64,
    /// Leg extension speed in hard bracing.
    pub hard_speed_mps: f64,
    /// Speed a side leg re-extends at while drilling when its force sags towards the contact
    /// threshold, and the speed legs give back a ratcheted preload at after a hole.
    pub rebrace_speed_mps: f64,
    /// Leg retraction speed on release.
    pub release_speed_mps: f64,
    /// Time constant of the first-order filter on every force.
    pub force_filter_tau_s: f64,
    /// Below this filtered force a braced leg has lost contact.
    pub contact_lost_n: f64,
    /// A braced leg whose filtered force falls faster than this is slipping.
    pub slip_force_rate_n_per_s: f64,
    /// A stopped, braced leg whose length changes by more than this is slipping (creep).
    pub slip_creep_m: f64,
    /// A leg in contact that extends this far without its force rising is sliding along the
    /// rock (a pushing leg on rock gains force within a fraction of a millimetre).
    pub slip_slide_m: f64,
    /// A leg still extending that loses its force may find the rock again within this much
    /// more extension before its contact counts as lost.
    pub reseat_m: f64,
    /// A filtered force that falls from the contact threshold to `contact_lost_n` within this
    /// time has collapsed (rock giving way), even where a slow relaxation is expected.
    pub collapse_window_s: f64,
    /// The force must rise by this much for the slide check to count the extension as pushing.
    pub slip_slide_rise_n: f64,
    /// Bit force that counts as the bit touching rock.
    pub bit_contact_n: f64,
    /// Drill extension speed while approaching the rock.
    pub drill_approach_speed_mps: f64,
    /// Drill retraction speed.
    pub drill_retract_speed_mps: f64,
    /// Gain from bit force error to drill feed speed while drilling.
    pub drill_feed_gain_mps_per_n: f64,
    /// Top feed speed while drilling (about the bit's cutting rate, so thrust builds gently).
    pub drill_feed_max_mps: f64,
    /// Rate at which the thrust target ramps up from bit contact to the requested thrust, slow
    /// enough for the side legs to re-brace as the drill unloads them.
    pub drill_thrust_rate_n_per_s: f64,
    /// Fraction of the safety limit kept free on the most loaded leg while drilling: the thrust
    /// backs off before any leg reaches `safety_limit_n * (1 - drill_leg_margin)`.
    pub drill_leg_margin: f64,
    /// Fraction of the thrust capacity (given, or estimated) kept in reserve.
    pub thrust_capacity_margin: f64,
    /// While drilling a side leg below this force is near losing the rock: the thrust backs
    /// off and the side re-braces.
    pub drill_side_min_n: f64,
    /// Top speed of the drill's alignment joint (the spec gives none), for its time-out.
    pub drill_align_speed_rad_s: f64,
    /// After a hole each leg comes back to its pre-drill force within this fraction.
    pub preload_tolerance: f64,
    /// Longest the preload may take to come back after a hole before the goal ends anyway.
    pub preload_restore_max_s: f64,
    /// Drill extension that counts as home (retracted).
    pub drill_home_m: f64,
    /// A sensor value repeated bit-identically this long while its actuator moves is frozen.
    pub sensor_freeze_s: f64,
    /// The force sensors are noisy (true for the simulator and real load cells), so a reading
    /// repeated bit-identically for `force_freeze_frames` frames is a dead or frozen sensor.
    pub force_noise_expected: bool,
    /// Repeats of a force reading that mean frozen, when noise is expected.
    pub force_freeze_frames: u32,
    /// An undriven side joint whose encoder moves this far jumped (the worm gear holds it).
    pub encoder_jump_rad: f64,
    /// Below this supply voltage the robot faults; 0 disables the check.
    pub min_supply_voltage_v: f64,
    /// Frames older than this (backend time not advancing) mean the link is lost.
    pub link_timeout_s: f64,
    /// Per-phase time-outs (derived from the motions unless overridden).
    pub timeouts: Timeouts,
    /// The hand-over from the deployment robot's grip to the brace.
    pub handover: HandOverConfig,
    /// The consumable levels below which the robot asks a support robot for them.
    pub needs: NeedsConfig,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        let open = 75f64.to_radians();
        Self {
            open_angle_rad: [open, open],
            stow_angle_rad: -85f64.to_radians(),
            limit_margin_rad: 0.05,
            angle_tolerance_rad: 0.02,
            contact_threshold_n: 10.0,
            contact_band: 0.05,
            hard_threshold_n: stinger_proto::compliance::HARD_THRESHOLD_N,
            safety_limit_n: 1000.0,
            hard_sustain_s: 0.5,
            settle_s: 0.5,
            contact_speed_mps: 0.01,
            hard_speed_mps: 0.002,
            rebrace_speed_mps: 0.0005,
            release_speed_mps: 0.03,
            force_filter_tau_s: 0.003,
            contact_lost_n: 4.0,
            slip_force_rate_n_per_s: 3000.0,
            slip_creep_m: 0.01,
            slip_slide_m: 0.004,
            slip_slide_rise_n: 5.0,
            reseat_m: 0.003,
            collapse_window_s: 0.03,
            bit_contact_n: 10.0,
            drill_approach_speed_mps: 0.01,
            drill_retract_speed_mps: 0.02,
            drill_feed_gain_mps_per_n: 2.0e-5,
            drill_feed_max_mps: 0.002,
            drill_thrust_rate_n_per_s: 40.0,
            drill_leg_margin: 0.15,
            thrust_capacity_margin: 0.1,
            drill_side_min_n: 40.0,
            drill_align_speed_rad_s: 0.5,
            preload_tolerance: 0.1,
            preload_restore_max_s: 20.0,
            drill_home_m: 0.002,
            sensor_freeze_s: 0.5,
            force_noise_expected: true,
            force_freeze_frames: 5,
            encoder_jump_rad: 0.1,
            min_supply_voltage_v: 18.0,
            link_timeout_s: 0.1,
            timeouts: Timeouts::default(),
            handover: Default::default(),
            needs: Default::default(),
        }
    }
}

fn check(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    // NaN fails both comparisons, so it is refused too.
    if value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            field,
            value,
            allowed: format!("{lo} ..= {hi}"),
        })
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), ConfigError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            field,
            value,
            allowed: "a finite number > 0".into(),
        })
    }
}

impl ControllerConfig {
    /// Read a configuration from TOML (missing fields take the defaults), then validate it.
    pub fn from_toml_str(text: &str, spec: &RobotSpec) -> Result<Self, ConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        config.validate(spec)?;
        Ok(config)
    }

    /// The allowed range of a side joint target: the joint limits less the margin.
    pub fn side_target_range_rad(&self, spec: &RobotSpec) -> (f64, f64) {
        (
            spec.side_joints.min_angle_rad + self.limit_margin_rad,
            spec.side_joints.max_angle_rad - self.limit_margin_rad,
        )
    }

    /// Check a side joint target (from the configuration or a command).
    pub fn check_side_target(
        &self,
        field: &'static str,
        value: f64,
        spec: &RobotSpec,
    ) -> Result<(), ConfigError> {
        let (lo, hi) = self.side_target_range_rad(spec);
        check(field, value, lo, hi)
    }

    /// Check every field against the others and against the robot's limits.
    pub fn validate(&self, spec: &RobotSpec) -> Result<(), ConfigError> {
        // In the order the fields were always checked, so a config with several bad fields
        // names the same one first.
        self.validate_angles(spec)?;
        self.validate_forces(spec)?;
        self.validate_speeds(spec)?;
        self.validate_drill_and_sensors(spec)?;
        self.validate_rest(spec)
    }

    /// The side joints' margins and targets.
    fn validate_angles(&self, spec: &RobotSpec) -> Result<(), ConfigError> {
        check(
            "limit_margin_rad",
            self.limit_margin_rad,
            0.0,
            (spec.side_joints.max_angle_rad - spec.side_joints.min_angle_rad) / 4.0,
        )?;
        self.check_side_target("open_angle_rad[0]", self.open_angle_rad[0], spec)?;
        self.check_side_target("open_angle_rad[1]", self.open_angle_rad[1], spec)?;
        self.check_side_target("stow_angle_rad", self.stow_angle_rad, spec)?;
        positive("angle_tolerance_rad", self.angle_tolerance_rad)?;
        Ok(())
    }

    /// The contact, hard and safety thresholds and their times.
    fn validate_forces(&self, spec: &RobotSpec) -> Result<(), ConfigError> {
        positive("contact_threshold_n", self.contact_threshold_n)?;
        if !(self.hard_threshold_n > self.contact_threshold_n && self.hard_threshold_n.is_finite())
        {
            return Err(ConfigError::OutOfRange {
                field: "hard_threshold_n",
                value: self.hard_threshold_n,
                allowed: format!("> contact_threshold_n ({})", self.contact_threshold_n),
            });
        }
        if !(self.safety_limit_n > self.hard_threshold_n
            && self.safety_limit_n <= spec.legs.max_force_n)
        {
            return Err(ConfigError::OutOfRange {
                field: "safety_limit_n",
                value: self.safety_limit_n,
                allowed: format!(
                    "> hard_threshold_n ({}) and <= the actuator rating legs.max_force_n ({})",
                    self.hard_threshold_n, spec.legs.max_force_n
                ),
            });
        }
        check(
            "contact_lost_n",
            self.contact_lost_n,
            0.0,
            self.contact_threshold_n,
        )?;
        positive("hard_sustain_s", self.hard_sustain_s)?;
        positive("settle_s", self.settle_s)?;
        Ok(())
    }

    /// Every speed within its actuator's, and the drill's feed gains.
    fn validate_speeds(&self, spec: &RobotSpec) -> Result<(), ConfigError> {
        positive("drill_thrust_rate_n_per_s", self.drill_thrust_rate_n_per_s)?;
        let vmax = spec.legs.max_speed_mps;
        for (field, v) in [
            ("contact_speed_mps", self.contact_speed_mps),
            ("hard_speed_mps", self.hard_speed_mps),
            ("rebrace_speed_mps", self.rebrace_speed_mps),
            ("release_speed_mps", self.release_speed_mps),
        ] {
            positive(field, v)?;
            check(field, v, 0.0, vmax)?;
        }
        let dmax = spec.drill.max_speed_mps;
        for (field, v) in [
            ("drill_approach_speed_mps", self.drill_approach_speed_mps),
            ("drill_retract_speed_mps", self.drill_retract_speed_mps),
            ("drill_feed_max_mps", self.drill_feed_max_mps),
        ] {
            positive(field, v)?;
            check(field, v, 0.0, dmax)?;
        }
        positive("drill_feed_gain_mps_per_n", self.drill_feed_gain_mps_per_n)?;
        Ok(())
    }

    /// The drill's contact and home, the filters and the sensor monitor.
    fn validate_drill_and_sensors(&self, spec: &RobotSpec) -> Result<(), ConfigError> {
        check(
            "bit_contact_n",
            self.bit_contact_n,
            0.0,
            spec.drill.max_thrust_n,
        )?;
        positive("bit_contact_n", self.bit_contact_n)?;
        check("drill_home_m", self.drill_home_m, 0.0, spec.drill.stroke_m)?;
        positive("force_filter_tau_s", self.force_filter_tau_s)?;
        positive("slip_force_rate_n_per_s", self.slip_force_rate_n_per_s)?;
        positive("slip_creep_m", self.slip_creep_m)?;
        positive("sensor_freeze_s", self.sensor_freeze_s)?;
        positive("link_timeout_s", self.link_timeout_s)?;
        positive("encoder_jump_rad", self.encoder_jump_rad)?;
        check(
            "min_supply_voltage_v",
            self.min_supply_voltage_v,
            0.0,
            1000.0,
        )?;
        if self.force_freeze_frames < 3 {
            return Err(ConfigError::OutOfRange {
                field: "force_freeze_frames",
                value: self.force_freeze_frames as f64,
                allowed: ">= 3".into(),
            });
        }
        Ok(())
    }

    /// The hand-over, the needs, slip and collapse, the drilling margins and the time-outs.
    fn validate_rest(&self, spec: &RobotSpec) -> Result<(), ConfigError> {
        self.handover.validate()?;
        self.needs.validate()?;
        positive("slip_slide_m", self.slip_slide_m)?;
        positive("slip_slide_rise_n", self.slip_slide_rise_n)?;
        check("reseat_m", self.reseat_m, 0.0, self.slip_slide_m)?;
        check(
            "collapse_window_s",
            self.collapse_window_s,
            5.0 * self.force_filter_tau_s,
            1.0,
        )?;
        check("drill_leg_margin", self.drill_leg_margin, 0.0, 0.9)?;
        check(
            "thrust_capacity_margin",
            self.thrust_capacity_margin,
            0.0,
            0.9,
        )?;
        if !(self.drill_side_min_n > self.contact_threshold_n
            && self.drill_side_min_n < self.hard_threshold_n)
        {
            return Err(ConfigError::OutOfRange {
                field: "drill_side_min_n",
                value: self.drill_side_min_n,
                allowed: format!(
                    "> contact_threshold_n ({}) and < hard_threshold_n ({})",
                    self.contact_threshold_n, self.hard_threshold_n
                ),
            });
        }
        positive("drill_align_speed_rad_s", self.drill_align_speed_rad_s)?;
        check("preload_tolerance", self.preload_tolerance, 0.01, 0.5)?;
        check("contact_band", self.contact_band, 0.01, 0.5)?;
        positive("preload_restore_max_s", self.preload_restore_max_s)?;
        self.timeouts.validate(|phase| self.motion_s(spec, phase))?;
        Ok(())
    }

    /// The longest time `phase`'s motion can take at these speeds on `spec`'s robot: the full
    /// stroke or angle range at the commanded speed. `None` for phases that do not time out.
    pub fn motion_s(&self, spec: &RobotSpec, phase: Phase) -> Option<f64> {
        let stroke_m = spec.legs.max_length_m - spec.legs.min_length_m;
        let swing_s = (spec.side_joints.max_angle_rad - spec.side_joints.min_angle_rad)
            / spec.side_joints.max_speed_rad_s;
        let drill_out_s = |speed_mps: f64| spec.drill.stroke_m / speed_mps;
        Some(match phase {
            Phase::Opening => swing_s,
            // Every leg may need its whole stroke; the dwell is held once all touch.
            Phase::InitialBracing => stroke_m / self.contact_speed_mps + self.settle_s,
            Phase::HardBracing => stroke_m / self.hard_speed_mps + self.hard_sustain_s,
            Phase::DrillAligning => 2.0 * spec.drill.max_align_rad / self.drill_align_speed_rad_s,
            Phase::DrillApproaching => drill_out_s(self.drill_approach_speed_mps),
            // The whole stroke at the top feed speed (the rock may cut slower: then the limit,
            // not the motion, ends the phase).
            Phase::Drilling => drill_out_s(self.drill_feed_max_mps),
            // Retract, then give the preload back at the re-brace speed (at most the slack a
            // hole can add: the leg's share of the drill stroke is far less than a full leg
            // stroke).
            Phase::DrillRetracting => {
                drill_out_s(self.drill_retract_speed_mps) + self.preload_restore_max_s
            }
            Phase::Releasing => stroke_m / self.release_speed_mps + swing_s,
            Phase::Aborting => drill_out_s(self.drill_retract_speed_mps),
            _ => return None,
        })
    }

    /// The time-out in force for `phase`: the configured override, else derived from the
    /// motion.
    pub fn timeout_s(&self, spec: &RobotSpec, phase: Phase) -> Option<f64> {
        let motion = self.motion_s(spec, phase)?;
        Some(self.timeouts.limit_s(phase, motion))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_are_valid() {
        ControllerConfig::default()
            .validate(&RobotSpec::default())
            .unwrap();
    }

    #[test]
    fn threshold_order_is_enforced_with_field_and_range() {
        let spec = RobotSpec::default();
        let mut c = ControllerConfig {
            hard_threshold_n: 5.0,
            ..Default::default()
        };
        let e = c.validate(&spec).unwrap_err().to_string();
        assert!(e.contains("hard_threshold_n") && e.contains("10"), "{e}");
        c.hard_threshold_n = 140.0;
        c.safety_limit_n = 1200.0;
        let e = c.validate(&spec).unwrap_err().to_string();
        assert!(e.contains("safety_limit_n") && e.contains("1000"), "{e}");
        c.safety_limit_n = 100.0;
        assert!(c.validate(&spec).is_err());
    }

    #[test]
    fn speeds_durations_and_angles_are_checked() {
        let spec = RobotSpec::default();
        let bad = [
            ControllerConfig {
                contact_speed_mps: 0.0,
                ..Default::default()
            },
            ControllerConfig {
                hard_speed_mps: 1.0,
                ..Default::default()
            },
            ControllerConfig {
                hard_sustain_s: -1.0,
                ..Default::default()
            },
            ControllerConfig {
                open_angle_rad: [f64::NAN, 0.0],
                ..Default::default()
            },
            ControllerConfig {
                open_angle_rad: [0.0, std::f64::consts::FRAC_PI_2],
                ..Default::default()
            },
            ControllerConfig {
                timeouts: Timeouts {
                    drilling_s: Some(0.0),
                    ..Default::default()
                },
                ..Default::default()
            },
        ];
        for c in bad {
            assert!(c.validate(&spec).is_err(), "{c:?}");
        }
    }

    #[test]
    fn toml_reads_partial_configs_and_refuses_unknown_fields() {
        let spec = RobotSpec::default();
        let c = ControllerConfig::from_toml_str("hard_threshold_n = 150.0\n", &spec).unwrap();
        assert_eq!(c.hard_threshold_n, 150.0);
        assert!(ControllerConfig::from_toml_str("hard_treshold_n = 1.0\n", &spec).is_err());
        let e = ControllerConfig::from_toml_str("contact_threshold_n = 500.0\n", &spec)
            .unwrap_err()
            .to_string();
        assert!(e.contains("hard_threshold_n"), "{e}");
    }
}
