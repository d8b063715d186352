//! [`Peer`]: a handle on a fleet robot of any role (`{ns}/{role}/{id}/...`, `docs/fleet.md`):
//! the deployment and support robots, which follow the Stinger's conventions (command replies,
//! goals with ids, numbered events) with their own verbs and messages. The messages are the
//! caller's types (`stinger_fleet::robot` has them); this handle only carries them.

use std::time::Duration;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use stinger_proto::codec::{self, Format};
use stinger_proto::fleet::RoleKeys;
use stinger_proto::mission::GoalId;
use stinger_proto::wire::{RejectCode, Rejected};

use crate::robot::{answer_value, ask_on};
use crate::stream::EventStreamOf;
use crate::ClientError;

/// A command reply of any robot: `{"result": "accepted", "goal_id", "verb"}` or
/// `{"result": "rejected", "code", "reason"}`.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "result", rename_all = "snake_case")]
enum AnyReply {
    Accepted { goal_id: Option<GoalId> },
    Rejected { code: RejectCode, reason: String },
}

/// A handle on one fleet robot of any role.
#[derive(Clone)]
pub struct Peer {
    session: zenoh::Session,
    keys: RoleKeys,
    timeout: Duration,
}

impl Peer {
    /// A handle on the robot with `keys` over `session` (no check that it is present).
    pub fn new(session: zenoh::Session, keys: RoleKeys) -> Self {
        Self {
            session,
            keys,
            timeout: Duration::from_secs(5),
        }
    }

    /// The same robot with another query time-out (5 s by default).
    pub fn with_timeout(mut self, timeout: Duration) -> Self {
        self.timeout = timeout;
        self
    }

    /// The robot's keys.
    pub fn keys(&self) -> &RoleKeys {
        &self.keys
    }

    /// The robot's id.
    pub fn id(&self) -> &str {
        self.keys.id()
    }

    /// The latest status, decoded as `T`.
    pub async fn status<T: DeserializeOwned>(&self) -> Result<T, ClientError> {
        answer_value(ask_on(&self.session, self.keys.status(), None, self.timeout).await?)
    }

    /// Sends `args` (a map with named fields) on `cmd/{verb}`: `Ok` with the goal id of a verb
    /// that runs over time (`None` for one that acts at once), `Rejected` otherwise.
    pub async fn command<A: Serialize>(
        &self,
        verb: &str,
        args: &A,
    ) -> Result<Option<GoalId>, ClientError> {
        let payload = codec::encode(args, Format::MsgPack)?;
        let answer = ask_on(&self.session, self.keys.cmd(verb), Some(payload), self.timeout).await?;
        match answer_value::<AnyReply>(answer) {
            Ok(AnyReply::Accepted { goal_id }) => Ok(goal_id),
            Ok(AnyReply::Rejected { code, reason }) => {
                Err(ClientError::Rejected(Rejected { code, reason }))
            }
            Err(e) => Err(e),
        }
    }

    /// Events (`T`: the robot's event message), the recent history first, each once, in order.
    pub async fn events<T: DeserializeOwned + Send + 'static>(
        &self,
    ) -> Result<EventStreamOf<T>, ClientError> {
        EventStreamOf::declare(&self.session, self.keys.events()).await
    }

    /// The recent events as one answer (the publisher's cache), oldest first as sent.
    pub async fn recent_events<T: DeserializeOwned>(&self) -> Result<Vec<T>, ClientError> {
        answer_value(ask_on(&self.session, self.keys.events(), None, self.timeout).await?)
    }
}

/// An empty argument map, for verbs without arguments.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Empty {}

/// Waits until the liveliness token `key` is present (`what` names it in the time-out).
pub(crate) async fn wait_token(
    session: &zenoh::Session,
    key: String,
    what: String,
    timeout: Duration,
) -> Result<(), ClientError> {
    let sub = session
        .liveliness()
        .declare_subscriber(key.clone())
        .history(true)
        .await
        .map_err(ClientError::zenoh)?;
    let wait = async {
        loop {
            match sub.recv_async().await {
                Ok(s) if s.kind() == zenoh::sample::SampleKind::Put => return Ok(()),
                Ok(_) => continue,
                Err(_) => return Err(ClientError::Closed(key.clone())),
            }
        }
    };
    tokio::time::timeout(timeout, wait)
        .await
        .map_err(|_| ClientError::Timeout {
            what,
            after: timeout,
        })?
}

impl crate::Fleet {
    /// A handle on robot `id` of `role` (no check that it is present).
    pub fn peer(&self, role: stinger_proto::fleet::Role, id: &str) -> Result<Peer, ClientError> {
        Ok(Peer::new(
            self.session().clone(),
            RoleKeys::new(self.namespace(), role, id)?,
        ))
    }

    /// Waits until robot `id` of `role` announces itself (its token is declared after its
    /// queryables), then returns its handle.
    pub async fn wait_for_peer(
        &self,
        role: stinger_proto::fleet::Role,
        id: &str,
        timeout: Duration,
    ) -> Result<Peer, ClientError> {
        let peer = self.peer(role, id)?;
        wait_token(
            self.session(),
            peer.keys().liveliness(),
            format!("{} {id} to appear", role.name()),
            timeout,
        )
        .await?;
        Ok(peer)
    }
}
