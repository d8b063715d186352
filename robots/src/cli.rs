//! The command lines of `deployment-robot` and `support-robot`: the flags they share with
//! `stinger-agent` (id, namespace, time scale, status rate, event history, the Zenoh flags),
//! the mine, and each robot's own timings.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser};
use stinger_client::{Fleet, ZenohFlags};
use stinger_fleet::deployer::{Deployer, DeployerConfig};
use stinger_fleet::drive::DriveSpec;
use stinger_fleet::mine::{koutzi_sample, Mine};
use stinger_fleet::support::{Stock, Support, SupportConfig};
use stinger_plan::DeployerArm;
use stinger_proto::fleet::{Role as FleetRole, RoleKeys};

use crate::deployer::{DeployerModel, DeployerRole};
use crate::support::{watch_needs, SupportModel, SupportRole};
use stinger_node::shell::{RoleRobot, ShellParams};

/// The flags both fleet robots take.
#[derive(Args, Debug, Clone)]
pub struct CommonArgs {
    /// The fleet namespace.
    #[arg(long, default_value = stinger_proto::keys::DEFAULT_NAMESPACE)]
    pub namespace: String,
    /// The mine file (TOML, docs/fleet.md "The mine file"); default: the shipped Koutzi sample
    /// mine (fleet/mines/koutzi-sample.toml).
    #[arg(long)]
    pub mine: Option<PathBuf>,
    /// Where the robot starts and charges, metres along the tunnel (default: the mine's depot).
    #[arg(long)]
    pub depot_station_m: Option<f64>,
    /// Run this many times faster than real time.
    #[arg(long, default_value_t = 1.0)]
    pub time_scale: f64,
    /// Status publication rate, per second.
    #[arg(long, default_value_t = 10.0)]
    pub status_hz: f64,
    /// Events kept for late joiners.
    #[arg(long, default_value_t = 1000)]
    pub event_history: usize,
    /// Top speed along the tunnel, m/s.
    #[arg(long, default_value_t = DriveSpec::default().max_speed_mps)]
    pub max_speed_mps: f64,
    /// Acceleration and braking, m/s^2 (0: the speed changes at once).
    #[arg(long, default_value_t = DriveSpec::default().accel_mps2)]
    pub accel_mps2: f64,
    /// Battery capacity, Wh.
    #[arg(long, default_value_t = DriveSpec::default().battery_wh)]
    pub battery_wh: f64,
    /// Hold the lane zones of the mine's drift before driving through them, as liveliness
    /// tokens on the fleet's network (docs/fleet.md, "Zone leases"); off: it drives as if it
    /// were alone in the drift.
    #[arg(long)]
    pub reserve_zones: bool,
    /// With `--reserve-zones`: how long a drive waits for a zone another robot holds before it
    /// fails saying who holds it, seconds of model time.
    #[arg(long, default_value_t = 600.0)]
    pub zone_claim_wait_s: f64,
    /// How to join the Zenoh network.
    #[command(flatten)]
    pub zenoh: ZenohFlags,
}

impl CommonArgs {
    /// The zone claims' longest wait, model seconds, when the robot reserves zones.
    fn zone_claim_wait(&self) -> anyhow::Result<Option<f64>> {
        if let Err(allowed) = stinger_proto::range::within(self.zone_claim_wait_s, 0.0, 86_400.0) {
            anyhow::bail!(
                "--zone-claim-wait-s {} is out of range; allowed {allowed}",
                self.zone_claim_wait_s
            );
        }
        Ok(self.reserve_zones.then_some(self.zone_claim_wait_s))
    }

    fn mine(&self) -> anyhow::Result<Mine> {
        let mut mine = match &self.mine {
            Some(path) => Mine::load(path)?,
            None => koutzi_sample()?,
        };
        if let Some(d) = self.depot_station_m {
            if !(d.is_finite() && (0.0..=mine.length_m).contains(&d)) {
                anyhow::bail!(
                    "--depot-station-m {d} is out of range; allowed [0, {}] (the mine's length)",
                    mine.length_m
                );
            }
            mine.depot_station_m = d;
        }
        Ok(mine)
    }

