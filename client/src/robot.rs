//! [`Robot`]: one robot's status, configuration, workspace and commands.
//!
//! Commands behave like ROS 2 actions: the reply only says accepted (with a goal id) or
//! rejected; [`Robot::wait_goal`] follows the goal to its end on `events` and `status`. The
//! client keeps no goal state of its own: what it reports of a goal is what the robot said.

use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::de::DeserializeOwned;
use stinger_proto::codec::{self, Format};
use stinger_proto::fleet::{HolderArgs, ResupplyArgs};
use stinger_proto::keys::RobotKeys;
use stinger_proto::mission::{BraceArgs, CancelArgs, Command, DrillArgs, GoalId, OpenArgs, Verb};
use stinger_proto::wire::{
    CommandReply, ConfigReport, EventMessage, GoalStatus, Rejected, StatusReport, WorkspaceRequest,
};
use stinger_proto::Workspace;
use zenoh::session::ZenohId;

use crate::answer::{answer_value, Answer};
use crate::stream::{EventStream, Typed};
use crate::trust::Speaker;
use crate::{ClientError, StatusStream, TelemetryStream, Trust};

/// How often [`Robot::wait_goal`] also asks `status`, in case events were lost for good.
const GOAL_POLL: Duration = Duration::from_millis(300);

/// A handle on one robot of the fleet. It takes answers, status and events only from the
/// robot's own session (see [`Trust`]); clones share that knowledge.
#[derive(Clone)]
pub struct Robot {
    speaker: Speaker,
    keys: RobotKeys,
    timeout: Duration,
}

impl Robot {
    pub(crate) fn new(session: zenoh::Session, keys: RobotKeys) -> Self {
        Self {
            speaker: Speaker::new(session, keys.clone()),
            keys,
            timeout: Duration::from_secs(5),
        }
    }

    /// Which session speaks for this robot (followed from its session tokens once asked).
    pub async fn trust(&self) -> Result<Arc<Trust>, ClientError> {
        self.speaker.trust().await
    }

    /// The robot's own session id now; if none is known yet, asks again for up to a second
    /// (the tokens may still be on their way).
    pub async fn session_id(&self) -> Result<ZenohId, ClientError> {
        self.speaker.session_id().await
    }

    /// The same robot with another query time-out (5 s by default).
    pub fn with_timeout(mut self, timeout: Duration) -> Self {
        self.timeout = timeout;
        self
    }

    /// The robot's keys.
    pub fn keys(&self) -> &RobotKeys {
        &self.keys
    }

    /// The robot's id.
    pub fn id(&self) -> &str {
        self.keys.id()
    }

    /// One query; the first reply from the robot's own session (see [`Speaker::ask`]).
    async fn ask(&self, key: String, payload: Option<Vec<u8>>) -> Result<Answer, ClientError> {
        self.speaker.ask(key, payload, self.timeout).await
    }

    async fn read<T: DeserializeOwned>(
        &self,
        key: String,
        payload: Option<Vec<u8>>,
    ) -> Result<T, ClientError> {
        answer_value(self.speaker.read(key, payload, self.timeout).await?)
    }

    /// The latest status.
    pub async fn status(&self) -> Result<StatusReport, ClientError> {
        self.read(self.keys.status(), None).await
    }

    /// The active configuration and limits.
    pub async fn config(&self) -> Result<ConfigReport, ClientError> {
        self.read(self.keys.config(), None).await
    }

    /// The reachable workspace for the given anchors, or the current ones.
    pub async fn workspace(&self, request: &WorkspaceRequest) -> Result<Workspace, ClientError> {
        let payload = codec::encode(request, Format::MsgPack)?;
        self.read(self.keys.workspace(), Some(payload)).await
    }

    /// Sends a command; `Ok` when accepted (with the goal id of a command that runs over time),
    /// `Rejected` otherwise.
    pub async fn command(&self, command: Command) -> Result<Option<GoalId>, ClientError> {
        let payload = codec::encode_command(&command, Format::MsgPack)?;
        self.send_verb(command.verb(), payload).await
    }

    /// Sends a command as request `request_id` (1 to 64 characters, chosen by the caller): sent
    /// again with the same id, as after a reply lost with its link, it is the same request, and
    /// the robot answers as it did the first time (the same goal id; nothing starts twice).
    pub async fn command_as(
        &self,
        command: Command,
        request_id: &str,
    ) -> Result<Option<GoalId>, ClientError> {
        let payload = codec::encode_command(&command, Format::MsgPack)?;
        let payload = codec::with_request_id(&payload, Format::MsgPack, request_id)?;
        self.send_verb(command.verb(), payload).await
    }

    /// Sends `payload` on `cmd/{verb}` and reads the command reply.
    async fn send_verb(&self, verb: Verb, payload: Vec<u8>) -> Result<Option<GoalId>, ClientError> {
        self.send_on(self.keys.cmd(verb), payload).await
    }

    async fn send_on(&self, key: String, payload: Vec<u8>) -> Result<Option<GoalId>, ClientError> {
        let reply: CommandReply = self.ask(key, Some(payload)).await?.decode()?;
        match reply {
            CommandReply::Accepted { goal_id, .. } => Ok(goal_id),
            CommandReply::Rejected { code, reason } => {
                Err(ClientError::Rejected(Rejected { code, reason }))
            }
        }
    }

    async fn goal(&self, command: Command) -> Result<GoalId, ClientError> {
        let verb = command.verb();
        self.command(command)
            .await?
            .ok_or_else(|| ClientError::Protocol(format!("{verb} was accepted without a goal id")))
    }

    /// `open`: rotate the side legs out.
    pub async fn open(&self, args: OpenArgs) -> Result<GoalId, ClientError> {
        self.goal(Command::Open(args)).await
    }

