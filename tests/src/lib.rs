//! `stinger-tests`: helpers of the end-to-end tests in `tests/tests/`.
//!
//! Module map (all in this file but the emulator, it is small):
//! - [`free_port`], [`loopback`]: a private loopback network per test (no multicast).
//! - [`agent_config`], [`start_agent`]: an agent on the simulator, in-process.
//! - [`SpawnedAgent`]: the agent program (or a fleet robot's, [`fleet_robot_args`]) as a child
//!   process, killed on drop.
//! - [`fleet`], [`robot_on`]: a client session connected to an agent, and one robot on it.
//! - [`compose`]: the compose fleet of `deploy/compose.yml` on real containers, one project per
//!   test, brought down when it ends.
//! - [`emulator`]: the serial firmware emulator (or the firmware in simavr) as a child process
//!   on a pseudo-terminal.
//! - [`conformance`]: the protocol conformance suite's two targets (emulator, firmware in
//!   simavr) and the agent's side of a session.
//! - [`python`]: the Python interpreter of the Python script tests (CI fails, people skip).
//! - [`fault_injection`]: the test agent program's own fault injection (a tip that slips at a
//!   depth), which the shipped agent does not have.
//! - [`holder`]: [`holder::HandHolder`], a deployment robot played by hand (its tokens, its
//!   holder reports repeated while it grips).
//! - [`secure`]: secure mode: a fleet's certificates and configurations, secure agents and
//!   client sessions.
//! - [`zone`]: the zone-stop tests' check of a stopped Stinger held still, then the clear.

pub mod compose;
pub mod conformance;
pub mod emulator;
pub mod fault_injection;
pub mod holder;
pub mod python;
pub mod secure;
pub mod zone;
pub use emulator::Emulator;

use std::process::{Child, Command, Stdio};
use std::time::Duration;

use stinger_agent::config::AgentConfig;
use stinger_agent::service::Agent;
use stinger_client::{Fleet, Mode, ZenohOptions};

/// Time scale of the e2e missions: a two-minute mission in a few seconds.
pub const TIME_SCALE: f64 = 40.0;

/// A local fleet's launch options (`stingerctl fleet`'s launcher) for `programs` at
/// `time_scale`, each Stinger agent given `agent_args`; plain loopback, the robots' log lines
/// shown when `STINGER_ROBOT_LOGS` is set.
pub fn local_options(
    programs: stinger_campaign::launch::Programs,
    time_scale: f64,
    agent_args: Vec<String>,
) -> stinger_campaign::LaunchOptions {
    stinger_campaign::LaunchOptions {
        programs,
        time_scale,
        robot_logs: std::env::var_os("STINGER_ROBOT_LOGS").is_some(),
        agent_args,
        secure: None,
    }
}

/// Waits up to `timeout` for goal `g` of deployment robot `d` to end; its outcome.
pub async fn deployer_outcome(
    d: &stinger_client::RoleRobot,
    g: stinger_proto::mission::GoalId,
    timeout: Duration,
) -> stinger_fleet::robot::RobotOutcome {
    use stinger_fleet::deployer::DeployerStatus;
    let s: DeployerStatus = d
        .wait_status(&format!("{g} to end"), timeout, |s: &DeployerStatus| {
            s.goal
                .as_ref()
                .is_some_and(|x| x.goal_id == g && x.state.is_final())
        })
        .await
        .expect("the goal ends");
    s.goal.and_then(|x| x.outcome).expect("an outcome")
}

/// A port free on 127.0.0.1 for TCP and UDP right now.
pub fn free_port() -> u16 {
    stinger_campaign::free_port().unwrap_or(0)
}

