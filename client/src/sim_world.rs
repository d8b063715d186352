//! [`SimWorld`]: the simulated world of one simulated Stinger (`{ns}/sim/stinger/{id}/...`,
//! `docs/fleet.md`): what a simulated deployment or support robot does to it physically. A
//! real robot has none of this; only an agent on the simulator backend answers, and only its
//! answers are taken (its session token, as [`crate::Robot`]'s: see [`crate::Trust`]).

use std::time::Duration;

use serde::de::DeserializeOwned;
use serde::Serialize;
use stinger_proto::codec::{self, Format};
use stinger_proto::fleet::{SimGrip, SimGripReport, SimKeys, SimPlace, SimRefill, SimWorldReport};
use stinger_proto::keys::RobotKeys;

use crate::answer::answer_value;
use crate::trust::Speaker;
use crate::ClientError;

/// A handle on one simulated Stinger's world.
#[derive(Clone)]
pub struct SimWorld {
    /// The Stinger's agent answers for its simulated world: its session is the one trusted.
    speaker: Speaker,
    keys: SimKeys,
    timeout: Duration,
}

impl SimWorld {
    /// The world of Stinger `id` in namespace `ns` (no check that it is there).
    pub fn new(session: zenoh::Session, ns: &str, id: &str) -> Result<Self, ClientError> {
        Ok(Self {
            speaker: Speaker::new(session, RobotKeys::new(ns, id)?),
            keys: SimKeys::new(ns, id)?,
            timeout: Duration::from_secs(5),
        })
    }

    /// The same world with another query time-out (5 s by default).
    pub fn with_timeout(mut self, timeout: Duration) -> Self {
        self.timeout = timeout;
        self
    }

    /// The world's keys.
    pub fn keys(&self) -> &SimKeys {
        &self.keys
    }

    async fn ask<A: Serialize, T: DeserializeOwned>(
        &self,
        key: String,
        args: &A,
    ) -> Result<T, ClientError> {
        let payload = codec::encode(args, Format::MsgPack)?;
        answer_value(self.speaker.ask(key, Some(payload), self.timeout).await?)
    }

    /// Puts the body in a new section at a pose, gripped at full load, legs stowed; the
    /// consumables carry over. Refused `wrong_phase` unless the Stinger is `stowed`.
    pub async fn place(&self, place: &SimPlace) -> Result<SimWorldReport, ClientError> {
        self.ask(self.keys.place(), place).await
    }

    /// Grips, eases, releases or only reports the world's grip on the body.
    pub async fn grip(&self, grip: SimGrip) -> Result<SimGripReport, ClientError> {
        self.ask(self.keys.grip(), &grip).await
    }

    /// Refills or swaps consumables in the world.
    pub async fn refill(&self, refill: &SimRefill) -> Result<SimWorldReport, ClientError> {
        self.ask(self.keys.refill(), refill).await
    }
}
