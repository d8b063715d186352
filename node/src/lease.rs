//! [`LeaseKeeper`]: a fleet robot's zone leases on the network (`docs/fleet.md`, "Zone
//! leases"). A lease is a liveliness token of the robot's own session,
//! `{ns}/{role}/{id}/lease/{zone}`: it goes when the robot's session goes (a robot that dies
//! lets its zones go), and a session that reconnects declares it again (a router restarted).
//!
//! A claim is all or nothing: the keeper reads every lease of the namespace; while another
//! robot holds one of the zones it waits (up to the claim's bound, then refuses naming the
//! holder); when none does it declares its tokens and reads again, and if another robot
//! declared one of them meanwhile it withdraws its new tokens and tries again after a random
//! pause. Of two robots declaring at once at least one reads the other's token (each declares
//! before it reads, and a link keeps its order), so two never both keep a zone; both may
//! withdraw, and their random pauses part them. A keeper that sees no router or peer, or has
//! seen one for less than [`SETTLE`], claims nothing: after a router's restart the others'
//! tokens are back only once their sessions have reconnected.

use std::collections::{BTreeMap, VecDeque};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use stinger_proto::zone::lease::{every_lease, lease_key, parse_lease, LeaseAnswer, LeaseRequest};
use tokio::sync::mpsc;
use zenoh::liveliness::LivelinessToken;

/// How long a keeper must have seen a router or peer before it claims: longer than the
/// others take to reconnect after a router's restart (Zenoh's connect retry grows to 4 s).
pub const SETTLE: Duration = Duration::from_secs(5);

/// How often a waiting claim reads the leases again.
const POLL: Duration = Duration::from_millis(100);

/// How long one read of the leases may take.
const READ_TIMEOUT: Duration = Duration::from_secs(2);

/// How a keeper's answers reach its robot's model.
pub type Answer = Box<dyn Fn(LeaseAnswer) + Send + Sync>;

/// The leases of one robot.
pub struct LeaseKeeper {
    session: zenoh::Session,
    ns: String,
    /// The robot's liveliness token key, `{ns}/{role}/{id}`.
    robot_token: String,
    /// `{role}/{id}`, as lease keys name their holder.
    me: String,
    time_scale: f64,
    held: BTreeMap<String, LivelinessToken>,
    /// When a router or peer was first seen since the last time none was (`None`: none now).
    linked_since: Arc<Mutex<Option<Instant>>>,
    rng: u64,
}

impl LeaseKeeper {
    /// Starts the keeper of the robot whose liveliness token is `robot_token` (in namespace
    /// `ns`), whose model runs `time_scale` times faster than the wall clock; returns where
    /// its requests go. It ends when that sender is dropped (its tokens with it).
    pub fn spawn(
        session: zenoh::Session,
        ns: &str,
        robot_token: &str,
        time_scale: f64,
        answer: Answer,
    ) -> mpsc::UnboundedSender<LeaseRequest> {
        let (tx, rx) = mpsc::unbounded_channel();
        let me = robot_token
            .strip_prefix(ns)
            .and_then(|r| r.strip_prefix('/'))
            .unwrap_or(robot_token)
            .to_string();
        let linked_since = Arc::new(Mutex::new(None));
        let seed = robot_token.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
        let keeper = LeaseKeeper {
            session: session.clone(),
            ns: ns.to_string(),
            robot_token: robot_token.to_string(),
            me,
            time_scale: time_scale.max(1e-6),
            held: BTreeMap::new(),
            linked_since: linked_since.clone(),
            rng: seed | 1,
        };
        let watch = tokio::spawn(watch_links(session, linked_since));
        tokio::spawn(async move {
            keeper.run(rx, answer).await;
            watch.abort();
        });
        tx
    }

    async fn run(mut self, mut rx: mpsc::UnboundedReceiver<LeaseRequest>, answer: Answer) {
        let mut pending = VecDeque::new();
        loop {
            let request = match pending.pop_front() {
                Some(r) => r,
                None => match rx.recv().await {
                    Some(r) => r,
                    None => break,
                },
            };
            match request {
                LeaseRequest::Release { zones } => self.release(&zones).await,
                LeaseRequest::Claim {
                    token,
                    zones,
                    wait_s,
                } => {
                    let result = self.claim(&zones, wait_s, &mut rx, &mut pending).await;
                    answer(LeaseAnswer { token, result });
                }
            }
        }
        let zones: Vec<String> = self.held.keys().cloned().collect();
        self.release(&zones).await;
    }