/// The loopback endpoint of `port`.
pub fn loopback(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// An agent `id` on the simulator listening on `port`, scouting off, at [`TIME_SCALE`].
pub fn agent_config(id: &str, listen: u16, connect: &[u16]) -> AgentConfig {
    AgentConfig {
        id: id.into(),
        listen: vec![loopback(listen)],
        connect: connect.iter().map(|p| loopback(*p)).collect(),
        no_scouting: true,
        time_scale: TIME_SCALE,
        ..AgentConfig::default()
    }
}

/// Starts an agent in-process.
pub async fn start_agent(config: &AgentConfig) -> anyhow::Result<Agent> {
    stinger_agent::cli::serve(config).await
}

/// A client peer on a private loopback network, connected to `ports`.
pub async fn fleet(ports: &[u16]) -> anyhow::Result<Fleet> {
    let options = ZenohOptions::loopback(
        Mode::Peer,
        vec![],
        ports.iter().map(|p| loopback(*p)).collect(),
    );
    Ok(Fleet::connect(&options, "fleet").await?)
}

/// The robot `id` seen through a client connected to `ports`, once its liveliness token is
/// there (the robot keeps the client's session open).
pub async fn robot_on(
    ports: &[u16],
    id: &str,
    within: Duration,
) -> anyhow::Result<stinger_client::Robot> {
    Ok(fleet(ports).await?.wait_for_robot(id, within).await?)
}

/// The agent program as a child process; killed (and reaped) on drop.
pub struct SpawnedAgent {
    /// The child.
    pub child: Child,
}

impl SpawnedAgent {
    /// Spawns `program` with `args`, output to this process's stderr.
    pub fn spawn(program: &str, args: &[String]) -> anyhow::Result<Self> {
        let child = Command::new(program)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::inherit())
            .stderr(Stdio::inherit())
            .spawn()?;
        Ok(Self { child })
    }

    /// Sends SIGTERM (a clean stop) and waits up to `timeout` for the exit status.
    pub fn terminate(
        &mut self,
        timeout: Duration,
    ) -> anyhow::Result<Option<std::process::ExitStatus>> {
        let pid = self.child.id().to_string();
        Command::new("kill").args(["-TERM", &pid]).status()?;
        let deadline = std::time::Instant::now() + timeout;
        while std::time::Instant::now() < deadline {
            if let Some(status) = self.child.try_wait()? {
                return Ok(Some(status));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(None)
    }
}

impl Drop for SpawnedAgent {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The command line of an agent on the simulator listening on `port`.
pub fn agent_args(id: &str, port: u16) -> Vec<String> {
    [
        "--id",
        id,
        "--listen",
        &loopback(port),
        "--no-scouting",
        "--time-scale",
        &TIME_SCALE.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// The command line of a fleet robot (`deployment-robot`, `support-robot`) with id `id`,
/// listening on `listen` and connected to `connect` on loopback, scouting off, at
/// `time_scale`, plus `extra`. Peers without scouting reach only those they connect to, so a
/// client talks to each robot on its own port.
pub fn fleet_robot_args(
    id: &str,
    listen: u16,
    connect: &[u16],
    time_scale: f64,
    extra: &[&str],
) -> Vec<String> {
    let mut args: Vec<String> = ["--id", id, "--listen", &loopback(listen), "--no-scouting"]
        .map(String::from)
        .to_vec();
    for p in connect {
        args.extend(["--connect".to_string(), loopback(*p)]);
    }
    args.extend(["--time-scale".to_string(), time_scale.to_string()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

/// The kind of an event, as a word (`event.kind`, controller and agent events alike).
pub fn event_kind(e: &stinger_proto::wire::EventMessage) -> String {
    let body = serde_json::to_value(&e.event).unwrap_or_default();
    body["kind"].as_str().unwrap_or_default().to_string()
}

/// One reply to a raw query: ok or error, its payload decoded to JSON for inspection, and its
/// encoding.
#[derive(Debug, Clone)]
pub struct RawReply {
    /// An ok reply (false: an error reply).
    pub ok: bool,
    /// The payload, decoded by the contract's rules into a JSON value.
    pub body: serde_json::Value,
    /// The reply's encoding string.
    pub encoding: String,
}

/// A query with an arbitrary selector and payload, as a foreign client would send it; every
/// reply (no consolidation), decoded.
pub async fn raw_get(
    session: &zenoh::Session,
    selector: &str,
    payload: Option<(Vec<u8>, Option<&str>)>,
) -> anyhow::Result<Vec<RawReply>> {
    let mut get = session
        .get(selector)
        .consolidation(zenoh::query::ConsolidationMode::None)
        .timeout(Duration::from_secs(3));
    if let Some((bytes, encoding)) = payload {
        get = get.payload(bytes);
        if let Some(e) = encoding {
            get = get.encoding(zenoh::bytes::Encoding::from(e));
        }
    }
    let replies = get.await.map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut out = Vec::new();
    while let Ok(reply) = replies.recv_async().await {
        let (ok, bytes, encoding) = match reply.result() {
            Ok(s) => (
                true,
                s.payload().to_bytes().into_owned(),
                s.encoding().to_string(),
            ),
            Err(e) => (
                false,
                e.payload().to_bytes().into_owned(),
                e.encoding().to_string(),
            ),
        };
        let (body, _) = stinger_proto::codec::decode::<serde_json::Value>(&bytes, &encoding)?;
        out.push(RawReply { ok, body, encoding });
    }
    Ok(out)
}

/// Sends a goal command under a request id of its own, sent again with it while the reply is
/// lost (a TLS link of secure mode dropping under load, docs/security.md "Why QUIC"), as
/// the campaign does: the robot takes the repeated id as the same request.
pub async fn goal_as(
    robot: &stinger_client::Robot,
    command: stinger_proto::mission::Command,
    request_id: &str,
) -> Result<stinger_proto::mission::GoalId, stinger_client::ClientError> {
    let verb = command.verb().name();
    let goal = stinger_campaign::resend::send_goal(robot.id(), verb, request_id, |id| async move {
        robot.command_as(command, &id).await
    })
    .await?;
    goal.ok_or_else(|| stinger_client::ClientError::Protocol(format!("{verb} started no goal")))
}
