//! [`Recorder`]: subscribes to a whole namespace (every Stinger, deployment and support robot)
//! and writes what it hears to an MCAP file, on a thread of its own.
//!
//! Zenoh's callbacks only copy the payload into an unbounded queue, so no sample is dropped on
//! the subscriber's side however briefly the file stalls (telemetry comes at 250 Hz a robot;
//! `docs/BENCHMARKS.md` has the recorder's cost). Events go through zenoh-ext's advanced
//! subscriber, as `stinger-client`'s do: the publishers' history first (events before the
//! recorder joined), then live ones, with missed ones asked for again.

use std::path::Path;
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{SystemTime, UNIX_EPOCH};

use stinger_proto::codec;
use zenoh::sample::{Sample, SampleKind};
use zenoh_ext::{AdvancedSubscriber, AdvancedSubscriberBuilderExt, HistoryConfig, RecoveryConfig};

use crate::file::{ChannelSchema, McapFile, RecordSummary, META_NAMESPACE, META_RELATIVE_KEY};
use crate::scene::SceneBuilder;
use crate::topics::{MessageKind, Topic};
use crate::RecordError;

/// Nanoseconds since the Unix epoch, now.
pub fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// What the writer thread is handed.
enum Item {
    /// A sample as Zenoh delivered it.
    Sample {
        key: String,
        encoding: String,
        bytes: Vec<u8>,
        time_ns: u64,
    },
    /// A message the program adds itself (a campaign's report), under a key relative to the
    /// namespace.
    Json {
        relative: String,
        value: serde_json::Value,
        time_ns: u64,
    },
    /// The end: what comes after is not written (Zenoh may still run a callback).
    Stop,
}

/// A recording under way.
pub struct Recorder {
    tx: mpsc::Sender<Item>,
    writer: JoinHandle<Result<RecordSummary, RecordError>>,
    _samples: zenoh::pubsub::Subscriber<()>,
    _events: AdvancedSubscriber<()>,
}

/// Turns samples into channels and messages; owns the file.
struct Writer {
    ns: String,
    file: McapFile,
    scene: Option<SceneBuilder>,
}

impl Writer {
    fn key_channel(&mut self, key: &str, topic: &Topic) -> Result<u16, RecordError> {
        let mut meta = std::collections::BTreeMap::new();
        meta.insert(META_RELATIVE_KEY.to_string(), topic.relative.clone());
        meta.insert(META_NAMESPACE.to_string(), self.ns.clone());
        self.file
            .channel(key, &ChannelSchema::of_kind(topic.kind), &meta)
    }

    fn message(
        &mut self,
        key: &str,
        value: &serde_json::Value,
        time_ns: u64,
    ) -> Result<(), RecordError> {
        let Some(topic) = Topic::of(&self.ns, key) else {
            return Ok(());
        };
        let channel = self.key_channel(key, &topic)?;
        let json = serde_json::to_vec(value).map_err(|e| RecordError::Mcap {
            path: key.to_string(),
            detail: e.to_string(),
        })?;
        self.file.write(channel, key, time_ns, &json)?;
        if let Some(scene) = self.scene.as_mut() {
            for out in scene.take(&topic, value, time_ns) {
                let topic = format!("{}/{}", self.ns, out.topic);
                let ch = self
                    .file
                    .channel(&topic, &out.schema, &Default::default())?;
                let json = serde_json::to_vec(&out.message).unwrap_or_default();
                self.file.write(ch, &topic, time_ns, &json)?;
            }
        }
        Ok(())
    }

    fn run(mut self, rx: mpsc::Receiver<Item>) -> Result<RecordSummary, RecordError> {
        while let Ok(item) = rx.recv() {
            match item {
                Item::Sample {
                    key,
                    encoding,
                    bytes,
                    time_ns,
                } => match codec::decode::<serde_json::Value>(&bytes, &encoding) {
                    Ok((value, _)) => self.message(&key, &value, time_ns)?,
                    Err(e) => {
                        tracing::warn!("not recorded: a sample on {key} does not decode: {e}")
                    }
                },
                Item::Json {
                    relative,
                    value,
                    time_ns,
                } => {
                    let key = format!("{}/{relative}", self.ns);
                    self.message(&key, &value, time_ns)?;
                }
                Item::Stop => break,
            }
        }
        self.file.finish()
    }
}