    /// `brace`: extend to contact, then push to the hard-bracing force (with the plan's side
    /// angles and thrust capacity where `args` gives them).
    pub async fn brace(&self, args: BraceArgs) -> Result<GoalId, ClientError> {
        self.goal(Command::Brace(args)).await
    }

    /// `drill`: drill a hole from `braced`.
    pub async fn drill(&self, args: DrillArgs) -> Result<GoalId, ClientError> {
        self.goal(Command::Drill(args)).await
    }

    /// `release`: retract and fold, back to `stowed`.
    pub async fn release(&self) -> Result<GoalId, ClientError> {
        self.goal(Command::Release).await
    }

    /// `abort`: stop the running goal and settle safely.
    pub async fn abort(&self) -> Result<(), ClientError> {
        self.command(Command::Abort).await.map(drop)
    }

    /// `estop`: every motor off at once.
    pub async fn estop(&self) -> Result<(), ClientError> {
        self.command(Command::Estop).await.map(drop)
    }

    /// `reset`: leave `e_stop` or `fault` once the cause is gone.
    pub async fn reset(&self) -> Result<(), ClientError> {
        self.command(Command::Reset).await.map(drop)
    }

    /// `cancel`: cancel a running goal by id.
    pub async fn cancel(&self, goal_id: GoalId) -> Result<(), ClientError> {
        self.command(Command::Cancel(CancelArgs { goal_id }))
            .await
            .map(drop)
    }

    /// `holder`: as the robot's holder (the deployment robot), say how much of its load it
    /// carries; acts at once. Refused `unavailable` by an agent whose holder is the simulated
    /// world, `out_of_range` naming the field, `held_by_other` naming the holder while another
    /// is bound, `holder_offline` unless `args.holder_id`'s session token is on the network. Sent
    /// on `cmd/holder/{holder_id}` (in secure mode only that holder's certificate may).
    pub async fn holder(&self, args: &HolderArgs) -> Result<(), ClientError> {
        let payload = codec::encode(args, Format::MsgPack)?;
        let key = self.keys.holder(&args.holder_id);
        self.send_on(key, payload).await.map(drop)
    }

    /// `resupply`: as a support robot, announce a refill or swap; acts at once. Refused
    /// `wrong_phase` while the robot moves, hands over or drills.
    pub async fn resupply(&self, args: &ResupplyArgs) -> Result<(), ClientError> {
        let payload = codec::encode(args, Format::MsgPack)?;
        self.send_verb(Verb::Resupply, payload).await.map(drop)
    }

    /// The recent events (the events publisher's cache), oldest first, as one answer: for a
    /// look back; [`Robot::events`] follows them.
    pub async fn recent_events(&self) -> Result<Vec<EventMessage>, ClientError> {
        let mut events: Vec<EventMessage> = self.read(self.keys.events(), None).await?;
        events.sort_by_key(|e| e.seq);
        Ok(events)
    }

    /// Events: the recent history first, then live ones, each once and in order.
    /// Only the robot's own session's events are taken (by their source id).
    pub async fn events(&self) -> Result<EventStream, ClientError> {
        self.session_id().await?;
        EventStream::declare(
            self.speaker.session(),
            self.keys.events(),
            self.trust().await?,
        )
        .await
    }

    /// Status publications; a slow reader drops old ones. Only the robot's own session's.
    pub async fn statuses(&self) -> Result<StatusStream, ClientError> {
        self.session_id().await?;
        Typed::declare(
            self.speaker.session(),
            self.keys.status(),
            8,
            self.trust().await?,
        )
        .await
    }

    /// Telemetry; a slow reader drops samples beyond `depth`. Only the robot's own session's.
    pub async fn telemetry(&self, depth: usize) -> Result<TelemetryStream, ClientError> {
        self.session_id().await?;
        Typed::declare(
            self.speaker.session(),
            self.keys.telemetry(),
            depth,
            self.trust().await?,
        )
        .await
    }

    /// Follows goal `goal_id` until it ends (any final state), or fails after `timeout`.
    pub async fn wait_goal(
        &self,
        goal_id: GoalId,
        timeout: Duration,
    ) -> Result<GoalStatus, ClientError> {
        let deadline = Instant::now() + timeout;
        let mut events = self.events().await?;
        let mut poll = tokio::time::interval(GOAL_POLL);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(ClientError::Timeout {
                    what: format!("{goal_id} to end"),
                    after: timeout,
                });
            }
            tokio::select! {
                event = events.next() => match event {
                    Ok(event) => {
                        if let Some(goal) = event.finished_goal_status() {
                            if goal.goal_id == goal_id {
                                return Ok(goal);
                            }
                        }
                    }
                    // Lost for good: the status poll still tells how the goal ended.
                    Err(ClientError::EventsMissed { .. }) => {}
                    Err(e) => return Err(e),
                },
                _ = poll.tick() => {
                    if let Ok(status) = self.status().await {
                        if let Some(goal) = status.goal {
                            if goal.goal_id == goal_id && goal.state.is_final() {
                                return Ok(goal);
                            }
                        }
                    }
                }
                _ = tokio::time::sleep(left) => {}
            }
        }
    }

    /// Waits until the robot reports a phase for which `done` is true; returns that status.
    pub async fn wait_status(
        &self,
        what: &str,
        timeout: Duration,
        mut done: impl FnMut(&StatusReport) -> bool,
    ) -> Result<StatusReport, ClientError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Ok(status) = self.status().await {
                if done(&status) {
                    return Ok(status);
                }
            }
            if Instant::now() >= deadline {
                return Err(ClientError::Timeout {
                    what: what.to_string(),
                    after: timeout,
                });
            }
            tokio::time::sleep(GOAL_POLL).await;
        }
    }
}