    /// Holds every one of `zones` or none, waiting up to `wait_s` of model time.
    async fn claim(
        &mut self,
        zones: &[String],
        wait_s: f64,
        rx: &mut mpsc::UnboundedReceiver<LeaseRequest>,
        pending: &mut VecDeque<LeaseRequest>,
    ) -> Result<(), String> {
        let wall = Duration::try_from_secs_f64(wait_s.max(0.0) / self.time_scale)
            .unwrap_or(Duration::from_secs(86_400));
        let deadline = Instant::now() + wall;
        loop {
            // What came meanwhile: a release now; a newer claim means this one was given up.
            while let Ok(r) = rx.try_recv() {
                match r {
                    LeaseRequest::Release { zones } => self.release(&zones).await,
                    newer @ LeaseRequest::Claim { .. } => {
                        pending.push_back(newer);
                        return Err("given up for a newer claim".into());
                    }
                }
            }
            let why = match self.try_once(zones).await {
                Ok(()) => return Ok(()),
                Err(why) => why,
            };
            let now = Instant::now();
            if now >= deadline {
                return Err(format!("{why} (waited {wait_s:.0} s)"));
            }
            tokio::time::sleep(POLL.min(deadline - now)).await;
        }
    }

    /// One try: the zones held now, or why not.
    async fn try_once(&mut self, zones: &[String]) -> Result<(), String> {
        let settled = self
            .linked_since
            .lock()
            .ok()
            .and_then(|s| *s)
            .is_some_and(|since| since.elapsed() >= SETTLE);
        if !settled {
            return Err("no router or peer reachable long enough to read the leases".into());
        }
        if let Some((zone, by)) = self.other_holder(zones).await? {
            return Err(format!("{zone} held by {by}"));
        }
        let mut new = Vec::new();
        let missing: Vec<&String> = zones
            .iter()
            .filter(|z| !self.held.contains_key(*z))
            .collect();
        for z in missing {
            let key = lease_key(&self.robot_token, z);
            match self.session.liveliness().declare_token(key).await {
                Ok(t) => {
                    self.held.insert(z.clone(), t);
                    new.push(z.clone());
                }
                Err(e) => {
                    self.release(&new).await;
                    return Err(format!("lease {z} not declared: {e}"));
                }
            }
        }
        match self.other_holder(zones).await {
            Ok(None) => Ok(()),
            other => {
                // Another robot declared at the same moment: withdraw and try again later.
                self.release(&new).await;
                let pause = Duration::from_millis(20 + self.next_random() % 200);
                tokio::time::sleep(pause).await;
                match other {
                    Ok(Some((zone, by))) => Err(format!("{zone} held by {by}")),
                    Err(e) => Err(e),
                    Ok(None) => Err("withdrawn".into()),
                }
            }
        }
    }

    /// The first of `zones` another robot holds, and who.
    async fn other_holder(&self, zones: &[String]) -> Result<Option<(String, String)>, String> {
        let replies = self
            .session
            .liveliness()
            .get(every_lease(&self.ns))
            .timeout(READ_TIMEOUT)
            .await
            .map_err(|e| format!("leases not readable: {e}"))?;
        let mut found = None;
        while let Ok(reply) = replies.recv_async().await {
            let Ok(sample) = reply.result() else {
                continue;
            };
            let key = sample.key_expr().as_str();
            if let Some((holder, zone)) = parse_lease(&self.ns, key) {
                if holder != self.me && zones.iter().any(|z| z == zone) && found.is_none() {
                    found = Some((zone.to_string(), holder.to_string()));
                }
            }
        }
        Ok(found)
    }

    async fn release(&mut self, zones: &[String]) {
        for z in zones {
            if let Some(t) = self.held.remove(z) {
                if let Err(e) = t.undeclare().await {
                    tracing::warn!("{}: lease {z} not undeclared: {e}", self.me);
                }
            }
        }
    }

    fn next_random(&mut self) -> u64 {
        // xorshift64: a pause that differs between robots and between tries is all it needs.
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        self.rng
    }
}

/// Keeps `since` at the moment a router or peer was first seen since none was.
async fn watch_links(session: zenoh::Session, since: Arc<Mutex<Option<Instant>>>) {
    loop {
        let linked = session.info().routers_zid().await.next().is_some()
            || session.info().peers_zid().await.next().is_some();
        if let Ok(mut s) = since.lock() {
            match (linked, *s) {
                (true, None) => *s = Some(Instant::now()),
                (false, Some(_)) => *s = None,
                _ => {}
            }
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}
