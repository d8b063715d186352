//! [`listen`]: every sample published under a namespace, handed to a callback as raw bytes:
//! the recorder's and the live bridge's one subscription.
//!
//! Zenoh's callbacks only copy the payload out (the callback given must not block), so no
//! sample is dropped on the subscriber's side (telemetry comes at 250 Hz a robot). Events go
//! through zenoh-ext's advanced subscriber, as `stinger-client`'s do: the publishers' history
//! first (events from before the subscription), then live ones, with missed ones asked for again.

use std::time::{SystemTime, UNIX_EPOCH};

use zenoh::sample::{Sample, SampleKind};
use zenoh_ext::{AdvancedSubscriber, AdvancedSubscriberBuilderExt, HistoryConfig, RecoveryConfig};

use crate::topics::Topic;
use crate::RecordError;

/// Nanoseconds since the Unix epoch, now.
pub fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// A sample as Zenoh delivered it.
#[derive(Debug, Clone)]
pub struct RawSample {
    /// Its key.
    pub key: String,
    /// Its encoding (`application/msgpack`).
    pub encoding: String,
    /// Its payload.
    pub bytes: Vec<u8>,
    /// When it arrived, nanoseconds since the Unix epoch.
    pub time_ns: u64,
}

/// Whether `key` is a robot's events key under `ns` (`{ns}/{role}/{id}/events`).
fn is_robot_events(ns: &str, key: &str) -> bool {
    let Some(rest) = key.strip_prefix(ns).and_then(|r| r.strip_prefix('/')) else {
        return false;
    };
    rest.ends_with("/events")
        && rest.bytes().filter(|b| *b == b'/').count() == 2
        && Topic::of(ns, key).is_some_and(|t| t.kind.is_events())
}

/// The subscriptions; dropping it undeclares them.
pub struct Listening {
    _samples: zenoh::pubsub::Subscriber<()>,
    _events: AdvancedSubscriber<()>,
}

/// Hands every sample put under `ns` to `sink`.
pub async fn listen<F>(
    session: &zenoh::Session,
    ns: &str,
    sink: F,
) -> Result<Listening, RecordError>
where
    F: Fn(RawSample) + Clone + Send + Sync + 'static,
{
    stinger_proto::keys::validate_namespace(ns).map_err(|e| RecordError::OutOfRange {
        field: "namespace",
        value: ns.to_string(),
        allowed: e.to_string(),
    })?;
    let forward = |skip_events: bool| {
        let ns = ns.to_string();
        let sink = sink.clone();
        move |sample: Sample| {
            if sample.kind() != SampleKind::Put {
                return;
            }
            let key = sample.key_expr().as_str();
            // Events come through the advanced subscriber only (each once): its keys are
            // `{ns}/{role}/{id}/events`. A cheap test, since every telemetry sample passes here.
            if skip_events && is_robot_events(&ns, key) {
                return;
            }
            sink(RawSample {
                key: key.to_string(),
                encoding: sample.encoding().to_string(),
                bytes: sample.payload().to_bytes().into_owned(),
                time_ns: now_ns(),
            });
        }
    };
    let samples = session
        .declare_subscriber(format!("{ns}/**"))
        .callback(forward(true))
        .await
        .map_err(RecordError::zenoh)?;
    let events = session
        .declare_subscriber(format!("{ns}/*/*/events"))
        .history(HistoryConfig::default().detect_late_publishers())
        .recovery(RecoveryConfig::default().heartbeat())
        .subscriber_detection()
        .callback(forward(false))
        .await
        .map_err(RecordError::zenoh)?;
    Ok(Listening {
        _samples: samples,
        _events: events,
    })
}

#[cfg(test)]
mod tests {
    use super::is_robot_events;

    #[test]
    fn only_a_robots_events_key_is_left_to_the_advanced_subscriber() {
        assert!(is_robot_events("fleet", "fleet/stinger/s1/events"));
        assert!(is_robot_events("mine/a", "mine/a/deployer/d1/events"));
        assert!(!is_robot_events("fleet", "fleet/stinger/s1/telemetry"));
        assert!(!is_robot_events("fleet", "fleet/campaign/events"));
        assert!(!is_robot_events("fleet", "fleet/stinger/s1/x/events"));
        assert!(!is_robot_events("fleet", "fleetx/stinger/s1/events"));
        assert!(!is_robot_events("fleet", "fleet/other/s1/events"));
    }
}
