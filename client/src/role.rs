//! [`RoleRobot`]: a handle on one of the fleet's other robots (a deployment or a support
//! robot, `docs/fleet.md`): the same conventions as a Stinger's (commands with goal ids and
//! refusal codes, status, numbered events), with the robot's own verbs and message types. The
//! client does not know those types: the caller names them (`stinger_fleet`'s
//! `DeployerStatus`, `SupportStatus`, `RobotEventMessage`). As a [`crate::Robot`], it takes
//! replies, status and events only from the robot's own session (its token
//! `{ns}/{role}/{id}/session/{zid}`, see [`Trust`]).

use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use stinger_proto::codec::{self, Format};
use stinger_proto::fleet::{Role, RoleKeys};
use stinger_proto::mission::GoalId;
use stinger_proto::wire::{RejectCode, Rejected};

use crate::answer::{answer_value, Answer};
use crate::stream::EventStream;
use crate::trust::Speaker;
use crate::{ClientError, Fleet, Trust};

/// How often [`RoleRobot::wait_status`] asks.
const POLL: Duration = Duration::from_millis(100);

/// A fleet robot's command reply: `accepted` (with a goal id and its own verb name) or
/// `rejected` (code and reason).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "result", rename_all = "snake_case")]
enum Reply {
    Accepted { goal_id: Option<GoalId> },
    Rejected { code: RejectCode, reason: String },
}

/// A handle on a deployment or support robot; clones share what they know of its session.
#[derive(Clone)]
pub struct RoleRobot {
    speaker: Speaker,
    keys: RoleKeys,
    timeout: Duration,
}

impl RoleRobot {
    /// The robot `id` of `role` on `fleet`'s session (no check that it is there).
    pub fn new(fleet: &Fleet, role: Role, id: &str) -> Result<RoleRobot, ClientError> {
        let keys = RoleKeys::new(fleet.namespace(), role, id)?;
        Ok(RoleRobot {
            speaker: Speaker::new(fleet.session().clone(), &keys),
            keys,
            timeout: Duration::from_secs(5),
        })
    }

    /// Which session speaks for this robot (followed from its session tokens once asked).
    pub async fn trust(&self) -> Result<Arc<Trust>, ClientError> {
        self.speaker.trust().await
    }

    /// The robot's own session id now (waiting up to a second for its token).
    pub async fn session_id(&self) -> Result<zenoh::session::ZenohId, ClientError> {
        self.speaker.session_id().await
    }

    /// One query; the first reply from the robot's own session.
    async fn ask(&self, key: String, payload: Option<Vec<u8>>) -> Result<Answer, ClientError> {
        self.speaker.ask(key, payload, self.timeout).await
    }

    /// The same robot with another query time-out (5 s by default).
    pub fn with_timeout(mut self, timeout: Duration) -> Self {
        self.timeout = timeout;
        self
    }

    /// Its keys.
    pub fn keys(&self) -> &RoleKeys {
        &self.keys
    }

    /// Waits until its liveliness token is there (its queryables are declared before it).
    pub async fn wait_present(&self, fleet: &Fleet, timeout: Duration) -> Result<(), ClientError> {
        let what = self.keys.liveliness();
        fleet.wait_token(what.clone(), &what, timeout).await
    }

    /// Sends `args` on `cmd/{verb}`; `Ok` when accepted (with the goal id of a verb that runs
    /// over time), `Rejected` otherwise.
    pub async fn command<A: Serialize>(
        &self,
        verb: &str,
        args: &A,
    ) -> Result<Option<GoalId>, ClientError> {
        let payload = codec::encode(args, Format::MsgPack)?;
        self.send(verb, payload).await
    }

    /// Sends `args` on `cmd/{verb}` as request `request_id`: sent again with the same id it is
    /// the same request, answered as the first time (the same goal id; nothing starts twice).
    pub async fn command_as<A: Serialize>(
        &self,
        verb: &str,
        args: &A,
        request_id: &str,
    ) -> Result<Option<GoalId>, ClientError> {
        let payload = codec::encode(args, Format::MsgPack)?;
        let payload = codec::with_request_id(&payload, Format::MsgPack, request_id)?;
        self.send(verb, payload).await
    }

    async fn send(&self, verb: &str, payload: Vec<u8>) -> Result<Option<GoalId>, ClientError> {
        // Accepted or refused, the reply is the same shape: read it whichever kind it came as.
        let answer = self.ask(self.keys.cmd(verb), Some(payload)).await?;
        match answer.decode::<Reply>()? {
            Reply::Accepted { goal_id } => Ok(goal_id),
            Reply::Rejected { code, reason } => {
                Err(ClientError::Rejected(Rejected { code, reason }))
            }
        }
    }

    /// Sends a verb that starts a goal; its id.
    pub async fn goal<A: Serialize>(&self, verb: &str, args: &A) -> Result<GoalId, ClientError> {
        self.command(verb, args)
            .await?
            .ok_or_else(|| ClientError::Protocol(format!("{verb} was accepted without a goal id")))
    }

    /// The latest status, as `T`.
    pub async fn status<T: DeserializeOwned>(&self) -> Result<T, ClientError> {
        answer_value(
            self.speaker
                .read(self.keys.status(), None, self.timeout)
                .await?,
        )
    }

    /// The recent events (the publisher's cache), oldest first, as `T`.
    pub async fn recent_events<T: DeserializeOwned>(&self) -> Result<Vec<T>, ClientError> {
        answer_value(
            self.speaker
                .read(self.keys.events(), None, self.timeout)
                .await?,
        )
    }

    /// Events: the recent history first, then live ones, each once and in order; only the
    /// robot's own session's (by their source id).
    pub async fn events<T: DeserializeOwned + Send + 'static>(
        &self,
    ) -> Result<EventStream<T>, ClientError> {
        self.session_id().await?;
        EventStream::declare(
            self.speaker.session(),
            self.keys.events(),
            self.trust().await?,
        )
        .await
    }

    /// The robot's status publications, decoded into `T` (its role's status); a slow reader
    /// drops samples beyond the last few. Only the robot's own session's.
    pub async fn statuses<T: DeserializeOwned + Send + 'static>(
        &self,
    ) -> Result<crate::stream::Typed<T>, ClientError> {
        self.session_id().await?;
        crate::stream::Typed::declare(
            self.speaker.session(),
            self.keys.status(),
            8,
            self.trust().await?,
        )
        .await
    }

    /// Asks the status until `done` is true of it; returns that status.
    pub async fn wait_status<T: DeserializeOwned>(
        &self,
        what: &str,
        timeout: Duration,
        mut done: impl FnMut(&T) -> bool,
    ) -> Result<T, ClientError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Ok(status) = self.status::<T>().await {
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
            tokio::time::sleep(POLL).await;
        }
    }
}

impl Fleet {
    /// A handle on deployment robot `id`.
    pub fn deployer(&self, id: &str) -> Result<RoleRobot, ClientError> {
        RoleRobot::new(self, Role::Deployer, id)
    }

    /// A handle on support robot `id`.
    pub fn support(&self, id: &str) -> Result<RoleRobot, ClientError> {
        RoleRobot::new(self, Role::Support, id)
    }
}
