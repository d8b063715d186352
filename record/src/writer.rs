//! [`RecordingWriter`]: decoded messages under a namespace into an MCAP file, each on its key's
//! channel with the robots' scene beside them. No Zenoh: the recorder's writer thread and a
//! headless mission (`stingerctl sim-mission --mcap`) both write through it, so a simulated
//! run's file is the same as a recorded one's.

use std::path::Path;

use serde::Serialize;

use crate::digest::{Digest, NotDecoded, Outgoing};
use crate::file::{McapFile, RecordSummary};
use crate::RecordError;

/// Why a sample off the wire was not written.
#[derive(Debug, thiserror::Error)]
pub enum NotWritten {
    /// Its payload does not decode: it is skipped, the recording goes on.
    #[error(transparent)]
    Decode(NotDecoded),
    /// The file could not be written: the recording ends.
    #[error(transparent)]
    File(RecordError),
}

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
        let out = self.digest.take(key, value, time_ns);
        self.put(out, time_ns)
    }

    /// Writes a sample as it came off the wire (`encoding`: JSON or MessagePack); a payload
    /// that does not decode is refused, and nothing of it written.
    pub fn write_wire(
        &mut self,
        key: &str,
        bytes: &[u8],
        encoding: &str,
        time_ns: u64,
    ) -> Result<(), NotWritten> {
        let out = self
            .digest
            .take_wire(key, bytes, encoding, time_ns)
            .map_err(NotWritten::Decode)?;
        self.put(out, time_ns).map_err(NotWritten::File)
    }

    /// Writes a typed message under `relative` (a key relative to the namespace, such as
    /// `stinger/s1/status`).
    pub fn write_relative<T: Serialize>(
        &mut self,
        relative: &str,
        message: &T,
        time_ns: u64,
    ) -> Result<(), RecordError> {
        let key = format!("{}/{relative}", self.digest.namespace());
        let out = self
            .digest
            .take_message(&key, message, time_ns)
            .map_err(|e| RecordError::Mcap {
                path: key.clone(),
                detail: e.to_string(),
            })?;
        self.put(out, time_ns)
    }

    fn put(&mut self, out: Vec<Outgoing>, time_ns: u64) -> Result<(), RecordError> {
        for o in out {
            let channel = self.file.channel(&o.topic, &o.schema, &o.metadata)?;
            self.file.write(channel, &o.topic, time_ns, &o.json)?;
        }
        Ok(())
    }

    /// Writes the file's summary and closes it; what it holds.
    pub fn finish(self) -> Result<RecordSummary, RecordError> {
        self.file.finish()
    }
}
