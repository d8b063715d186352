//! One `stingerctl` subcommand per command verb. Without `--wait` the exit code says whether the
//! robot accepted the command; with `--wait` it follows the goal to its end, drawing a progress
//! bar, and the exit code says how it ended (see [`super::net`]).

use std::io::{IsTerminal, Write};
use std::process::ExitCode;
use std::time::Duration;

use stinger_client::{ClientError, Robot};
use stinger_proto::mission::{BraceArgs, CancelArgs, Command, DrillArgs, GoalId, OpenArgs, Verb};
use stinger_proto::wire::{GoalState, GoalStatus};

use super::look::status_line;
use super::net::{block_on, exit_for, NetArgs, EXIT_REJECTED, EXIT_TIMEOUT};
use super::progress;

/// The flags every command subcommand shares.
#[derive(clap::Args, Debug, Clone)]
pub struct GoalFlags {
    /// The robot's id.
    #[arg(long, default_value = stinger_proto::keys::DEFAULT_ROBOT_ID)]
    pub id: String,
    /// Follow the goal to its end; the exit code says how it ended.
    #[arg(long)]
    pub wait: bool,
    /// Seconds `--wait` follows the goal before giving up (exit code 6).
    #[arg(long, default_value_t = 300.0, value_parser = crate::seconds::goal_wait_s)]
    pub wait_timeout_s: f64,
    /// Print the reply (and the result) as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub net: NetArgs,
}

/// Side joint targets of `open` and `brace`: both or neither.
#[derive(clap::Args, Debug)]
pub struct SideTargetFlags {
    /// Left side joint target, degrees (default: the controller's).
    #[arg(long, allow_negative_numbers = true, requires = "right_deg")]
    pub left_deg: Option<f64>,
    /// Right side joint target, degrees.
    #[arg(long, allow_negative_numbers = true, requires = "left_deg")]
    pub right_deg: Option<f64>,
}

impl SideTargetFlags {
    /// The targets in radians, when both are given.
    fn radians(&self) -> Option<[f64; 2]> {
        Some([self.left_deg?.to_radians(), self.right_deg?.to_radians()])
    }
}

/// `open`: rotate the side legs out.
#[derive(clap::Args, Debug)]
pub struct OpenCmd {
    #[command(flatten)]
    pub sides: SideTargetFlags,
    #[command(flatten)]
    pub goal: GoalFlags,
}

/// `brace`: extend to contact, then push to the hard-bracing force (opens first if stowed).
#[derive(clap::Args, Debug)]
pub struct BraceCmd {
    #[command(flatten)]
    pub sides: SideTargetFlags,
    #[command(flatten)]
    pub goal: GoalFlags,
}

/// `drill`: drill a hole from braced.
#[derive(clap::Args, Debug)]
pub struct DrillCmd {
    /// Hole depth, millimetres.
    #[arg(long, default_value_t = 50.0)]
    pub depth_mm: f64,
    /// Axial thrust on the bit, newtons.
    #[arg(long, default_value_t = 1200.0)]
    pub thrust_n: f64,
    /// Drill alignment from the up axis, degrees.
    #[arg(long, allow_negative_numbers = true)]
    pub align_deg: Option<f64>,
    #[command(flatten)]
    pub goal: GoalFlags,
}

/// `release`, `abort`, `estop`, `reset`: no arguments.
#[derive(clap::Args, Debug)]
pub struct PlainCmd {
    #[command(flatten)]
    pub goal: GoalFlags,
}

/// `cancel`: cancel a running goal.
#[derive(clap::Args, Debug)]
pub struct CancelCmd {
    /// The goal's id (the number in `goal-N`).
    #[arg(long)]
    pub goal_id: u64,
    #[command(flatten)]
    pub goal: GoalFlags,
}

/// Runs `open`.
pub fn open(a: OpenCmd) -> anyhow::Result<ExitCode> {
    let args = OpenArgs {
        side_angle_target_rad: a.sides.radians(),
    };
    run(Command::Open(args), a.goal, 0.0)
}

/// Runs `brace`.
pub fn brace(a: BraceCmd) -> anyhow::Result<ExitCode> {
    let args = BraceArgs {
        side_angle_target_rad: a.sides.radians(),
        thrust_capacity_n: None,
    };
    run(Command::Brace(args), a.goal, 0.0)
}

/// Runs `drill`.
pub fn drill(a: DrillCmd) -> anyhow::Result<ExitCode> {
    let depth_m = a.depth_mm / 1000.0;
    let args = DrillArgs {
        depth_m,
        thrust_n: a.thrust_n,
        align_rad: a.align_deg.map(f64::to_radians),
    };
    run(Command::Drill(args), a.goal, depth_m)
}

