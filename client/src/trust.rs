//! [`Trust`]: which Zenoh session speaks for a robot. Every robot's service (the Stinger's
//! agent, the deployment and support robots) declares a liveliness token
//! `{liveliness}/session/{zid}` beside its presence token `{liveliness}` (`{ns}/stinger/{id}`,
//! `{ns}/deployer/{id}`, ...); the client takes replies (by their replier id) and samples (by
//! their source id) only from that session, and says so when anything else answers or
//! publishes on the robot's keys. [`Speaker`] is that check as the handles use it.
//!
//! What this adds and what it does not: in secure mode (`docs/security.md`) the access-control
//! lists let only the robot's certificate declare tokens, queryables and publications under
//! its keys, so the session token is the robot's own and this check is a second wall. On a
//! plain network anyone can declare a token or set a source id: there the first session seen
//! is trusted until its token goes away (trust on first use), and two claims at once trust
//! neither, so a forger can deny service but not be believed.

use std::collections::BTreeSet;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use stinger_proto::codec::Format;
use stinger_proto::fleet::RoleKeys;
use stinger_proto::keys::RobotKeys;
use zenoh::bytes::Encoding;
use zenoh::query::ConsolidationMode;
use zenoh::sample::{Sample, SampleKind};
use zenoh::session::ZenohId;

use crate::answer::Answer;
use crate::ClientError;

/// How long [`Speaker::session_id`] waits for the robot's session token before giving up.
const SESSION_WAIT: Duration = Duration::from_secs(1);

/// How many times [`Speaker::read`] asks when the answer comes back empty at once.
const READ_ATTEMPTS: u32 = 4;
/// The pause before a read is asked again (a client reconnects within milliseconds).
const READ_RETRY_PAUSE: Duration = Duration::from_millis(150);

/// Whose session tokens a [`Trust`] follows: a robot's presence token (`{ns}/stinger/s1`,
/// `{ns}/deployer/d1`) and the name used in messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionKeys {
    liveliness: String,
    name: String,
}

impl SessionKeys {
    /// Every session token of the robot (normally one): `{liveliness}/session/*`.
    pub fn sessions(&self) -> String {
        format!("{}/session/*", self.liveliness)
    }

    /// The robot's name in messages (`s1`, `deployer d1`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The session id named by a session token key of this robot, or `None` for another key.
    fn zid_of(&self, key: &str) -> Option<ZenohId> {
        key.strip_prefix(&self.liveliness)?
            .strip_prefix("/session/")
            .filter(|z| !z.is_empty() && z.chars().all(|c| c.is_ascii_hexdigit()))?
            .parse()
            .ok()
    }
}

impl From<RobotKeys> for SessionKeys {
    fn from(keys: RobotKeys) -> Self {
        Self {
            liveliness: keys.liveliness(),
            name: keys.id().to_string(),
        }
    }
}

impl From<&RoleKeys> for SessionKeys {
    fn from(keys: &RoleKeys) -> Self {
        Self {
            liveliness: keys.liveliness(),
            name: format!("{} {}", keys.role().name(), keys.id()),
        }
    }
}

/// The sessions claiming a robot: the one trusted, and the others seen. Claims seen before
/// the first use are weighed together (one: trusted; several: none); after that, the first
/// claim while none is trusted is (trust on first use).
#[derive(Debug, Default)]
struct Claims {
    trusted: Option<ZenohId>,
    /// The trusted session whose token went, until another is trusted: a robot cut off the
    /// network and back keeps its session, and what it missed (recovered from its history) may
    /// arrive before its token does.
    lapsed: Option<ZenohId>,
    others: BTreeSet<ZenohId>,
    /// True once the claims seen at the start were weighed.
    settled: bool,
    /// Foreign sources already reported (one warning each).
    reported: BTreeSet<String>,
}

impl Claims {
    fn put(&mut self, zid: ZenohId, id: &str) {
        if !self.settled {
            self.others.insert(zid);
            return;
        }
        match self.trusted {
            None if self.others.is_empty() => self.trusted = Some(zid),
            Some(t) if t == zid => {}
            _ => {
                if self.others.insert(zid) {
                    tracing::warn!(
                        "another session ({zid}) claims to be robot {id}; trusting {}",
                        self.trusted
                            .map(|t| t.to_string())
                            .unwrap_or_else(|| "none".into())
                    );
                }
            }
        }
    }

