//! [`Scenario`]: everything a run needs (tunnel, robot, placement, rock, sensors, gravity,
//! holder, seed, faults), read from TOML. Tunnel files are read only by [`crate::load`].

use serde::{Deserialize, Serialize};
use stinger_proto::{BodyPose, RobotSpec};

use crate::error::{check_range, ScenarioError};
use crate::fault::ScheduledFault;
use crate::placement::{PlacementFile, PlacementMode, ReachRegion};
use crate::tunnel::Tunnel;
pub use crate::tunnel_source::TunnelSource;

/// Rock properties (contact and drilling).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RockSpec {
    /// Contact stiffness of the rock surface (in series with the leg's own stiffness).
    pub stiffness_n_per_m: f64,
    /// Hunt-Crossley damping along the wall normal: the damping coefficient is this times the
    /// spring force (so a tip that just touches feels none, a hard-pressed one a lot).
    pub damping_s_per_m: f64,
    /// Cap of the normal damping coefficient (keeps the explicit step stable at 1 kHz).
    pub max_damping_n_s_per_m: f64,
    /// Stiffness of a stuck tip along the wall: the leg's bending compliance (a cantilevered
    /// actuator is far softer sideways than axially) in series with the rock's shear.
    pub tangential_stiffness_n_per_m: f64,
    /// Damping of the friction (stick) spring along the wall.
    pub friction_damping_n_s_per_m: f64,
    /// Coulomb friction coefficient between a tip and the rock.
    pub friction_mu: f64,
    /// Bit thrust below which the rotating bit does not cut.
    pub drill_threshold_n: f64,
    /// Advance rate per newton of thrust above the threshold.
    pub drill_rate_mps_per_n: f64,
    /// Highest advance rate.
    pub drill_max_rate_mps: f64,
    /// Bit wear (0..1) per metre drilled.
    pub bit_wear_per_m: f64,
}

impl Default for RockSpec {
    fn default() -> Self {
        Self {
            stiffness_n_per_m: stinger_proto::compliance::ROCK_NORMAL_STIFFNESS_N_PER_M,
            damping_s_per_m: 10.0,
            max_damping_n_s_per_m: 4000.0,
            tangential_stiffness_n_per_m:
                stinger_proto::compliance::ROCK_TANGENTIAL_STIFFNESS_N_PER_M,
            friction_damping_n_s_per_m: 600.0,
            friction_mu: 0.6,
            drill_threshold_n: 100.0,
            drill_rate_mps_per_n: 2.0e-6,
            drill_max_rate_mps: 1.0e-3,
            bit_wear_per_m: 0.5,
        }
    }
}

/// Sensor imperfections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorSpec {
    /// Standard deviation of the force sensors' Gaussian noise.
    pub force_noise_n: f64,
    /// Constant offset of each force sensor: central, left, right, bit.
    pub force_bias_n: [f64; 4],
    /// Encoder resolution (the reading is quantised to this step).
    pub encoder_resolution_rad: f64,
    /// Half-width of the encoder's uniform noise.
    pub encoder_noise_rad: f64,
    /// Resolution of the leg and drill extension sensors.
    pub length_resolution_m: f64,
    /// Standard deviation of the voltage reading's noise.
    pub voltage_noise_v: f64,
    /// Fit an IMU on the body (beyond the paper's hardware): the frame then carries its attitude.
    pub imu: bool,
    /// Half-width of the IMU attitude's uniform noise.
    pub imu_noise_rad: f64,
}

impl Default for SensorSpec {
    fn default() -> Self {
        Self {
            force_noise_n: 0.2,
            force_bias_n: [0.0; 4],
            encoder_resolution_rad: std::f64::consts::TAU / 1024.0,
            encoder_noise_rad: 0.008,
            length_resolution_m: 1.0e-4,
            voltage_noise_v: 0.02,
            imu: false,
            imu_noise_rad: 0.002,
        }
    }
}

/// The deployment robot's grip on the body: a spring-damper to the placement pose whose force
/// and torque are capped (beyond the cap the grip gives way and re-anchors, like friction).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HolderSpec {
    /// Holding the body at the start.
    pub engaged: bool,
    /// Let go at this simulated time, if given.
    pub release_at_s: Option<f64>,
    /// Translational stiffness.
    pub stiffness_n_per_m: f64,
    /// Translational damping.
    pub damping_n_s_per_m: f64,
    /// Rotational stiffness.
    pub stiffness_nm_per_rad: f64,
    /// Rotational damping.
    pub damping_nm_s_per_rad: f64,
    /// Largest force the grip carries before it gives way.
    pub max_force_n: f64,
    /// Largest torque the grip carries before it gives way.
    pub max_torque_nm: f64,
}

