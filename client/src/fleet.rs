//! [`Fleet`]: a Zenoh session on one namespace; finds robots by their liveliness tokens.

use std::time::Duration;

use stinger_proto::keys::{self, RobotKeys};
use tokio::sync::mpsc;
use zenoh::sample::SampleKind;

use crate::{ClientError, Robot, ZenohOptions};

/// A robot appearing or disappearing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Presence {
    /// The robot's id.
    pub id: String,
    /// True when it appeared, false when its token went away (stopped or died).
    pub alive: bool,
}

/// A Zenoh session on one namespace of the fleet.
#[derive(Clone)]
pub struct Fleet {
    session: zenoh::Session,
    namespace: String,
}

impl Fleet {
    /// Opens a session with `options` on namespace `namespace`.
    pub async fn connect(options: &ZenohOptions, namespace: &str) -> Result<Self, ClientError> {
        keys::validate_namespace(namespace)?;
        let session = options.open().await?;
        Ok(Self {
            session,
            namespace: namespace.to_string(),
        })
    }

    /// Uses an open session (shared with other code) on namespace `namespace`.
    pub fn from_session(session: zenoh::Session, namespace: &str) -> Result<Self, ClientError> {
        keys::validate_namespace(namespace)?;
        Ok(Self {
            session,
            namespace: namespace.to_string(),
        })
    }

    /// The session.
    pub fn session(&self) -> &zenoh::Session {
        &self.session
    }

    /// The namespace.
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// The ids of the robots present now, sorted.
    pub async fn list(&self, timeout: Duration) -> Result<Vec<String>, ClientError> {
        let replies = self
            .session
            .liveliness()
            .get(keys::liveliness_all(&self.namespace))
            .timeout(timeout)
            .await
            .map_err(ClientError::zenoh)?;
        let mut ids = Vec::new();
        while let Ok(reply) = replies.recv_async().await {
            if let Ok(sample) = reply.result() {
                if let Some(id) = keys::id_from_liveliness(&self.namespace, sample.key_expr()) {
                    ids.push(id);
                }
            }
        }
        ids.sort();
        ids.dedup();
        Ok(ids)
    }

    /// A handle on robot `id` (no check that it is present: see [`Fleet::wait_for_robot`]).
    pub fn robot(&self, id: &str) -> Result<Robot, ClientError> {
        Ok(Robot::new(
            self.session.clone(),
            RobotKeys::new(&self.namespace, id)?,
        ))
    }

    /// Waits until robot `id` announces itself, then returns its handle. Its queryables are
    /// declared before its token, so commands sent after this find them.
    pub async fn wait_for_robot(&self, id: &str, timeout: Duration) -> Result<Robot, ClientError> {
        let robot = self.robot(id)?;
        self.wait_token(robot.keys().liveliness(), &format!("robot {id}"), timeout)
            .await?;
        Ok(robot)
    }

    /// Waits until the liveliness token `key` is there (`what` names it in a time-out).
    pub(crate) async fn wait_token(
        &self,
        key: String,
        what: &str,
        timeout: Duration,
    ) -> Result<(), ClientError> {
        let sub = self
            .session
            .liveliness()
            .declare_subscriber(key.clone())
            .history(true)
            .await
            .map_err(ClientError::zenoh)?;
        let wait = async {
            loop {
                match sub.recv_async().await {
                    Ok(s) if s.kind() == SampleKind::Put => return Ok(()),
                    Ok(_) => continue,
                    Err(_) => return Err(ClientError::Closed(key.clone())),
                }
            }
        };
        tokio::time::timeout(timeout, wait)
            .await
            .map_err(|_| ClientError::Timeout {
                what: format!("{what} to appear"),
                after: timeout,
            })?
    }

    /// Robots appearing and disappearing, starting with those present now.
    pub async fn presence(&self) -> Result<PresenceStream, ClientError> {
        let (tx, rx) = mpsc::unbounded_channel();
        let ns = self.namespace.clone();
        let sub = self
            .session
            .liveliness()
            .declare_subscriber(keys::liveliness_all(&self.namespace))
            .history(true)
            .callback(move |sample| {
                if let Some(id) = keys::id_from_liveliness(&ns, sample.key_expr()) {
                    let _ = tx.send(Presence {
                        id,
                        alive: sample.kind() == SampleKind::Put,
                    });
                }
            })
            .await
            .map_err(ClientError::zenoh)?;
        Ok(PresenceStream { rx, _sub: sub })
    }
}

/// Robots appearing and disappearing.
pub struct PresenceStream {
    rx: mpsc::UnboundedReceiver<Presence>,
    _sub: zenoh::pubsub::Subscriber<()>,
}

impl PresenceStream {
    /// The next change.
    pub async fn next(&mut self) -> Result<Presence, ClientError> {
        self.rx
            .recv()
            .await
            .ok_or_else(|| ClientError::Closed("liveliness".into()))
    }
}