    fn drive(&self) -> anyhow::Result<DriveSpec> {
        let d = DriveSpec {
            max_speed_mps: self.max_speed_mps,
            accel_mps2: self.accel_mps2,
            battery_wh: self.battery_wh,
            ..DriveSpec::default()
        };
        d.validate().map_err(|e| anyhow::anyhow!("drive: {e}"))?;
        Ok(d)
    }

    fn params(&self, role: FleetRole, id: &str) -> anyhow::Result<ShellParams> {
        for (flag, v, lo, hi) in [
            ("--time-scale", self.time_scale, 0.01, 10_000.0),
            ("--status-hz", self.status_hz, 0.1, 1000.0),
        ] {
            if let Err(allowed) = stinger_proto::range::within(v, lo, hi) {
                anyhow::bail!("{flag} {v} is out of range; allowed {allowed}");
            }
        }
        if self.event_history == 0 {
            anyhow::bail!("--event-history 0 is out of range; allowed 1 or more");
        }
        Ok(ShellParams {
            keys: RoleKeys::new(&self.namespace, role, id)?,
            time_scale: self.time_scale,
            status_hz: self.status_hz,
            event_history: self.event_history,
            leases: self.reserve_zones,
        })
    }

    /// The robot's session, opened as the agent's is (loopback by default, the exposure
    /// warnings: `stinger_node::program::open_robot_session`).
    async fn fleet(&self, who: &str) -> anyhow::Result<Fleet> {
        let session = stinger_node::program::open_robot_session(&self.zenoh.options(), who).await?;
        Ok(Fleet::from_session(session, &self.namespace)?)
    }
}

/// The deployment robot: drives a Stinger along the tunnel, places it at drill sites with the
/// bracing planner, holds it through the hand-over and lifts it again (docs/fleet.md).
#[derive(Parser, Debug, Clone)]
#[command(name = "deployment-robot", version, about)]
pub struct DeployerArgs {
    /// The robot's id.
    #[arg(long, default_value = "d1")]
    pub id: String,
    /// Closing the gripper on a Stinger, seconds.
    #[arg(long, default_value_t = DeployerConfig::default().grip_s)]
    pub grip_s: f64,
    /// Lifting a Stinger onto the robot, seconds.
    #[arg(long, default_value_t = DeployerConfig::default().lift_s)]
    pub lift_s: f64,
    /// Setting a Stinger down at a site, seconds.
    #[arg(long, default_value_t = DeployerConfig::default().set_down_s)]
    pub set_down_s: f64,
    /// Its arm, which every placement is planned with.
    #[command(flatten)]
    pub arm: ArmArgs,
    /// Flags every fleet robot takes.
    #[command(flatten)]
    pub common: CommonArgs,
}

/// The deployment robot's arm (`stinger_plan::DeployerArm`; docs/bracing.md "The deployer's
/// reach" argues the defaults).
#[derive(Args, Debug, Clone)]
pub struct ArmArgs {
    /// Height of the arm's shoulder above the floor, metres.
    #[arg(long, default_value_t = DeployerArm::default().base_height_m)]
    pub arm_base_height_m: f64,
    /// Where across the drift its shoulder can stand, from the middle: MIN,MAX metres.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true,
          default_values_t = DeployerArm::default().base_x_m)]
    pub arm_base_x_m: Vec<f64>,
    /// Distance along the tunnel from its shoulder to the section's plane, metres.
    #[arg(long, default_value_t = DeployerArm::default().standoff_m)]
    pub arm_standoff_m: f64,
    /// Reach from its shoulder to the held body point, metres.
    #[arg(long, default_value_t = DeployerArm::default().reach_m)]
    pub arm_reach_m: f64,
    /// Rated payload, kilograms.
    #[arg(long, default_value_t = DeployerArm::default().payload_kg)]
    pub arm_payload_kg: f64,
    /// Mass of its gripper, kilograms.
    #[arg(long, default_value_t = DeployerArm::default().gripper_kg)]
    pub arm_gripper_kg: f64,
    /// Yaw of the body its wrist can hold: MIN,MAX radians.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true,
          default_values_t = DeployerArm::default().wrist_yaw_rad)]
    pub arm_wrist_yaw_rad: Vec<f64>,
}

