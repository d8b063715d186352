//! The network flags of the fleet subcommands, and the exit codes that say how a goal ended.

use std::process::ExitCode;

use stinger_client::{Fleet, Robot, ZenohFlags};
use stinger_proto::wire::GoalState;

/// How to reach the fleet.
#[derive(clap::Args, Debug, Clone)]
pub struct NetArgs {
    /// The fleet namespace.
    #[arg(long, default_value = stinger_proto::keys::DEFAULT_NAMESPACE, global = true)]
    pub namespace: String,
    /// How to join the Zenoh network (the agent's flags).
    #[command(flatten)]
    pub zenoh: ZenohFlags,
    /// Seconds to wait for the robot to answer.
    #[arg(long, default_value_t = 5.0, global = true, value_parser = crate::seconds::timeout_s)]
    pub timeout_s: f64,
}

impl NetArgs {
    /// Opens a session on the namespace.
    pub async fn fleet(&self) -> anyhow::Result<Fleet> {
        Ok(Fleet::connect(&self.zenoh.options(), &self.namespace).await?)
    }

    /// The time-out as a duration (checked on parsing: [0.01 s, a day]).
    pub fn timeout(&self) -> std::time::Duration {
        std::time::Duration::from_secs_f64(self.timeout_s.clamp(0.01, crate::seconds::MAX_FLAG_S))
    }

    /// Opens a session and waits for robot `id`.
    pub async fn robot(&self, id: &str) -> anyhow::Result<(Fleet, Robot)> {
        let fleet = self.fleet().await?;
        let robot = fleet.wait_for_robot(id, self.timeout()).await?;
        Ok((fleet, robot.with_timeout(self.timeout())))
    }
}

/// Exit code: the goal succeeded (or the command was accepted, without `--wait`).
pub const EXIT_OK: u8 = 0;
/// Exit code: the tool itself failed (bad flags, no network).
pub const EXIT_ERROR: u8 = 2;
/// Exit code: the goal ended early for safety (drill halted at the limit).
pub const EXIT_HALTED: u8 = 3;
/// Exit code: the goal was cancelled (cancel, abort, estop).
pub const EXIT_CANCELLED: u8 = 4;
/// Exit code: the goal failed (fault).
pub const EXIT_FAILED: u8 = 5;
/// Exit code: the goal did not end within `--wait-timeout-s`.
pub const EXIT_TIMEOUT: u8 = 6;
/// Exit code: the robot refused the command.
pub const EXIT_REJECTED: u8 = 7;

/// The exit code of a goal's final state.
pub fn exit_for(state: GoalState) -> ExitCode {
    ExitCode::from(match state {
        GoalState::Succeeded => EXIT_OK,
        GoalState::Halted => EXIT_HALTED,
        GoalState::Cancelled => EXIT_CANCELLED,
        GoalState::Failed => EXIT_FAILED,
        GoalState::Active => EXIT_TIMEOUT,
    })
}

/// Runs an async subcommand on a multi-thread runtime (Zenoh needs one).
pub fn block_on<F: std::future::Future<Output = anyhow::Result<ExitCode>>>(
    f: F,
) -> anyhow::Result<ExitCode> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?
        .block_on(f)
}
