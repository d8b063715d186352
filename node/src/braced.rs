//! [`BracedWatch`]: the braced Stingers a mobile robot drives past none of
//! (`stinger_proto::zone::braced`). It follows every Stinger's braced token; a token that comes
//! is a block at once; one that goes frees the lane only when the Stinger's own status says its
//! legs are in (or says it stands elsewhere): a Stinger that does not answer (its agent dead,
//! its link down) stays a block, `unconfirmed`, and is asked again every [`ASK_AGAIN`].

use std::collections::BTreeMap;
use std::time::Duration;

use stinger_client::Fleet;
use stinger_proto::zone::braced::{blocking_at, every_braced, parse_braced, station_mm, Block};
use tokio::sync::mpsc;

/// How long a Stinger's status may take to answer whether its legs are in.
const ASK_TIMEOUT: Duration = Duration::from_secs(1);

/// How often a Stinger whose token went without its status saying its legs are in is asked
/// again.
const ASK_AGAIN: Duration = Duration::from_secs(2);

/// Where the watch's list of blocks goes, whole, at every change.
pub type Blocks = Box<dyn Fn(Vec<Block>) + Send + Sync>;

/// What the token subscriber saw.
enum Seen {
    Came(String, f64),
    Went(String, f64),
}

/// Follows the braced Stingers of a namespace for one robot.
pub struct BracedWatch {
    _subscriber: zenoh::pubsub::Subscriber<()>,
    task: tokio::task::JoinHandle<()>,
}

impl BracedWatch {
    /// Starts following the braced tokens of namespace `ns` on `session`; every change of the
    /// list goes to `blocks`.
    pub async fn start(
        session: &zenoh::Session,
        ns: &str,
        blocks: Blocks,
    ) -> Result<BracedWatch, crate::ServiceError> {
        let (tx, rx) = mpsc::unbounded_channel();
        let prefix = ns.to_string();
        let subscriber = session
            .liveliness()
            .declare_subscriber(every_braced(ns))
            .history(true)
            .callback(move |sample: zenoh::sample::Sample| {
                let Some((id, at)) = parse_braced(&prefix, sample.key_expr().as_str()) else {
                    return;
                };
                let seen = match sample.kind() {
                    zenoh::sample::SampleKind::Put => Seen::Came(id.to_string(), at),
                    zenoh::sample::SampleKind::Delete => Seen::Went(id.to_string(), at),
                };
                let _ = tx.send(seen);
            })
            .await
            .map_err(crate::ServiceError::zenoh)?;
        let fleet = Fleet::from_session(session.clone(), ns).map_err(crate::ServiceError::zenoh)?;
        let task = tokio::spawn(follow(fleet, rx, blocks));
        Ok(BracedWatch {
            _subscriber: subscriber,
            task,
        })
    }
}

impl Drop for BracedWatch {
    fn drop(&mut self) {
        self.task.abort();
    }
}

async fn follow(fleet: Fleet, mut rx: mpsc::UnboundedReceiver<Seen>, blocks: Blocks) {
    let mut known: BTreeMap<String, Block> = BTreeMap::new();
    let mut ask = tokio::time::interval(ASK_AGAIN);
    ask.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        let before = known.clone();
        tokio::select! {
            seen = rx.recv() => match seen {
                Some(Seen::Came(id, at)) => {
                    known.insert(id.clone(), Block { stinger: id, station_m: at, unconfirmed: false });
                }
                Some(Seen::Went(id, at)) => {
                    // A token for another station came first (the Stinger moved): this one's
                    // going says nothing.
                    if known.get(&id).is_some_and(|b| station_mm(b.station_m) == station_mm(at)) {
                        let legs_in = legs_in(&fleet, &id, at).await;
                        if legs_in {
                            known.remove(&id);
                        } else if let Some(b) = known.get_mut(&id) {
                            b.unconfirmed = true;
                        }
                    }
                }
                None => return,
            },
            _ = ask.tick() => {
                let waiting: Vec<(String, f64)> = known
                    .values()
                    .filter(|b| b.unconfirmed)
                    .map(|b| (b.stinger.clone(), b.station_m))
                    .collect();
                for (id, at) in waiting {
                    let still = known.get(&id).is_some_and(|b| b.unconfirmed);
                    if still && legs_in(&fleet, &id, at).await {
                        known.remove(&id);
                    }
                }
            }
        }
        if known != before {
            blocks(known.values().cloned().collect());
        }
    }
}

/// True when Stinger `id`'s own status says it no longer blocks the lane at `at` (its legs
/// in, or it stands elsewhere); false when it does, or does not answer.
async fn legs_in(fleet: &Fleet, id: &str, at: f64) -> bool {
    let Ok(robot) = fleet.robot(id) else {
        return false;
    };
    match robot.with_timeout(ASK_TIMEOUT).status().await {
        Ok(s) => {
            blocking_at(s.phase, s.station_m).is_none_or(|now| station_mm(now) != station_mm(at))
        }
        Err(e) => {
            tracing::debug!("braced stinger/{id} at {at} m: its status: {e}");
            false
        }
    }
}
