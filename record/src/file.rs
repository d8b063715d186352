//! [`McapFile`]: the MCAP file a recording is written to. One channel per key (its topic is the
//! Zenoh key), JSON messages with the JSON schema of their Rust type; the scene's channels carry
//! Foxglove's well-known schemas. Chunks are zstd-compressed.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::topics::MessageKind;
use crate::RecordError;

/// The metadata key of a channel that holds a Zenoh key's samples: its value is the key relative
/// to the recorded namespace, which replay publishes under the namespace it is given.
pub const META_RELATIVE_KEY: &str = "stinger.relative_key";
/// The metadata key naming the recorded namespace.
pub const META_NAMESPACE: &str = "stinger.namespace";

/// A channel's schema: its name and the JSON schema text (`None`: no schema). Shared: a schema
/// is made once per kind and handed to every message of it.
#[derive(Debug, Clone)]
pub struct ChannelSchema {
    /// The schema's name (`stinger.StatusReport`, `foxglove.SceneUpdate`).
    pub name: String,
    /// The JSON schema.
    pub schema: Option<Arc<serde_json::Value>>,
}

impl ChannelSchema {
    /// The schema of a recorded robot message.
    pub fn of_kind(kind: MessageKind) -> Self {
        Self {
            name: kind.schema_name().to_string(),
            schema: kind.schema().map(Arc::new),
        }
    }
}

/// Counts of what a recording holds.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecordSummary {
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
    /// Bytes of the file.
    pub file_bytes: u64,
}

impl RecordSummary {
    /// Every message written.
    pub fn total(&self) -> u64 {
        self.messages.values().sum()
    }
}

/// An MCAP file being written.
pub struct McapFile {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: HashMap<String, u16>,
    sequences: HashMap<u16, u32>,
    summary: RecordSummary,
}

fn mcap_error(path: &Path, e: impl std::fmt::Display) -> RecordError {
    RecordError::Mcap {
        path: path.display().to_string(),
        detail: e.to_string(),
    }
}

impl McapFile {
    /// Creates (or truncates) `path`, making its folder if needed.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| RecordError::Io {
                path: dir.display().to_string(),
                source,
            })?;
        }
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.display().to_string(),
            source,
        })?;
        // zstd's fastest level in the writer's own thread: a fleet's telemetry is most of the
        // file and compresses well even so, and compression threads cost more CPU in
        // hand-overs than they save (docs/BENCHMARKS.md, "Recording").
        let writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            .profile("")
            .library(concat!("stinger-record ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| mcap_error(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            channels: HashMap::new(),
            sequences: HashMap::new(),
            summary: RecordSummary::default(),
        })
    }

    /// The channel of `topic`, added with `schema` and `metadata` the first time.
    pub fn channel(
        &mut self,
        topic: &str,
        schema: &ChannelSchema,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16, RecordError> {
        if let Some(id) = self.channels.get(topic) {
            return Ok(*id);
        }
        let schema_id = match &schema.schema {
            Some(s) => {
                let text = serde_json::to_vec(&**s).map_err(|e| mcap_error(&self.path, e))?;
                self.writer
                    .add_schema(&schema.name, "jsonschema", &text)
                    .map_err(|e| mcap_error(&self.path, e))?
            }
            None => 0,
        };
        let id = self
            .writer
            .add_channel(schema_id, topic, "json", metadata)
            .map_err(|e| mcap_error(&self.path, e))?;
        self.channels.insert(topic.to_string(), id);
        Ok(id)
    }

    /// Writes one JSON message on channel `channel` (of `topic`), received at `log_time_ns`
    /// (nanoseconds since the Unix epoch).
    pub fn write(
        &mut self,
        channel: u16,
        topic: &str,
        log_time_ns: u64,
        json: &[u8],
    ) -> Result<(), RecordError> {
        let sequence = self.sequences.entry(channel).or_insert(0);
        *sequence = sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: *sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.writer
            .write_to_known_channel(&header, json)
            .map_err(|e| mcap_error(&self.path, e))?;
        match self.summary.messages.get_mut(topic) {
            Some(n) => *n += 1,
            None => {
                self.summary.messages.insert(topic.to_string(), 1);
            }
        }
        Ok(())
    }

    /// Writes the summary and closes the file.
    pub fn finish(mut self) -> Result<RecordSummary, RecordError> {
        self.writer
            .finish()
            .map_err(|e| mcap_error(&self.path, e))?;
        drop(self.writer);
        self.summary.file_bytes = std::fs::metadata(&self.path).map(|m| m.len()).unwrap_or(0);
        Ok(self.summary)
    }
}
