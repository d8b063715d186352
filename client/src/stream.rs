//! Typed subscriptions: events (reliable, with the agent's recent history first), status and
//! telemetry (latest-wins: a slow reader drops samples instead of slowing anyone).

use std::collections::VecDeque;

use serde::de::DeserializeOwned;
use stinger_proto::codec;
use stinger_proto::wire::{EventMessage, StatusReport, TelemetrySample};
use tokio::sync::mpsc;
use zenoh::pubsub::Subscriber;
use zenoh::sample::{Sample, SampleKind};

use crate::ClientError;

/// Decodes one sample with the contract's negotiation rules.
pub(crate) fn decode_sample<T: DeserializeOwned>(sample: &Sample) -> Result<T, ClientError> {
    let bytes = sample.payload().to_bytes();
    let (value, _) = codec::decode(&bytes, &sample.encoding().to_string())?;
    Ok(value)
}

/// A subscription that decodes each sample into `T`.
pub struct Typed<T> {
    key: String,
    rx: mpsc::Receiver<Result<T, ClientError>>,
    _sub: Subscriber<()>,
}

/// How a [`Typed`] stream treats a reader that falls behind.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Backlog {
    /// Keep up to this many samples, then drop new ones (telemetry, status).
    DropBeyond(usize),
    /// Keep everything (events: they are few and must not be lost).
    KeepAll,
}

impl<T: DeserializeOwned + Send + 'static> Typed<T> {
    pub(crate) async fn declare(
        session: &zenoh::Session,
        key: String,
        backlog: Backlog,
    ) -> Result<Self, ClientError> {
        // A bounded channel of the requested depth, or one deep enough for any event burst.
        let depth = match backlog {
            Backlog::DropBeyond(n) => n.max(1),
            Backlog::KeepAll => 65_536,
        };
        let (tx, rx) = mpsc::channel(depth);
        let sub = session
            .declare_subscriber(key.clone())
            .callback(move |sample: Sample| {
                if sample.kind() == SampleKind::Put {
                    // Never block Zenoh's thread: a full channel drops the sample.
                    let _ = tx.try_send(decode_sample::<T>(&sample));
                }
            })
            .await
            .map_err(ClientError::zenoh)?;
        Ok(Self { key, rx, _sub: sub })
    }

    /// The next sample; an error for an undecodable one, `Closed` once the session is gone.
    pub async fn next(&mut self) -> Result<T, ClientError> {
        match self.rx.recv().await {
            Some(item) => item,
            None => Err(ClientError::Closed(self.key.clone())),
        }
    }
}

/// The robot's status publications (about 10 Hz).
pub type StatusStream = Typed<StatusReport>;
/// The robot's telemetry (sensor frames; drops under load).
pub type TelemetryStream = Typed<TelemetrySample>;

/// The robot's events: first the recent history the agent keeps, then live ones, in `seq`
/// order without duplicates.
pub struct EventStream {
    history: VecDeque<EventMessage>,
    live: Typed<EventMessage>,
    last_seq: Option<u64>,
}

impl EventStream {
    pub(crate) fn new(history: Vec<EventMessage>, live: Typed<EventMessage>) -> Self {
        let mut history: Vec<_> = history;
        history.sort_by_key(|e| e.seq);
        Self {
            history: history.into(),
            live,
            last_seq: None,
        }
    }

    /// The next event not seen yet.
    pub async fn next(&mut self) -> Result<EventMessage, ClientError> {
        loop {
            let event = match self.history.pop_front() {
                Some(e) => e,
                None => self.live.next().await?,
            };
            // A restarted agent counts from 0 again: take a lower seq as a new run.
            let fresh = match self.last_seq {
                Some(last) => event.seq > last || event.seq == 0,
                None => true,
            };
            if fresh {
                self.last_seq = Some(event.seq);
                return Ok(event);
            }
        }
    }
}
