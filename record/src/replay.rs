//! [`replay`]: publishes a recording back onto Zenoh under the recorded keys (or another
//! namespace), with the recorded timing (scaled by a speed), so `stingerctl watch`, a Python
//! script or zenoh-cli see a recorded mission as if live.
//!
//! Each recorded robot gets its liveliness token and a session token naming the replaying
//! session (`docs/zenoh-interface.md`), so `stinger-client`'s trust takes the replayed samples as
//! the robot's. Samples go out as MessagePack (the wire's encoding); events through zenoh-ext's
//! advanced publisher (history for late joiners, miss detection), as the robots publish them.
//! Only channels that hold a Zenoh key's samples are published; the scene's are not.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;
use std::time::Duration;

use stinger_proto::codec::Format;
use zenoh::bytes::Encoding;
use zenoh::liveliness::LivelinessToken;
use zenoh::sample::SourceInfo;
use zenoh_ext::{AdvancedPublisher, AdvancedPublisherBuilderExt, CacheConfig, MissDetectionConfig};

use crate::file::{META_NAMESPACE, META_RELATIVE_KEY};
use crate::topics::{MessageKind, Topic};
use crate::RecordError;

/// The fastest replay allowed.
pub const MAX_SPEED: f64 = 1000.0;

/// How to replay.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// Publish under this namespace instead of the recorded one.
    pub namespace: Option<String>,
    /// How many times faster than recorded (1: the original timing).
    pub speed: f64,
    /// Seconds between announcing the robots and the first message, for subscribers that wait
    /// for a robot's token before they subscribe.
    pub lead_s: f64,
    /// Events kept for late joiners by each events publisher.
    pub event_history: usize,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            namespace: None,
            speed: 1.0,
            lead_s: 1.0,
            event_history: 4096,
        }
    }
}

/// What a replay did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayReport {
    /// Messages published.
    pub published: u64,
    /// Recorded time they spanned, seconds.
    pub recorded_s: f64,
    /// Wall time the publishing took, seconds (`lead_s` not counted).
    pub wall_s: f64,
    /// Robots announced (`role/id`).
    pub robots: Vec<String>,
}

