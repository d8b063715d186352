//! `stingerctl deployer ...` and `stingerctl support ...`: one subcommand per verb of the
//! deployment and support robots (`docs/fleet.md`), sent as MessagePack with the fleet's typed
//! arguments and a request id of their own (a lost reply is sent again with it: the robot takes
//! it once). Without `--wait` the exit code says whether the robot accepted; with `--wait` it
//! follows the goal to its end (the Stinger commands' exit codes: 0, 4 cancelled, 5 failed,
//! 6 timed out, 7 refused).

use std::process::ExitCode;
use std::time::Duration;

use serde::Serialize;
use stinger_campaign::peers::{send_goal, wait_goal, Ended, GoalLimit};
use stinger_client::{ClientError, RoleRobot};
use stinger_fleet::deployer::wire::{GotoArgs, GripArgs, PlaceArgs};
use stinger_fleet::robot::{RobotEventMessage, RobotOutcome};
use stinger_fleet::support::wire::ServeArgs;
use stinger_proto::fleet::{Role, Supply};
use stinger_proto::mission::{CancelArgs, GoalId};
use stinger_proto::wire::NoArgs;

use super::net::{block_on, NetArgs, EXIT_CANCELLED, EXIT_FAILED, EXIT_REJECTED, EXIT_TIMEOUT};

/// The flags every fleet robot subcommand shares.
#[derive(clap::Args, Debug, Clone)]
pub struct PeerFlags {
    /// The robot's id.
    #[arg(long)]
    pub id: String,
    /// Follow the goal to its end; the exit code says how it ended.
    #[arg(long)]
    pub wait: bool,
    /// Seconds `--wait` follows the goal before giving up (exit code 6).
    #[arg(long, default_value_t = 600.0, value_parser = crate::seconds::goal_wait_s)]
    pub wait_timeout_s: f64,
    /// Print the reply (and the outcome) as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub net: NetArgs,
}