    fn delete(&mut self, zid: ZenohId) {
        if self.trusted == Some(zid) {
            self.trusted = None;
            self.lapsed = Some(zid);
        } else if self.others.remove(&zid)
            && self.settled
            && self.trusted.is_none()
            && self.others.len() == 1
        {
            // A competing claim went away and one is left: the robot's new session (its old
            // one went first, or that removal would not have come here).
            self.trusted = self.others.pop_first();
        }
    }

    /// Weighs the claims seen so far, once: a single one is trusted, several trust none.
    fn settle(&mut self) {
        if self.settled || self.others.is_empty() {
            return;
        }
        self.settled = true;
        if self.others.len() == 1 {
            self.trusted = self.others.pop_first();
        }
    }
}

/// The session trusted to speak for one robot, kept up to date from its session tokens.
pub struct Trust {
    keys: SessionKeys,
    claims: Arc<Mutex<Claims>>,
    _sub: zenoh::pubsub::Subscriber<()>,
}

impl Trust {
    /// Follows robot `keys`' session tokens on `session`: the ones present now, then changes.
    pub async fn follow(
        session: &zenoh::Session,
        keys: impl Into<SessionKeys>,
    ) -> Result<Self, ClientError> {
        let keys: SessionKeys = keys.into();
        let claims = Arc::new(Mutex::new(Claims::default()));
        // With history: the tokens present now come first, as puts.
        let sub = session
            .liveliness()
            .declare_subscriber(keys.sessions())
            .history(true)
            .callback({
                let (claims, keys) = (claims.clone(), keys.clone());
                move |sample: Sample| {
                    let Some(zid) = keys.zid_of(sample.key_expr().as_str()) else {
                        return;
                    };
                    let Ok(mut c) = claims.lock() else { return };
                    match sample.kind() {
                        SampleKind::Put => c.put(zid, keys.name()),
                        SampleKind::Delete => c.delete(zid),
                    }
                }
            })
            .await
            .map_err(ClientError::zenoh)?;
        let trust = Self {
            keys,
            claims,
            _sub: sub,
        };
        trust.refresh(session).await?;
        Ok(trust)
    }

    /// Asks for the session tokens present now, as claims (an empty answer removes none: only
    /// a token's going away does).
    pub async fn refresh(&self, session: &zenoh::Session) -> Result<(), ClientError> {
        let replies = session
            .liveliness()
            .get(self.keys.sessions())
            .await
            .map_err(ClientError::zenoh)?;
        let mut present = BTreeSet::new();
        while let Ok(reply) = replies.recv_async().await {
            if let Ok(sample) = reply.result() {
                if let Some(zid) = self.keys.zid_of(sample.key_expr().as_str()) {
                    present.insert(zid);
                }
            }
        }
        let mut c = self.lock()?;
        for zid in present {
            c.put(zid, self.keys.name());
        }
        Ok(())
    }

    fn lock(&self) -> Result<std::sync::MutexGuard<'_, Claims>, ClientError> {
        self.claims
            .lock()
            .map_err(|_| ClientError::Protocol("trust state poisoned".into()))
    }

    /// The session trusted now, or why there is none.
    pub fn trusted(&self) -> Result<ZenohId, ClientError> {
        let mut c = self.lock()?;
        c.settle();
        match (c.trusted, c.lapsed) {
            (Some(zid), _) => Ok(zid),
            // Its token went with a link (a router restarting, a cut network) and no other
            // session claims the robot: still its session, until it comes back or another does.
            (None, Some(lapsed)) if c.others.is_empty() => Ok(lapsed),
            (None, _) if c.others.is_empty() => Err(ClientError::Untrusted {
                key: self.keys.sessions(),
                detail: format!(
                    "robot {} announces no session (not up, or an agent without session tokens)",
                    self.keys.name()
                ),
            }),
            (None, _) => Err(ClientError::Untrusted {
                key: self.keys.sessions(),
                detail: format!(
                    "{} sessions claim to be robot {} ({}); trusting none",
                    c.others.len(),
                    self.keys.name(),
                    c.others
                        .iter()
                        .map(ZenohId::to_string)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }),
        }
    }

    /// True when `from` is the trusted session; otherwise false, with one warning per
    /// foreign source and key.
    pub fn accepts(&self, from: Option<ZenohId>, key: &str) -> bool {
        let Ok(mut c) = self.claims.lock() else {
            return false;
        };
        if from.is_some() && from == c.trusted {
            return true;
        }
        if from.is_some() && c.trusted.is_none() && from == c.lapsed {
            return true;
        }
        let who = from.map_or_else(|| "an unnamed source".to_string(), |z| z.to_string());
        if c.reported.insert(format!("{who} {key}")) {
            tracing::warn!(
                "ignoring {key} from {who}: not robot {}'s session ({})",
                self.keys.name(),
                c.trusted
                    .map(|t| t.to_string())
                    .unwrap_or_else(|| "none known".into())
            );
        }
        false
    }

    /// True when sample `sample` comes from the trusted session (by its source id).
    pub fn accepts_sample(&self, sample: &Sample) -> bool {
        let from = sample.source_info().map(|s| s.source_id().zid());
        self.accepts(from, sample.key_expr().as_str())
    }
}

