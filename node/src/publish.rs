//! The publishers: status at a fixed wall-clock rate (latest value, dropped under congestion),
//! telemetry as the loop produces it (dropped under congestion), events reliably through
//! zenoh-ext's advanced publisher. Its cache is the only event history the agent keeps: it
//! serves late joiners and the recovery of missed events for advanced subscribers, and the
//! `events` queryable reads it for plain clients (see `queries`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use serde::Serialize;
use stinger_proto::codec::{self, Format};
use stinger_proto::keys::RobotKeys;
use stinger_proto::wire::TelemetrySample;
use tokio::sync::{mpsc, watch};
use tokio::task::JoinHandle;
use zenoh::bytes::Encoding;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::SourceInfo;
use zenoh_ext::{AdvancedPublisherBuilderExt, CacheConfig, MissDetectionConfig};

use crate::ServiceError;

/// How often the events publisher announces its last sequence number, so an
/// advanced subscriber that missed the last event of a burst notices and asks for it.
const EVENTS_HEARTBEAT: Duration = Duration::from_millis(500);

fn msgpack() -> Encoding {
    Encoding::from(Format::MsgPack.encoding())
}

/// Publishes the latest status on `key` every `1 / status_hz` seconds; ends when the loop is
/// gone. Any robot's status: the Stinger's, the deployment and support robots'.
pub async fn status_task<T: Serialize + Send + Sync + 'static>(
    session: zenoh::Session,
    key: String,
    status_hz: f64,
    mut status: watch::Receiver<T>,
) -> Result<JoinHandle<()>, ServiceError> {
    let publisher = session
        .declare_publisher(key)
        .encoding(msgpack())
        .congestion_control(CongestionControl::Drop)
        .await
        .map_err(ServiceError::zenoh)?;
    Ok(tokio::spawn(async move {
        // Every sample names its source (the agent's session), which clients check.
        let id = publisher.id();
        let mut sn: u32 = 0;
        let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / status_hz));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            tick.tick().await;
            let bytes = {
                let report = status.borrow_and_update();
                codec::encode(&*report, Format::MsgPack)
            };
            match bytes {
                Ok(bytes) => {
                    sn = sn.wrapping_add(1);
                    let put = publisher.put(bytes).source_info(SourceInfo::new(id, sn));
                    if let Err(e) = put.await {
                        tracing::warn!("status put failed: {e}");
                    }
                }
                Err(e) => tracing::error!("status not encodable: {e}"),
            }
            if status.has_changed().is_err() {
                break;
            }
        }
        let _ = publisher.undeclare().await;
    }))
}

/// Publishes telemetry samples as they come, each stamped with the agent's clock (Zenoh's
/// sample timestamp: a receiver measures the rate by the agent's time, not its own); ends when
/// the loop is gone. `watched` follows whether anyone subscribes (the loop keeps its full
/// tick for a watcher); it stays true where Zenoh cannot tell.
pub async fn telemetry_task(
    session: zenoh::Session,
    keys: RobotKeys,
    mut samples: mpsc::Receiver<TelemetrySample>,
    watched: Arc<AtomicBool>,
) -> Result<JoinHandle<()>, ServiceError> {
    let publisher = session
        .declare_publisher(keys.telemetry())
        .encoding(msgpack())
        .congestion_control(CongestionControl::Drop)
        .priority(Priority::DataLow)
        .await
        .map_err(ServiceError::zenoh)?;
    let flag = watched.clone();
    let listening = publisher
        .matching_listener()
        .callback(move |status| flag.store(status.matching(), Ordering::Relaxed))
        .await;
    match (&listening, publisher.matching_status().await) {
        (Ok(_), Ok(now)) => watched.store(now.matching(), Ordering::Relaxed),
        _ => {
            tracing::warn!(
                "telemetry subscribers cannot be followed: the loop keeps its full tick"
            );
            watched.store(true, Ordering::Relaxed);
        }
    }
    Ok(tokio::spawn(async move {
        let _listening = listening;
        let id = publisher.id();
        let mut sn: u32 = 0;
        while let Some(sample) = samples.recv().await {
            if let Ok(bytes) = codec::encode(&sample, Format::MsgPack) {
                sn = sn.wrapping_add(1);
                let _ = publisher
                    .put(bytes)
                    .source_info(SourceInfo::new(id, sn))
                    .timestamp(session.new_timestamp())
                    .await;
            }
        }
        let _ = publisher.undeclare().await;
    }))
}

/// Publishes events reliably on `key`, the last `depth` kept in the publisher's cache; ends
/// after the loop's last event. Any robot's events.
pub async fn events_task<T: Serialize + Send + 'static>(
    session: zenoh::Session,
    key: String,
    depth: usize,
    mut events: mpsc::UnboundedReceiver<T>,
) -> Result<JoinHandle<()>, ServiceError> {
    let publisher = session
        .declare_publisher(key)
        .encoding(msgpack())
        .congestion_control(CongestionControl::Block)
        .cache(CacheConfig::default().max_samples(depth))
        .sample_miss_detection(MissDetectionConfig::default().heartbeat(EVENTS_HEARTBEAT))
        .publisher_detection()
        .await
        .map_err(ServiceError::zenoh)?;
    Ok(tokio::spawn(async move {
        while let Some(event) = events.recv().await {
            let bytes = codec::encode(&event, Format::MsgPack);
            match bytes {
                Ok(bytes) => {
                    if let Err(e) = publisher.put(bytes).await {
                        tracing::warn!("event put failed: {e}");
                    }
                }
                Err(e) => tracing::error!("event not encodable: {e}"),
            }
        }
        let _ = publisher.undeclare().await;
    }))
}