/// A deployment robot's verbs.
#[derive(clap::Subcommand, Debug)]
pub enum DeployerCmd {
    /// Drive to a station along the tunnel.
    Goto {
        /// Where to, metres.
        #[arg(long)]
        station_m: f64,
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Drive to a Stinger and grip it fully.
    Grip {
        /// The Stinger's id.
        #[arg(long)]
        stinger: String,
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Lift the gripped Stinger (stowed, bit still) onto the robot.
    Lift {
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Drive to a site, plan, place the carried Stinger and hold it.
    Place {
        /// The mine's drill site id.
        #[arg(long)]
        site: String,
        /// The hole to plan for, millimetres (default: the site's).
        #[arg(long)]
        depth_mm: Option<f64>,
        /// The thrust to plan for, newtons (default: the site's).
        #[arg(long)]
        thrust_n: Option<f64>,
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Stop the running goal; the grip stays as it is.
    Abort {
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Stop every motion at once; the grip freezes.
    Estop {
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Leave `e_stop`.
    Reset {
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Cancel a running goal by id.
    Cancel {
        /// The goal's id (the number in `goal-N`).
        #[arg(long)]
        goal_id: u64,
        #[command(flatten)]
        flags: PeerFlags,
    },
}

/// A support robot's verbs.
#[derive(clap::Subcommand, Debug)]
pub enum SupportCmd {
    /// Queue a refill or swap for a Stinger.
    Serve {
        /// The Stinger's id.
        #[arg(long)]
        stinger: String,
        /// What to refill or swap (battery, fluid, bit; repeat or comma-separate).
        #[arg(long, value_delimiter = ',', required = true)]
        supplies: Vec<String>,
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Cancel the running job and every queued one.
    Abort {
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Stop at once; every job cancelled.
    Estop {
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Leave `e_stop`.
    Reset {
        #[command(flatten)]
        flags: PeerFlags,
    },
    /// Cancel one job by goal id.
    Cancel {
        /// The goal's id.
        #[arg(long)]
        goal_id: u64,
        #[command(flatten)]
        flags: PeerFlags,
    },
}

/// Runs `stingerctl deployer VERB`.
pub fn deployer(cmd: DeployerCmd) -> anyhow::Result<ExitCode> {
    let cancel = |g: u64| CancelArgs { goal_id: GoalId(g) };
    match cmd {
        DeployerCmd::Goto { station_m, flags } => {
            send(Role::Deployer, "goto", &GotoArgs { station_m }, flags)
        }
        DeployerCmd::Grip { stinger, flags } => {
            send(Role::Deployer, "grip", &GripArgs { stinger }, flags)
        }
        DeployerCmd::Lift { flags } => send(Role::Deployer, "lift", &NoArgs {}, flags),
        DeployerCmd::Place {
            site,
            depth_mm,
            thrust_n,
            flags,
        } => {
            let args = PlaceArgs {
                site,
                depth_m: depth_mm.map(|d| d / 1000.0),
                thrust_n,
                holes_rad: Vec::new(),
            };
            send(Role::Deployer, "place", &args, flags)
        }
        DeployerCmd::Abort { flags } => send(Role::Deployer, "abort", &NoArgs {}, flags),
        DeployerCmd::Estop { flags } => send(Role::Deployer, "estop", &NoArgs {}, flags),
        DeployerCmd::Reset { flags } => send(Role::Deployer, "reset", &NoArgs {}, flags),
        DeployerCmd::Cancel { goal_id, flags } => {
            send(Role::Deployer, "cancel", &cancel(goal_id), flags)
        }
    }
}

/// Runs `stingerctl support VERB`.
pub fn support(cmd: SupportCmd) -> anyhow::Result<ExitCode> {
    match cmd {
        SupportCmd::Serve {
            stinger,
            supplies,
            flags,
        } => {
            let supplies = supplies
                .iter()
                .map(|s| {
                    serde_json::from_value::<Supply>(serde_json::Value::String(s.clone())).map_err(
                        |_| anyhow::anyhow!("--supplies {s:?}: allowed battery, fluid, bit"),
                    )
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            send(
                Role::Support,
                "serve",
                &ServeArgs { stinger, supplies },
                flags,
            )
        }
        SupportCmd::Abort { flags } => send(Role::Support, "abort", &NoArgs {}, flags),
        SupportCmd::Estop { flags } => send(Role::Support, "estop", &NoArgs {}, flags),
        SupportCmd::Reset { flags } => send(Role::Support, "reset", &NoArgs {}, flags),
        SupportCmd::Cancel { goal_id, flags } => send(
            Role::Support,
            "cancel",
            &CancelArgs {
                goal_id: GoalId(goal_id),
            },
            flags,
        ),
    }
}

fn send<A: Serialize + Sync>(
    role: Role,
    verb: &str,
    args: &A,
    flags: PeerFlags,
) -> anyhow::Result<ExitCode> {
    block_on(async move {
        let fleet = flags.net.fleet().await?;
        let peer = RoleRobot::new(&fleet, role, &flags.id)?.with_timeout(flags.net.timeout());
        peer.wait_present(&fleet, flags.net.timeout()).await?;
        // Subscribed before the command, so a short goal's end is not missed.
        let mut events = peer.events::<RobotEventMessage>().await?;
        let who = format!("{} {}", role.name(), flags.id);
        let goal = match send_goal(&peer, verb, args).await {
            Ok(g) => g,
            Err(ClientError::Rejected(r)) => {
                if flags.json {
                    let body = serde_json::json!({"result": "rejected", "code": r.code, "reason": r.reason});
                    println!("{body}");
                } else {
                    eprintln!("{who} rejected {verb}: {}", r.reason);
                }
                return Ok(ExitCode::from(EXIT_REJECTED));
            }
            Err(e) => return Err(e.into()),
        };
        if !flags.json {
            match goal {
                Some(g) => eprintln!("{who} accepted {verb} as {g}"),
                None => eprintln!("{who} accepted {verb}"),
            }
        }
        let Some(goal_id) = goal.filter(|_| flags.wait) else {
            if flags.json {
                let body = serde_json::json!({"result": "accepted", "goal_id": goal, "verb": verb});
                println!("{body}");
            }
            return Ok(ExitCode::SUCCESS);
        };
        let timeout =
            Duration::from_secs_f64(flags.wait_timeout_s.clamp(0.1, crate::seconds::MAX_FLAG_S));
        match wait_goal(&peer, &mut events, goal_id, GoalLimit::Wall(timeout)).await {
            Ok(Ended::Refused(why)) => {
                eprintln!("{goal_id} {verb} refused: {why}");
                Ok(ExitCode::from(EXIT_FAILED))
            }
            Ok(Ended::Overran(_)) | Err(ClientError::Timeout { .. }) => {
                eprintln!(
                    "{goal_id} still running after {:.0} s",
                    timeout.as_secs_f64()
                );
                Ok(ExitCode::from(EXIT_TIMEOUT))
            }
            Ok(Ended::Outcome(outcome)) => {
                if flags.json {
                    println!("{}", serde_json::to_string(&outcome)?);
                } else {
                    println!("{goal_id} {verb} {outcome}");
                }
                Ok(ExitCode::from(match outcome {
                    RobotOutcome::Succeeded { .. } => 0,
                    RobotOutcome::Cancelled { .. } => EXIT_CANCELLED,
                    RobotOutcome::Failed { .. } => EXIT_FAILED,
                }))
            }
            Err(e) => Err(e.into()),
        }
    })
}