impl ArmArgs {
    /// The arm, validated: a refusal names the flag and the allowed range.
    pub fn arm(&self) -> anyhow::Result<DeployerArm> {
        let pair = |flag: &str, v: &[f64]| -> anyhow::Result<[f64; 2]> {
            match v {
                [a, b] => Ok([*a, *b]),
                _ => anyhow::bail!("{flag} takes two numbers MIN,MAX; got {} values", v.len()),
            }
        };
        let arm = DeployerArm {
            base_height_m: self.arm_base_height_m,
            base_x_m: pair("--arm-base-x-m", &self.arm_base_x_m)?,
            standoff_m: self.arm_standoff_m,
            reach_m: self.arm_reach_m,
            payload_kg: self.arm_payload_kg,
            gripper_kg: self.arm_gripper_kg,
            wrist_yaw_rad: pair("--arm-wrist-yaw-rad", &self.arm_wrist_yaw_rad)?,
        };
        arm.validate().map_err(|e| match &e {
            stinger_plan::PlanError::OutOfRange { field, .. } => {
                let flag = field
                    .split('[')
                    .next()
                    .unwrap_or(field)
                    .replace(['.', '_'], "-");
                anyhow::anyhow!("--{flag}: {e}")
            }
            _ => anyhow::anyhow!("{e}"),
        })?;
        Ok(arm)
    }
}

/// The support robot: serves the needs Stingers raise in their status (battery, drilling
/// fluid, bits) in order of arrival, and `serve` requests (docs/fleet.md).
#[derive(Parser, Debug, Clone)]
#[command(name = "support-robot", version, about)]
pub struct SupportArgs {
    /// The robot's id.
    #[arg(long, default_value = "r1")]
    pub id: String,
    /// Units of each supply (batteries, fluid refills, bits) it carries when full.
    #[arg(long, default_value_t = Stock::default().battery)]
    pub stock: u32,
    /// Swapping or refilling one supply, seconds.
    #[arg(long, default_value_t = SupportConfig::default().swap_s)]
    pub swap_s: f64,
    /// Wait before announcing again to a busy Stinger, seconds.
    #[arg(long, default_value_t = SupportConfig::default().retry_s)]
    pub retry_s: f64,
    /// Serve only `serve` requests, not the needs in Stingers' status.
    #[arg(long)]
    pub no_auto_serve: bool,
    /// Flags every fleet robot takes.
    #[command(flatten)]
    pub common: CommonArgs,
}

fn seconds(flag: &str, v: f64) -> anyhow::Result<f64> {
    if v.is_finite() && (0.0..=3600.0).contains(&v) {
        Ok(v)
    } else {
        anyhow::bail!("{flag} {v} is out of range; allowed [0, 3600]")
    }
}

impl DeployerArgs {
    /// The model's configuration, validated.
    pub fn config(&self) -> anyhow::Result<DeployerConfig> {
        Ok(DeployerConfig {
            drive: self.common.drive()?,
            grip_s: seconds("--grip-s", self.grip_s)?,
            lift_s: seconds("--lift-s", self.lift_s)?,
            set_down_s: seconds("--set-down-s", self.set_down_s)?,
            arm: self.arm.arm()?,
            ..DeployerConfig::default()
        })
    }
}

impl SupportArgs {
    /// The model's configuration, validated.
    pub fn config(&self) -> anyhow::Result<SupportConfig> {
        Ok(SupportConfig {
            drive: self.common.drive()?,
            stock: Stock {
                battery: self.stock,
                fluid: self.stock,
                bit: self.stock,
            },
            swap_s: seconds("--swap-s", self.swap_s)?,
            retry_s: seconds("--retry-s", self.retry_s)?,
            auto_serve: !self.no_auto_serve,
            ..SupportConfig::default()
        })
    }
}

/// Starts a deployment robot (the library entry point tests use to run one in-process).
pub async fn serve_deployer(args: &DeployerArgs) -> anyhow::Result<RoleRobot<DeployerModel>> {
    let params = args.common.params(FleetRole::Deployer, &args.id)?;
    let mut deployer = Deployer::new(&args.id, args.config()?, args.common.mine()?);
    if let Some(wait_s) = args.common.zone_claim_wait()? {
        deployer = deployer.reserving_zones(wait_s);
    }
    let model = DeployerModel(deployer);
    let fleet = args.common.fleet(&format!("deployer {}", args.id)).await?;
    let session = fleet.session().clone();
    Ok(RoleRobot::start(session, params, model, DeployerRole::new(fleet), |s| s.seq).await?)
}