enum Out {
    Plain(zenoh::pubsub::Publisher<'static>, u32),
    Events(AdvancedPublisher<'static>),
}

fn mcap_err(path: &Path, e: impl std::fmt::Display) -> RecordError {
    RecordError::Mcap {
        path: path.display().to_string(),
        detail: e.to_string(),
    }
}

/// Checks the options; a clear error naming the field otherwise.
fn check(options: &ReplayOptions) -> Result<(), RecordError> {
    if !(options.speed.is_finite() && options.speed > 0.0 && options.speed <= MAX_SPEED) {
        return Err(RecordError::OutOfRange {
            field: "speed",
            value: options.speed.to_string(),
            allowed: format!("allowed (0, {MAX_SPEED}]"),
        });
    }
    if !(options.lead_s.is_finite() && (0.0..=60.0).contains(&options.lead_s)) {
        return Err(RecordError::OutOfRange {
            field: "lead_s",
            value: options.lead_s.to_string(),
            allowed: "allowed [0, 60]".into(),
        });
    }
    if let Some(ns) = &options.namespace {
        stinger_proto::keys::validate_namespace(ns).map_err(|e| RecordError::OutOfRange {
            field: "namespace",
            value: ns.clone(),
            allowed: e.to_string(),
        })?;
    }
    Ok(())
}

/// Publishes the recording `path` on `session`; returns once every message went out.
pub async fn replay(
    session: &zenoh::Session,
    path: &Path,
    options: &ReplayOptions,
) -> Result<ReplayReport, RecordError> {
    check(options)?;
    let bytes = std::fs::read(path).map_err(|source| RecordError::Io {
        path: path.display().to_string(),
        source,
    })?;
    // The channels to publish: key (in the target namespace) per channel id.
    let mut keys: HashMap<u16, (String, MessageKind)> = HashMap::new();
    let mut robots = BTreeSet::new();
    let mut first: Option<u64> = None;
    let mut last = 0u64;
    for message in mcap::MessageStream::new(&bytes).map_err(|e| mcap_err(path, e))? {
        let message = message.map_err(|e| mcap_err(path, e))?;
        let ch = &message.channel;
        if keys.contains_key(&ch.id) {
            last = last.max(message.log_time);
            continue;
        }
        let (Some(relative), Some(recorded_ns)) = (
            ch.metadata.get(META_RELATIVE_KEY),
            ch.metadata.get(META_NAMESPACE),
        ) else {
            continue;
        };
        let ns = options.namespace.as_deref().unwrap_or(recorded_ns);
        let key = format!("{ns}/{relative}");
        let Some(topic) = Topic::of(ns, &key) else {
            continue;
        };
        if let Some((role, id)) = &topic.robot {
            robots.insert((ns.to_string(), role.clone(), id.clone()));
        }
        first.get_or_insert(message.log_time);
        last = last.max(message.log_time);
        keys.insert(ch.id, (key, topic.kind));
    }
    let tokens = announce(session, &robots).await?;
    let mut outs = publishers(session, &keys, options.event_history).await?;
    tokio::time::sleep(Duration::from_secs_f64(options.lead_s)).await;

    let start = tokio::time::Instant::now();
    let first = first.unwrap_or(0);
    let mut published = 0u64;
    for message in mcap::MessageStream::new(&bytes).map_err(|e| mcap_err(path, e))? {
        let message = message.map_err(|e| mcap_err(path, e))?;
        let Some(out) = outs.get_mut(&message.channel.id) else {
            continue;
        };
        let due = Duration::from_secs_f64(
            message.log_time.saturating_sub(first) as f64 / 1e9 / options.speed,
        );
        // Messages already due go out at once; the next one waits for its time.
        if start.elapsed() < due {
            tokio::time::sleep_until(start + due).await;
        }
        let wire = match crate::transcode::json_to_msgpack(&message.data) {
            Ok(w) => w,
            Err(e) => {
                tracing::warn!("not replayed: a message on {}: {e}", message.channel.topic);
                continue;
            }
        };
        put(out, wire).await?;
        published += 1;
    }
    let wall_s = start.elapsed().as_secs_f64();
    // Let the last samples (and the events publishers' heartbeats) reach slow subscribers.
    tokio::time::sleep(Duration::from_millis(600)).await;
    for out in outs.into_values() {
        match out {
            Out::Plain(p, _) => drop(p.undeclare().await),
            Out::Events(p) => drop(p.undeclare().await),
        }
    }
    for token in tokens.into_iter().rev() {
        let _ = token.undeclare().await;
    }
    Ok(ReplayReport {
        published,
        recorded_s: last.saturating_sub(first) as f64 / 1e9,
        wall_s,
        robots: robots
            .into_iter()
            .map(|(_, role, id)| format!("{role}/{id}"))
            .collect(),
    })
}

async fn put(out: &mut Out, wire: Vec<u8>) -> Result<(), RecordError> {
    match out {
        Out::Plain(p, sn) => {
            *sn = sn.wrapping_add(1);
            let id = p.id();
            p.put(wire)
                .source_info(SourceInfo::new(id, *sn))
                .await
                .map_err(RecordError::zenoh)
        }
        Out::Events(p) => p.put(wire).await.map_err(RecordError::zenoh),
    }
}

/// Each robot's session token (naming this session), then its liveliness token.
async fn announce(
    session: &zenoh::Session,
    robots: &BTreeSet<(String, String, String)>,
) -> Result<Vec<LivelinessToken>, RecordError> {
    let zid = session.zid().to_string();
    let mut tokens = Vec::new();
    for (ns, role, id) in robots {
        for key in [
            format!("{ns}/{role}/{id}/session/{zid}"),
            format!("{ns}/{role}/{id}"),
        ] {
            let token = session
                .liveliness()
                .declare_token(key)
                .await
                .map_err(RecordError::zenoh)?;
            tokens.push(token);
        }
    }
    Ok(tokens)
}

async fn publishers(
    session: &zenoh::Session,
    keys: &HashMap<u16, (String, MessageKind)>,
    event_history: usize,
) -> Result<HashMap<u16, Out>, RecordError> {
    let msgpack = || Encoding::from(Format::MsgPack.encoding());
    let mut outs = HashMap::new();
    for (id, (key, kind)) in keys {
        let out = if kind.is_events() {
            let p = session
                .declare_publisher(key.clone())
                .encoding(msgpack())
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .cache(CacheConfig::default().max_samples(event_history))
                .sample_miss_detection(
                    MissDetectionConfig::default().heartbeat(Duration::from_millis(500)),
                )
                .publisher_detection()
                .await
                .map_err(RecordError::zenoh)?;
            Out::Events(p)
        } else {
            let p = session
                .declare_publisher(key.clone())
                .encoding(msgpack())
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .await
                .map_err(RecordError::zenoh)?;
            Out::Plain(p, 0)
        };
        outs.insert(*id, out);
    }
    Ok(outs)
}
