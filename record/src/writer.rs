//! [`RecordingWriter`]: decoded messages under a namespace into an MCAP file, each on its key's
//! channel with the robots' scene beside them. No Zenoh: the recorder's writer thread and a
//! headless mission (`stingerctl sim-mission --mcap`) both write through it, so a simulated
//! run's file is the same as a recorded one's.

use std::path::Path;

use serde::Serialize;

use crate::digest::Digest;
use crate::file::{McapFile, RecordSummary};
use crate::RecordError;

/// A recording file being written.
pub struct RecordingWriter {
    digest: Digest,
    file: McapFile,
}

impl RecordingWriter {
    /// Creates `path` for namespace `ns` (checked), with the robots' scene or without.
    pub fn create(path: &Path, ns: &str, scene: bool) -> Result<Self, RecordError> {
        stinger_proto::keys::validate_namespace(ns).map_err(|e| RecordError::OutOfRange {
            field: "namespace",
            value: ns.to_string(),
            allowed: e.to_string(),
        })?;
        Ok(Self {
            digest: Digest::new(ns, scene),
            file: McapFile::create(path)?,
        })
    }

    /// The namespace recorded.
    pub fn namespace(&self) -> &str {
        self.digest.namespace()
    }

    /// Writes `value`, received on the full key `key` at `time_ns` (nanoseconds since the Unix
    /// epoch), and the scene messages it makes. A key outside the namespace is not written.
    pub fn write(
        &mut self,
        key: &str,
        value: &serde_json::Value,
        time_ns: u64,
    ) -> Result<(), RecordError> {
        for out in self.digest.take(key, value, time_ns) {
            let channel = self.file.channel(&out.topic, &out.schema, &out.metadata)?;
            self.file.write(channel, &out.topic, time_ns, &out.json)?;
        }
        Ok(())
    }

    /// Writes a typed message under `relative` (a key relative to the namespace, such as
    /// `stinger/s1/status`).
    pub fn write_relative<T: Serialize>(
        &mut self,
        relative: &str,
        message: &T,
        time_ns: u64,
    ) -> Result<(), RecordError> {
        let value = serde_json::to_value(message).map_err(|e| RecordError::Mcap {
            path: relative.to_string(),
            detail: format!("not encodable as JSON: {e}"),
        })?;
        let key = format!("{}/{relative}", self.digest.namespace());
        self.write(&key, &value, time_ns)
    }

    /// Writes the file's summary and closes it; what it holds.
    pub fn finish(self) -> Result<RecordSummary, RecordError> {
        self.file.finish()
    }
}