/// How to record.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// The namespace recorded (`fleet`).
    pub namespace: String,
    /// Write the robots' scene (Foxglove's `SceneUpdate`, `FrameTransform`, `Log`) beside the
    /// messages.
    pub scene: bool,
}

impl Recorder {
    /// Starts recording namespace `options.namespace` of `session` into `path`.
    pub async fn start(
        session: &zenoh::Session,
        path: &Path,
        options: &RecordOptions,
    ) -> Result<Self, RecordError> {
        stinger_proto::keys::validate_namespace(&options.namespace).map_err(|e| {
            RecordError::OutOfRange {
                field: "namespace",
                value: options.namespace.clone(),
                allowed: e.to_string(),
            }
        })?;
        let ns = options.namespace.clone();
        let writer = Writer {
            ns: ns.clone(),
            file: McapFile::create(path)?,
            scene: options.scene.then(SceneBuilder::default),
        };
        let (tx, rx) = mpsc::channel();
        let writer = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || writer.run(rx))
            .map_err(|source| RecordError::Io {
                path: path.display().to_string(),
                source,
            })?;
        let forward = |tx: mpsc::Sender<Item>, skip_events: bool| {
            let ns = ns.clone();
            move |sample: Sample| {
                if sample.kind() != SampleKind::Put {
                    return;
                }
                let key = sample.key_expr().as_str();
                let is_events = Topic::of(&ns, key).is_some_and(|t| t.kind.is_events());
                if skip_events && is_events {
                    return;
                }
                let _ = tx.send(Item::Sample {
                    key: key.to_string(),
                    encoding: sample.encoding().to_string(),
                    bytes: sample.payload().to_bytes().into_owned(),
                    time_ns: now_ns(),
                });
            }
        };
        let samples = session
            .declare_subscriber(format!("{ns}/**"))
            .callback(forward(tx.clone(), true))
            .await
            .map_err(RecordError::zenoh)?;
        let events = session
            .declare_subscriber(format!("{ns}/*/*/events"))
            .history(HistoryConfig::default().detect_late_publishers())
            .recovery(RecoveryConfig::default().heartbeat())
            .subscriber_detection()
            .callback(forward(tx.clone(), false))
            .await
            .map_err(RecordError::zenoh)?;
        Ok(Self {
            tx,
            writer,
            _samples: samples,
            _events: events,
        })
    }

    /// Adds a message of the program's own under `relative` (a key relative to the namespace,
    /// e.g. `campaign/report`).
    pub fn add(&self, relative: &str, value: serde_json::Value) -> Result<(), RecordError> {
        self.tx
            .send(Item::Json {
                relative: relative.to_string(),
                value,
                time_ns: now_ns(),
            })
            .map_err(|_| RecordError::WriterGone("add".into()))
    }

    /// Stops listening, writes what is queued and the file's summary; what the file holds.
    pub async fn stop(self) -> Result<RecordSummary, RecordError> {
        let Recorder {
            tx,
            writer,
            _samples,
            _events,
        } = self;
        drop(_samples);
        drop(_events);
        let _ = tx.send(Item::Stop);
        tokio::task::spawn_blocking(move || writer.join())
            .await
            .map_err(|e| RecordError::WriterGone(e.to_string()))?
            .map_err(|_| RecordError::WriterGone("the writer thread panicked".into()))?
    }
}

/// The kind a recorded key of namespace `ns` carries (for readers of a file).
pub fn kind_of(ns: &str, key: &str) -> MessageKind {
    Topic::of(ns, key).map_or(MessageKind::Other, |t| t.kind)
}
