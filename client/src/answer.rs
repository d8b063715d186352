//! A reply as the client first holds it: its payload and encoding, ok or error, decoded once
//! the caller knows what it expects. A leaf module shared by the robot handles and the trust
//! check that reads replies for them.

use serde::de::DeserializeOwned;
use stinger_proto::codec;
use stinger_proto::wire::Rejected;

use crate::ClientError;

/// A reply's payload and encoding, or an error reply's.
pub(crate) struct Answer {
    ok: bool,
    bytes: Vec<u8>,
    encoding: String,
}

impl Answer {
    /// The payload and encoding of a reply, ok or error.
    pub(crate) fn of(reply: &zenoh::query::Reply) -> Answer {
        match reply.result() {
            Ok(sample) => Answer {
                ok: true,
                bytes: sample.payload().to_bytes().into_owned(),
                encoding: sample.encoding().to_string(),
            },
            Err(err) => Answer {
                ok: false,
                bytes: err.payload().to_bytes().into_owned(),
                encoding: err.encoding().to_string(),
            },
        }
    }

    /// The payload, ok or error reply alike (a command reply carries its own result tag).
    pub(crate) fn decode<T: DeserializeOwned>(&self) -> Result<T, ClientError> {
        Ok(codec::decode(&self.bytes, &self.encoding)?.0)
    }
}

/// The value of an ok reply, or the refusal of an error reply (`Rejected`, or a command
/// reply's `rejected`: both carry `code` and `reason`).
pub(crate) fn answer_value<T: DeserializeOwned>(answer: Answer) -> Result<T, ClientError> {
    if answer.ok {
        Ok(codec::decode(&answer.bytes, &answer.encoding)?.0)
    } else {
        let (rejected, _): (Rejected, _) = codec::decode(&answer.bytes, &answer.encoding)?;
        Err(ClientError::Rejected(rejected))
    }
}
