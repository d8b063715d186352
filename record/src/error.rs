//! [`RecordError`]: what recording, replaying and bridging can fail with.

/// What recording, replaying and bridging can fail with.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The MCAP file could not be written or read.
    #[error("mcap file {path}: {detail}")]
    Mcap {
        /// The file.
        path: String,
        /// What went wrong.
        detail: String,
    },
    /// A file could not be opened, created or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Zenoh refused a declaration or a publication.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// A flag or argument outside its range.
    #[error("{field} = {value}: {allowed}")]
    OutOfRange {
        /// The flag.
        field: &'static str,
        /// What was given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// The recorder's writer stopped (it failed earlier: its error is logged).
    #[error("the recorder's writer is gone: {0}")]
    WriterGone(String),
}

impl RecordError {
    /// A Zenoh error, as text (Zenoh's error type is boxed and not `Sync` everywhere).
    pub fn zenoh(e: impl std::fmt::Display) -> Self {
        RecordError::Zenoh(e.to_string())
    }
}