impl Default for HolderSpec {
    fn default() -> Self {
        Self {
            engaged: true,
            release_at_s: None,
            stiffness_n_per_m: stinger_proto::compliance::HOLDER_STIFFNESS_N_PER_M,
            damping_n_s_per_m: 3000.0,
            stiffness_nm_per_rad: stinger_proto::compliance::HOLDER_STIFFNESS_NM_PER_RAD,
            damping_nm_s_per_rad: 200.0,
            max_force_n: 2000.0,
            max_torque_nm: 500.0,
        }
    }
}

/// Battery, electrical and consumable figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PowerSpec {
    /// Battery energy when full.
    pub battery_energy_j: f64,
    /// Supply voltage of a full battery at no load.
    pub nominal_voltage_v: f64,
    /// Battery internal resistance (voltage sag under load).
    pub internal_resistance_ohm: f64,
    /// Electronics' constant draw.
    pub idle_power_w: f64,
    /// Draw of the spinning bit's motor, unloaded.
    pub spin_power_w: f64,
    /// Efficiency of the electric drives (mechanical out / electrical in).
    pub drive_efficiency: f64,
    /// Drilling fluid in the tank at the start.
    pub drilling_fluid_l: f64,
    /// Fluid flow while the bit spins.
    pub fluid_rate_l_per_s: f64,
}

impl Default for PowerSpec {
    fn default() -> Self {
        Self {
            battery_energy_j: 24.0 * 20.0 * 3600.0,
            nominal_voltage_v: 24.0,
            internal_resistance_ohm: 0.05,
            idle_power_w: 5.0,
            spin_power_w: 150.0,
            drive_efficiency: 0.5,
            drilling_fluid_l: 5.0,
            fluid_rate_l_per_s: 0.002,
        }
    }
}

/// The joints' state when the deployment robot places the body (default: stowed).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialJoints {
    /// Actuator lengths, by `Leg`; `None` = all at the minimum.
    pub leg_length_m: Option<[f64; 3]>,
    /// Side joint angles, by `Side`; `None` = both at the lower limit (folded).
    pub side_angle_rad: Option<[f64; 2]>,
}

fn default_gravity() -> [f64; 2] {
    [0.0, -9.81]
}

/// The TOML layout of a scenario file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ScenarioFile {
    name: String,
    #[serde(default)]
    seed: u64,
    #[serde(default = "default_gravity")]
    gravity_mps2: [f64; 2],
    tunnel: TunnelSource,
    #[serde(default)]
    robot: RobotSpec,
    placement: PlacementFile,
    #[serde(default)]
    initial: InitialJoints,
    #[serde(default)]
    rock: RockSpec,
    #[serde(default)]
    sensors: SensorSpec,
    #[serde(default)]
    holder: HolderSpec,
    #[serde(default)]
    power: PowerSpec,
    #[serde(default)]
    faults: Vec<ScheduledFault>,
}

/// Everything one simulated run needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Scenario name.
    pub name: String,
    /// How the tunnel was described.
    pub tunnel_source: TunnelSource,
    /// The tunnel wall.
    pub tunnel: Tunnel,
    /// The robot.
    pub robot: RobotSpec,
    /// Where the deployment robot places the body (in plan mode: provisional until resolved).
    pub placement: BodyPose,
    /// Who chooses the placement: the file, or the bracing planner.
    pub placement_mode: PlacementMode,
    /// Where the deployment robot can hold the body, for the planner (`None`: its default).
    pub reach: Option<ReachRegion>,
    /// Joint state at placement.
    pub initial: InitialJoints,
    /// Rock properties.
    pub rock: RockSpec,
    /// Sensor noise and bias.
    pub sensors: SensorSpec,
    /// Gravity in the cross-section's plane; `[0, 0]` when it acts along the tunnel.
    pub gravity_mps2: [f64; 2],
    /// The deployment robot's grip.
    pub holder: HolderSpec,
    /// Battery and consumables.
    pub power: PowerSpec,
    /// Seed of every random draw of the run (sensor noise).
    pub seed: u64,
    /// Faults scheduled by time or event.
    pub faults: Vec<ScheduledFault>,
}