/// A running support robot and its watch on the Stingers' status.
pub struct RunningSupport {
    /// The robot.
    pub robot: RoleRobot<SupportModel>,
    _watch: zenoh::pubsub::Subscriber<()>,
}

impl RunningSupport {
    /// Stops watching, then stops the robot.
    pub async fn shutdown(self, reason: &str) -> anyhow::Result<()> {
        drop(self._watch);
        self.robot.shutdown(reason).await?;
        Ok(())
    }
}

/// Starts a support robot.
pub async fn serve_support(args: &SupportArgs) -> anyhow::Result<RunningSupport> {
    let params = args.common.params(FleetRole::Support, &args.id)?;
    let mut support = Support::new(&args.id, args.config()?, args.common.mine()?);
    if let Some(wait_s) = args.common.zone_claim_wait()? {
        support = support.reserving_zones(wait_s);
    }
    let model = SupportModel(support);
    let fleet = args.common.fleet(&format!("support {}", args.id)).await?;
    let session = fleet.session().clone();
    let robot = RoleRobot::start(
        session,
        params,
        model,
        SupportRole::new(fleet.clone()),
        |s| s.seq,
    )
    .await?;
    let watch = watch_needs(&fleet, robot.sender()).await?;
    Ok(RunningSupport {
        robot,
        _watch: watch,
    })
}

/// `deployment-robot`: parse, run until a signal, shut down; exit 0 on a clean stop.
pub fn deployment_main() -> ExitCode {
    stinger_node::program::run_program(|| async {
        let args = DeployerArgs::parse();
        let robot = serve_deployer(&args).await?;
        let arm = args.arm.arm()?;
        eprintln!(
            "deployment-robot {} serving {} (time scale {}; arm reach {} m, shoulder {} m up)",
            args.id,
            robot.keys().liveliness(),
            args.common.time_scale,
            arm.reach_m,
            arm.base_height_m
        );
        let why = stinger_node::program::signalled().await;
        eprintln!("deployment-robot {}: {why}, shutting down", args.id);
        let last = robot.shutdown(why).await?;
        eprintln!(
            "deployment-robot {}: stopped in state {}",
            args.id, last.state
        );
        Ok(())
    })
}

/// `support-robot`: parse, run until a signal, shut down; exit 0 on a clean stop.
pub fn support_main() -> ExitCode {
    stinger_node::program::run_program(|| async {
        let args = SupportArgs::parse();
        let running = serve_support(&args).await?;
        eprintln!(
            "support-robot {} serving {} (time scale {})",
            args.id,
            running.robot.keys().liveliness(),
            args.common.time_scale
        );
        let why = stinger_node::program::signalled().await;
        eprintln!("support-robot {}: {why}, shutting down", args.id);
        running.shutdown(why).await
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_deployers_arm_comes_from_its_flags_and_a_bad_one_names_the_flag() {
        let args = DeployerArgs::parse_from([
            "deployment-robot",
            "--arm-reach-m",
            "1.6",
            "--arm-base-x-m=-0.3,0.3",
        ]);
        let arm = args.config().unwrap().arm;
        assert_eq!((arm.reach_m, arm.base_x_m), (1.6, [-0.3, 0.3]));
        // What a launcher passes gives the same arm back.
        let mut line = vec!["deployment-robot".to_string()];
        line.extend(stinger_fleet::deployer::arm_flags(&arm));
        assert_eq!(DeployerArgs::parse_from(line).config().unwrap().arm, arm);
        for (flag, value) in [
            ("--arm-reach-m", "0.5"),
            ("--arm-payload-kg", "-1"),
            ("--arm-wrist-yaw-rad", "0.3,-0.3"),
            ("--arm-base-x-m", "0.1"),
        ] {
            let args = DeployerArgs::parse_from(["deployment-robot", &format!("{flag}={value}")]);
            let e = args.config().unwrap_err().to_string();
            assert!(e.contains(flag), "{flag}: {e}");
        }
    }
}
