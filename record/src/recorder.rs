//! [`Recorder`]: records a whole namespace (every Stinger, deployment and support robot) into an
//! MCAP file. The subscription ([`crate::listen`]) only queues raw samples; a thread of its own
//! decodes them and writes the file, so a slow disk never drops a sample.

use std::path::Path;
use std::sync::mpsc;
use std::thread::JoinHandle;

use crate::file::RecordSummary;
use crate::listen::{listen, now_ns, Listening, RawSample};
use crate::writer::{NotWritten, RecordingWriter};
use crate::RecordError;

/// What the writer thread is handed.
enum Item {
    /// A sample as Zenoh delivered it.
    Sample(RawSample),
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
    listening: Listening,
}

/// The writer thread's loop: items in, the file written through [`RecordingWriter`].
fn write_items(
    mut writer: RecordingWriter,
    rx: mpsc::Receiver<Item>,
) -> Result<RecordSummary, RecordError> {
    while let Ok(first) = rx.recv() {
        // Write what is queued, then let more gather: a busy fleet's samples are written in
        // batches, so the thread wakes about a hundred times a second instead of once a sample.
        let mut next = Some(first);
        while let Some(item) = next {
            if !write_item(&mut writer, item)? {
                return writer.finish();
            }
            next = rx.try_recv().ok();
        }
        std::thread::sleep(WRITE_BATCH_PAUSE);
    }
    writer.finish()
}

/// How long the writer lets samples gather after it has written the queue out.
const WRITE_BATCH_PAUSE: std::time::Duration = std::time::Duration::from_millis(10);

/// Writes one item; false at [`Item::Stop`].
fn write_item(writer: &mut RecordingWriter, item: Item) -> Result<bool, RecordError> {
    match item {
        Item::Sample(s) => match writer.write_wire(&s.key, &s.bytes, &s.encoding, s.time_ns) {
            Ok(()) => {}
            Err(NotWritten::Decode(e)) => {
                tracing::warn!("not recorded: a sample on {} does not decode: {e}", s.key)
            }
            Err(NotWritten::File(e)) => return Err(e),
        },
        Item::Json {
            relative,
            value,
            time_ns,
        } => writer.write_relative(&relative, &value, time_ns)?,
        Item::Stop => return Ok(false),
    }
    Ok(true)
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
        let writer = RecordingWriter::create(path, &options.namespace, options.scene)?;
        let (tx, rx) = mpsc::channel();
        let writer = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || write_items(writer, rx))
            .map_err(|source| RecordError::Io {
                path: path.display().to_string(),
                source,
            })?;
        let sink = {
            let tx = tx.clone();
            move |s: RawSample| {
                let _ = tx.send(Item::Sample(s));
            }
        };
        let listening = listen(session, &options.namespace, sink).await?;
        Ok(Self {
            tx,
            writer,
            listening,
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
            listening,
        } = self;
        drop(listening);
        let _ = tx.send(Item::Stop);
        tokio::task::spawn_blocking(move || writer.join())
            .await
            .map_err(|e| RecordError::WriterGone(e.to_string()))?
            .map_err(|_| RecordError::WriterGone("the writer thread panicked".into()))?
    }
}