/// Runs `release`, `abort`, `estop` or `reset`.
pub fn plain(verb: Verb, a: PlainCmd) -> anyhow::Result<ExitCode> {
    let command = match verb {
        Verb::Release => Command::Release,
        Verb::Abort => Command::Abort,
        Verb::Estop => Command::Estop,
        Verb::Reset => Command::Reset,
        other => anyhow::bail!("{other} takes arguments"),
    };
    run(command, a.goal, 0.0)
}

/// Runs `cancel`.
pub fn cancel(a: CancelCmd) -> anyhow::Result<ExitCode> {
    run(
        Command::Cancel(CancelArgs {
            goal_id: GoalId(a.goal_id),
        }),
        a.goal,
        0.0,
    )
}

fn run(command: Command, flags: GoalFlags, depth_m: f64) -> anyhow::Result<ExitCode> {
    block_on(async move {
        let (_fleet, robot) = flags.net.robot(&flags.id).await?;
        let verb = command.verb();
        let goal = match robot.command(command).await {
            Ok(goal) => goal,
            Err(ClientError::Rejected(r)) => {
                if flags.json {
                    println!(
                        "{}",
                        serde_json::json!({"result": "rejected", "code": r.code, "reason": r.reason})
                    );
                } else {
                    eprintln!("{} rejected {verb}: {}", flags.id, r.reason);
                }
                return Ok(ExitCode::from(EXIT_REJECTED));
            }
            Err(e) => return Err(e.into()),
        };
        if !flags.json {
            match goal {
                Some(g) => eprintln!("{} accepted {verb} as {g}", flags.id),
                None => eprintln!("{} accepted {verb}", flags.id),
            }
        }
        let Some(goal_id) = goal.filter(|_| flags.wait) else {
            if flags.json {
                println!(
                    "{}",
                    serde_json::json!({"result": "accepted", "goal_id": goal, "verb": verb})
                );
            }
            return Ok(ExitCode::SUCCESS);
        };
        let timeout =
            Duration::from_secs_f64(flags.wait_timeout_s.clamp(0.1, crate::seconds::MAX_FLAG_S));
        let result = follow(&robot, goal_id, verb, timeout, depth_m, !flags.json).await;
        match result {
            Ok(end) => {
                if flags.json {
                    println!("{}", serde_json::to_string(&end)?);
                } else {
                    let status = robot.status().await?;
                    println!("{goal_id} {verb} {}: {}", end.state.name(), end.message);
                    println!("{}", status_line(&status));
                }
                Ok(exit_for(end.state))
            }
            Err(ClientError::Timeout { .. }) => {
                if flags.json {
                    println!(
                        "{}",
                        serde_json::json!({"goal_id": goal_id, "state": GoalState::Active, "message": "timed out"})
                    );
                } else {
                    eprintln!(
                        "{goal_id} still running after {:.0} s",
                        timeout.as_secs_f64()
                    );
                }
                Ok(ExitCode::from(EXIT_TIMEOUT))
            }
            Err(e) => Err(e.into()),
        }
    })
}

/// Waits for the goal's end while drawing its progress on stderr.
async fn follow(
    robot: &Robot,
    goal_id: GoalId,
    verb: Verb,
    timeout: Duration,
    depth_m: f64,
    draw: bool,
) -> Result<GoalStatus, ClientError> {
    let hard_n = robot
        .config()
        .await
        .ok()
        .and_then(|c| {
            c.controller
                .get("hard_threshold_n")
                .and_then(|v| v.as_f64())
        })
        .unwrap_or(140.0);
    let tty = std::io::stderr().is_terminal();
    let mut statuses = robot.statuses().await?;
    let wait = robot.wait_goal(goal_id, timeout);
    tokio::pin!(wait);
    let mut last_phase = None;
    loop {
        tokio::select! {
            end = &mut wait => {
                if draw && tty { eprintln!(); }
                return end;
            }
            s = statuses.next(), if draw => {
                let Ok(s) = s else { continue };
                let f = progress::fraction(verb, &s, hard_n, depth_m);
                let line = format!("{} {:<17} {}", progress::bar(f, 30), s.phase.name(), status_line(&s));
                if tty {
                    eprint!("\r\x1b[2K{line}");
                    let _ = std::io::stderr().flush();
                } else if last_phase != Some(s.phase) {
                    eprintln!("{line}");
                }
                last_phase = Some(s.phase);
            }
        }
    }
}