impl Scenario {
    /// Reads a scenario from TOML text. A tunnel `file` needs [`crate::load::load_scenario`].
    pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioError> {
        Self::from_toml_with(text, &|f| Err(ScenarioError::NeedsFile(f.to_string())))
    }

    pub(crate) fn from_toml_with(
        text: &str,
        read: &dyn Fn(&str) -> Result<String, ScenarioError>,
    ) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile =
            toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        let tunnel = file.tunnel.build(read)?;
        let placement = file.placement.pose(&tunnel)?;
        let s = Scenario {
            name: file.name,
            tunnel_source: file.tunnel,
            tunnel,
            robot: file.robot,
            placement,
            placement_mode: file.placement.mode,
            reach: file.placement.reach,
            initial: file.initial,
            rock: file.rock,
            sensors: file.sensors,
            gravity_mps2: file.gravity_mps2,
            holder: file.holder,
            power: file.power,
            seed: file.seed,
            faults: file.faults,
        };
        s.validate()?;
        Ok(s)
    }

    /// Writes the scenario as TOML (the format `from_toml_str` reads).
    pub fn to_toml_string(&self) -> Result<String, ScenarioError> {
        let file = ScenarioFile {
            name: self.name.clone(),
            seed: self.seed,
            gravity_mps2: self.gravity_mps2,
            tunnel: self.tunnel_source.clone(),
            robot: self.robot.clone(),
            placement: PlacementFile::of(&self.placement, self.placement_mode, self.reach),
            initial: self.initial.clone(),
            rock: self.rock.clone(),
            sensors: self.sensors.clone(),
            holder: self.holder.clone(),
            power: self.power.clone(),
            faults: self.faults.clone(),
        };
        toml::to_string_pretty(&file).map_err(|e| ScenarioError::Parse(e.to_string()))
    }

    /// The same scenario with another random seed.
    pub fn with_seed(mut self, seed: u64) -> Scenario {
        self.seed = seed;
        self
    }

    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.robot.validate()?;
        self.check_placement()?;
        self.check_rock()?;
        self.check_sensors()?;
        for (i, g) in self.gravity_mps2.iter().enumerate() {
            check_range(&format!("gravity_mps2[{i}]"), *g, -100.0, 100.0)?;
        }
        self.check_holder()?;
        self.check_power()?;
        for (i, f) in self.faults.iter().enumerate() {
            crate::fault::check_scheduled(i, f)?;
        }
        Ok(())
    }

    /// The pose (inside the tunnel in fixed mode), the arm's reach, the initial joints.
    fn check_placement(&self) -> Result<(), ScenarioError> {
        let p = &self.placement;
        check_range("placement.x_m", p.x_m, -1.0e3, 1.0e3)?;
        check_range("placement.y_m", p.y_m, -1.0e3, 1.0e3)?;
        check_range(
            "placement.yaw_rad",
            p.yaw_rad,
            -std::f64::consts::PI,
            std::f64::consts::PI,
        )?;
        if let Some(r) = &self.reach {
            r.validate()?;
        }
        // In plan mode the pose is provisional: the plan's pose is checked when it is set.
        if self.placement_mode == PlacementMode::Fixed && !self.tunnel.contains(p.position()) {
            return Err(ScenarioError::OutOfRange {
                field: "placement".into(),
                value: p.y_m,
                allowed: format!("a point inside tunnel {}", self.tunnel.name()),
            });
        }
        let (lmin, lmax) = self.robot.leg_length_range();
        if let Some(l) = self.initial.leg_length_m {
            for (i, v) in l.iter().enumerate() {
                check_range(&format!("initial.leg_length_m[{i}]"), *v, lmin, lmax)?;
            }
        }
        if let Some(a) = self.initial.side_angle_rad {
            let j = &self.robot.side_joints;
            for (i, v) in a.iter().enumerate() {
                check_range(
                    &format!("initial.side_angle_rad[{i}]"),
                    *v,
                    j.min_angle_rad,
                    j.max_angle_rad,
                )?;
            }
        }
        Ok(())
    }

    /// The rock's contact and cutting figures.
    fn check_rock(&self) -> Result<(), ScenarioError> {
        let r = &self.rock;
        check_range("rock.stiffness_n_per_m", r.stiffness_n_per_m, 1.0e3, 1.0e8)?;
        check_range("rock.damping_s_per_m", r.damping_s_per_m, 0.0, 100.0)?;
        check_range(
            "rock.max_damping_n_s_per_m",
            r.max_damping_n_s_per_m,
            0.0,
            1.0e4,
        )?;
        check_range(
            "rock.tangential_stiffness_n_per_m",
            r.tangential_stiffness_n_per_m,
            1.0e2,
            1.0e8,
        )?;
        check_range(
            "rock.friction_damping_n_s_per_m",
            r.friction_damping_n_s_per_m,
            0.0,
            1.0e4,
        )?;
        check_range("rock.friction_mu", r.friction_mu, 0.0, 3.0)?;
        check_range("rock.drill_threshold_n", r.drill_threshold_n, 0.0, 1.0e5)?;
        check_range(
            "rock.drill_rate_mps_per_n",
            r.drill_rate_mps_per_n,
            0.0,
            1.0,
        )?;
        check_range("rock.drill_max_rate_mps", r.drill_max_rate_mps, 0.0, 1.0)?;
        check_range("rock.bit_wear_per_m", r.bit_wear_per_m, 0.0, 1.0e3)?;
        Ok(())
    }

    /// The sensors' noise, bias and resolution.
    fn check_sensors(&self) -> Result<(), ScenarioError> {
        let s = &self.sensors;
        check_range("sensors.force_noise_n", s.force_noise_n, 0.0, 1.0e3)?;
        for (i, b) in s.force_bias_n.iter().enumerate() {
            check_range(&format!("sensors.force_bias_n[{i}]"), *b, -1.0e3, 1.0e3)?;
        }
        check_range(
            "sensors.encoder_resolution_rad",
            s.encoder_resolution_rad,
            0.0,
            0.5,
        )?;
        check_range("sensors.encoder_noise_rad", s.encoder_noise_rad, 0.0, 0.5)?;
        check_range(
            "sensors.length_resolution_m",
            s.length_resolution_m,
            0.0,
            0.1,
        )?;
        check_range("sensors.voltage_noise_v", s.voltage_noise_v, 0.0, 10.0)?;
        check_range("sensors.imu_noise_rad", s.imu_noise_rad, 0.0, 0.5)?;
        Ok(())
    }

    /// The deployment robot's grip.
    fn check_holder(&self) -> Result<(), ScenarioError> {
        let h = &self.holder;
        if let Some(t) = h.release_at_s {
            check_range("holder.release_at_s", t, 0.0, 1.0e6)?;
        }
        check_range("holder.stiffness_n_per_m", h.stiffness_n_per_m, 0.0, 1.0e6)?;
        check_range("holder.damping_n_s_per_m", h.damping_n_s_per_m, 0.0, 1.0e5)?;
        check_range(
            "holder.stiffness_nm_per_rad",
            h.stiffness_nm_per_rad,
            0.0,
            1.0e5,
        )?;
        check_range(
            "holder.damping_nm_s_per_rad",
            h.damping_nm_s_per_rad,
            0.0,
            1.0e4,
        )?;
        check_range("holder.max_force_n", h.max_force_n, 0.0, 1.0e5)?;
        check_range("holder.max_torque_nm", h.max_torque_nm, 0.0, 1.0e5)?;
        Ok(())
    }

    /// The battery, the drives and the drilling fluid.
    fn check_power(&self) -> Result<(), ScenarioError> {
        let w = &self.power;
        check_range("power.battery_energy_j", w.battery_energy_j, 0.0, 1.0e9)?;
        check_range("power.nominal_voltage_v", w.nominal_voltage_v, 1.0, 100.0)?;
        check_range(
            "power.internal_resistance_ohm",
            w.internal_resistance_ohm,
            0.0,
            10.0,
        )?;
        check_range("power.idle_power_w", w.idle_power_w, 0.0, 1.0e4)?;
        check_range("power.spin_power_w", w.spin_power_w, 0.0, 1.0e5)?;
        check_range("power.drive_efficiency", w.drive_efficiency, 0.01, 1.0)?;
        check_range("power.drilling_fluid_l", w.drilling_fluid_l, 0.0, 1.0e4)?;
        check_range("power.fluid_rate_l_per_s", w.fluid_rate_l_per_s, 0.0, 10.0)?;
        Ok(())
    }
}

impl Scenario {
    /// The scenario placed at `pose` (the plan's), now fixed: checked like a written pose (inside
    /// the tunnel, in range). Refused: the error, and nothing is placed.
    pub fn placed_at(&self, pose: BodyPose) -> Result<Scenario, ScenarioError> {
        let mut s = self.clone();
        s.placement = pose;
        s.placement_mode = PlacementMode::Fixed;
        s.validate()?;
        Ok(s)
    }
}
