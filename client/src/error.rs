//! [`ClientError`]: everything a client call can fail with.

use std::time::Duration;

use stinger_proto::codec::CodecError;
use stinger_proto::keys::KeyError;
use stinger_proto::wire::Rejected;

/// Why a client call failed.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// Zenoh refused a configuration, a declaration or a query.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// A robot id or namespace is not a valid key chunk.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// A payload could not be encoded or decoded.
    #[error(transparent)]
    Codec(#[from] CodecError),
    /// The robot refused the command; its state did not change.
    #[error("rejected: {0}")]
    Rejected(Rejected),
    /// Nobody answered a query on this key.
    #[error("no reply on {key} (is the robot up, and in secure mode may this subject ask it?)")]
    NoReply {
        /// The key asked.
        key: String,
    },
    /// Something did not happen in time.
    #[error("timed out after {:.1} s waiting for {what}", after.as_secs_f64())]
    Timeout {
        /// What was awaited.
        what: String,
        /// How long.
        after: Duration,
    },
    /// The robot answered something the contract does not allow.
    #[error("protocol: {0}")]
    Protocol(String),
    /// Events the robot published were lost and could not be recovered from its history.
    #[error("{count} event(s) lost: they are no longer in the robot's history")]
    EventsMissed {
        /// How many.
        count: u64,
    },
    /// Only another session than the robot's own answered (or the robot's session is not
    /// known): nothing it said was taken.
    #[error("untrusted answer on {key}: {detail}")]
    Untrusted {
        /// The key asked.
        key: String,
        /// Who answered, and whom the client trusts.
        detail: String,
    },
    /// A subscription ended (the session closed).
    #[error("subscription on {0} ended")]
    Closed(String),
}

impl ClientError {
    pub(crate) fn zenoh(e: impl std::fmt::Display) -> Self {
        ClientError::Zenoh(e.to_string())
    }
}
