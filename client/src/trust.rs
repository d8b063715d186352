//! [`Trust`]: which Zenoh session speaks for a robot. The agent declares a liveliness token
//! `{ns}/stinger/{id}/session/{zid}` beside its presence token; the client takes replies (by
//! their replier id) and samples (by their source id) only from that session, and says so when
//! anything else answers or publishes on the robot's keys.
//!
//! What this adds and what it does not: in secure mode (`docs/security.md`) the access-control
//! lists let only the robot's certificate declare tokens, queryables and publications under
//! its keys, so the session token is the robot's own and this check is a second wall. On a
//! plain network anyone can declare a token or set a source id: there the first session seen
//! is trusted until its token goes away (trust on first use), and two claims at once trust
//! neither, so a forger can deny service but not be believed.

use std::collections::BTreeSet;
use std::sync::{Arc, Mutex};

use stinger_proto::keys::RobotKeys;
use zenoh::sample::{Sample, SampleKind};
use zenoh::session::ZenohId;

use crate::ClientError;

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
    keys: RobotKeys,
    claims: Arc<Mutex<Claims>>,
    _sub: zenoh::pubsub::Subscriber<()>,
}

fn zid_of(keys: &RobotKeys, key: &str) -> Option<ZenohId> {
    keys.zid_of_session(key)?.parse().ok()
}

impl Trust {
    /// Follows robot `keys`' session tokens on `session`: the ones present now, then changes.
    pub async fn follow(session: &zenoh::Session, keys: RobotKeys) -> Result<Self, ClientError> {
        let claims = Arc::new(Mutex::new(Claims::default()));
        // With history: the tokens present now come first, as puts.
        let sub = session
            .liveliness()
            .declare_subscriber(keys.sessions())
            .history(true)
            .callback({
                let (claims, keys) = (claims.clone(), keys.clone());
                move |sample: Sample| {
                    let Some(zid) = zid_of(&keys, sample.key_expr().as_str()) else {
                        return;
                    };
                    let Ok(mut c) = claims.lock() else { return };
                    match sample.kind() {
                        SampleKind::Put => c.put(zid, keys.id()),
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
                if let Some(zid) = zid_of(&self.keys, sample.key_expr().as_str()) {
                    present.insert(zid);
                }
            }
        }
        let mut c = self.lock()?;
        for zid in present {
            c.put(zid, self.keys.id());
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
        match c.trusted {
            Some(zid) => Ok(zid),
            None if c.others.is_empty() => Err(ClientError::Untrusted {
                key: self.keys.sessions(),
                detail: format!(
                    "robot {} announces no session (not up, or an agent without session tokens)",
                    self.keys.id()
                ),
            }),
            None => Err(ClientError::Untrusted {
                key: self.keys.sessions(),
                detail: format!(
                    "{} sessions claim to be robot {} ({}); trusting none",
                    c.others.len(),
                    self.keys.id(),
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
                self.keys.id(),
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