/// A robot's handle's side of [`Trust`]: the session it asks on, whose tokens to follow, and
/// the [`Trust`] made on first use (clones share it). [`crate::Robot`] and
/// [`crate::RoleRobot`] ask through it.
#[derive(Clone)]
pub(crate) struct Speaker {
    session: zenoh::Session,
    keys: SessionKeys,
    trust: Arc<tokio::sync::OnceCell<Arc<Trust>>>,
}

impl Speaker {
    /// The robot of `keys` seen from `session`; nothing is asked yet.
    pub(crate) fn new(session: zenoh::Session, keys: impl Into<SessionKeys>) -> Self {
        Self {
            session,
            keys: keys.into(),
            trust: Arc::default(),
        }
    }

    /// The session asked on.
    pub(crate) fn session(&self) -> &zenoh::Session {
        &self.session
    }

    /// Which session speaks for the robot (followed from its session tokens once asked).
    pub(crate) async fn trust(&self) -> Result<Arc<Trust>, ClientError> {
        self.trust
            .get_or_try_init(|| async {
                Trust::follow(&self.session, self.keys.clone())
                    .await
                    .map(Arc::new)
            })
            .await
            .cloned()
    }

    /// The robot's own session id now; if none is known yet, asks again for up to a second
    /// (the tokens may still be on their way).
    pub(crate) async fn session_id(&self) -> Result<ZenohId, ClientError> {
        let trust = self.trust().await?;
        let deadline = Instant::now() + SESSION_WAIT;
        loop {
            match trust.trusted() {
                Ok(zid) => return Ok(zid),
                Err(e) if Instant::now() >= deadline => return Err(e),
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    trust.refresh(&self.session).await?;
                }
            }
        }
    }

    /// A read (a query that changes nothing: status, config, events, workspace): as
    /// [`Speaker::ask`], but asked again (up to [`READ_ATTEMPTS`] times) when no reply came and
    /// the query ended well before its time-out. That is a link that went down under the query,
    /// not a silent robot (a router restarting, a radio link lost; Zenoh 1.10's `tls/` link,
    /// which secure mode no longer uses, dropped under load: docs/security.md "Why QUIC"); the
    /// client reconnects at once. Commands are never asked again: their effect may have happened.
    pub(crate) async fn read(
        &self,
        key: String,
        payload: Option<Vec<u8>>,
        timeout: Duration,
    ) -> Result<Answer, ClientError> {
        let mut attempt = 1;
        loop {
            let asked = Instant::now();
            match self.ask(key.clone(), payload.clone(), timeout).await {
                Err(ClientError::NoReply { .. })
                    if attempt < READ_ATTEMPTS && asked.elapsed() < timeout / 2 =>
                {
                    tracing::debug!(%key, attempt, "empty answer at once: asked again");
                    attempt += 1;
                    tokio::time::sleep(READ_RETRY_PAUSE).await;
                }
                other => return other,
            }
        }
    }

    /// One query; the first reply from the robot's own session. Replies from any other
    /// session are dropped with a warning; if only such replies came, `Untrusted`.
    pub(crate) async fn ask(
        &self,
        key: String,
        payload: Option<Vec<u8>>,
        timeout: Duration,
    ) -> Result<Answer, ClientError> {
        let mut trusted = self.session_id().await?;
        let trust = self.trust().await?;
        // Every reply as it comes (no consolidation): a forged one must not hide the robot's.
        let mut get = self
            .session
            .get(key.clone())
            .consolidation(ConsolidationMode::None)
            .timeout(timeout);
        if let Some(bytes) = payload {
            get = get
                .payload(bytes)
                .encoding(Encoding::from(Format::MsgPack.encoding()));
        }
        let replies = get.await.map_err(ClientError::zenoh)?;
        let mut foreign = Vec::new();
        while let Ok(reply) = replies.recv_async().await {
            let from = reply.replier_id().map(|id| id.zid());
            tracing::debug!(%key, ?from, %trusted, ok = reply.result().is_ok(), "reply");
            if from != Some(trusted) {
                // The robot may have restarted since: its new session is the one to trust.
                trust.refresh(&self.session).await?;
                trusted = trust.trusted().unwrap_or(trusted);
            }
            if !trust.accepts(from, &key) {
                foreign.push(from.map_or_else(|| "an unnamed replier".into(), |z| z.to_string()));
                continue;
            }
            return Ok(Answer::of(&reply));
        }
        tracing::debug!(%key, ?foreign, "no trusted reply");
        if foreign.is_empty() {
            Err(ClientError::NoReply { key })
        } else {
            Err(ClientError::Untrusted {
                key,
                detail: format!(
                    "only {} answered, not robot {}'s session {trusted}",
                    foreign.join(", "),
                    self.keys.name()
                ),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zid(s: &str) -> ZenohId {
        s.parse().unwrap()
    }

    #[test]
    fn the_first_claim_is_trusted_until_it_goes_and_a_second_is_not() {
        let mut c = Claims::default();
        c.put(zid("a1"), "s1");
        c.settle();
        c.put(zid("b2"), "s1");
        assert_eq!(c.trusted, Some(zid("a1")));
        assert!(c.others.contains(&zid("b2")));
        // The robot restarts: its old session goes, the forger is not promoted, the new
        // session is trusted once the forger is gone too.
        c.delete(zid("a1"));
        assert_eq!(c.trusted, None);
        c.put(zid("c3"), "s1");
        assert_eq!(c.trusted, None);
        c.delete(zid("b2"));
        assert_eq!(c.trusted, Some(zid("c3")));
    }

    #[test]
    fn a_session_cut_off_and_back_is_heard_before_its_token_returns_but_not_beside_another() {
        let mut c = Claims::default();
        c.put(zid("a1"), "s1");
        c.settle();
        c.delete(zid("a1"));
        assert_eq!((c.trusted, c.lapsed), (None, Some(zid("a1"))));
        c.put(zid("a1"), "s1");
        assert_eq!(c.trusted, Some(zid("a1")));
        // Another session trusted after it: the lapsed one no longer counts.
        c.delete(zid("a1"));
        c.put(zid("c3"), "s1");
        assert_eq!(c.trusted, Some(zid("c3")));
        assert_ne!(c.trusted, c.lapsed);
    }

    #[test]
    fn session_tokens_are_read_for_any_role() {
        let s1: SessionKeys = RobotKeys::new("fleet", "s1").unwrap().into();
        assert_eq!(s1.sessions(), "fleet/stinger/s1/session/*");
        assert_eq!(
            s1.zid_of("fleet/stinger/s1/session/a1b2"),
            Some(zid("a1b2"))
        );
        assert_eq!(s1.zid_of("fleet/stinger/s10/session/a1b2"), None);
        assert_eq!(s1.zid_of("fleet/stinger/s1/session/x*"), None);
        let d1 = RoleKeys::new("fleet", stinger_proto::fleet::Role::Deployer, "d1").unwrap();
        let d1 = SessionKeys::from(&d1);
        assert_eq!(d1.sessions(), "fleet/deployer/d1/session/*");
        assert_eq!(d1.zid_of("fleet/deployer/d1/session/c3"), Some(zid("c3")));
        assert_eq!(d1.zid_of("fleet/stinger/d1/session/c3"), None);
        assert_eq!(d1.name(), "deployer d1");
    }

    #[test]
    fn two_claims_seen_at_the_start_trust_neither_until_one_goes() {
        let mut c = Claims::default();
        c.put(zid("a1"), "s1");
        c.put(zid("b2"), "s1");
        c.settle();
        assert_eq!(c.trusted, None);
        assert_eq!(c.others.len(), 2);
        c.delete(zid("b2"));
        assert_eq!(c.trusted, Some(zid("a1")));
        // Nothing seen yet settles nothing: the first claim to come is weighed then.
        let mut empty = Claims::default();
        empty.settle();
        assert!(!empty.settled);
        empty.put(zid("a1"), "s1");
        empty.settle();
        assert_eq!(empty.trusted, Some(zid("a1")));
    }
}
