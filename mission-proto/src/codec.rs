//! Payload encodings and their negotiation (wire contract v1).
//!
//! - Everything the agent sends is MessagePack with named fields, tagged `application/msgpack`,
//!   unless the asker wants JSON (tagged `application/json`).
//! - A payload tagged `application/json`, or untagged and starting with `{`, is read as JSON;
//!   any other payload is read as MessagePack. An empty payload is an empty map.
//! - A query with the selector parameter `format=json` (or `format=msgpack`), or a JSON payload,
//!   chooses the format of the answer.
//! - A request is a map with named fields: arrays and integer-keyed maps are refused
//!   (`named`), and so is a payload above [`MAX_REQUEST_PAYLOAD_BYTES`], before it is read.
//! - `estop` is never refused for its payload: it has no arguments to get wrong, and a robot
//!   that keeps moving because a stop request was badly written is the failure it exists for.
//!
//! Pure: encodings travel as their strings, so this module needs no Zenoh.

mod named;
pub mod request_id;

pub use request_id::{take_request_id, with_request_id, Identified, REQUEST_ID_FIELD};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::fleet::{HolderArgs, ResupplyArgs};
use crate::mission::{BraceArgs, CancelArgs, Command, DrillArgs, OpenArgs, Verb};
use crate::reject::{RejectCode, Rejected};
use crate::wire::NoArgs;

/// The encoding string of MessagePack payloads.
pub const MSGPACK_ENCODING: &str = "application/msgpack";
/// The encoding string of JSON payloads.
pub const JSON_ENCODING: &str = "application/json";
/// The selector parameter that chooses the answer's format.
pub const FORMAT_PARAM: &str = "format";
/// The largest request payload (command arguments, workspace anchors) that is decoded; the
/// biggest real one is a few hundred bytes, so this only bounds what junk can cost.
pub const MAX_REQUEST_PAYLOAD_BYTES: usize = 64 * 1024;

/// A payload format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// MessagePack with named fields.
    MsgPack,
    /// JSON.
    Json,
}

impl Format {
    /// The encoding string to tag a payload of this format with.
    pub const fn encoding(self) -> &'static str {
        match self {
            Format::MsgPack => MSGPACK_ENCODING,
            Format::Json => JSON_ENCODING,
        }
    }
}

/// Why a payload could not be encoded or decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CodecError {
    /// The payload names a field the message does not have.
    #[error("unknown field in payload: {0}")]
    UnknownField(String),
    /// The payload is not valid for the message (syntax, type, missing field).
    #[error("malformed {format} payload: {detail}")]
    Malformed {
        /// `json` or `msgpack`.
        format: &'static str,
        /// What the decoder said.
        detail: String,
    },
    /// The payload is not a map with named fields (an array, integer keys, a scalar).
    #[error("{format} payload is not a map with named fields: {detail}")]
    NotNamed {
        /// `json` or `msgpack`.
        format: &'static str,
        /// What the shape check said.
        detail: String,
    },
    /// The payload is larger than [`MAX_REQUEST_PAYLOAD_BYTES`]; it was not read.
    #[error("payload of {size_bytes} bytes is too large; allowed at most {limit_bytes} bytes")]
    TooLarge {
        /// The payload's size.
        size_bytes: usize,
        /// The limit.
        limit_bytes: usize,
    },
    /// The `format` parameter has a value other than `json` or `msgpack`.
    #[error("format = {0:?} is not a format; allowed json, msgpack")]
    BadFormatParam(String),
    /// A value could not be written.
    #[error("cannot encode: {0}")]
    Encode(String),
}

impl From<CodecError> for Rejected {
    fn from(e: CodecError) -> Self {
        let code = match e {
            CodecError::UnknownField(_) => RejectCode::UnknownField,
            CodecError::TooLarge { .. } => RejectCode::PayloadTooLarge,
            _ => RejectCode::MalformedPayload,
        };
        Rejected {
            code,
            reason: e.to_string(),
        }
    }
}

/// The format a payload is written in, from its encoding string and its first byte.
pub fn payload_format(encoding: &str, bytes: &[u8]) -> Format {
    if encoding.starts_with(JSON_ENCODING) || encoding.starts_with("text/json") {
        return Format::Json;
    }
    if encoding.starts_with(MSGPACK_ENCODING) || encoding.starts_with("application/x-msgpack") {
        return Format::MsgPack;
    }
    // Untagged (zenoh/bytes, text/plain, ...): a person typed JSON, a program sent msgpack.
    match bytes.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') => Format::Json,
        _ => Format::MsgPack,
    }
}

/// The format of an answer: the `format` parameter if given, else JSON for a JSON request,
/// else MessagePack.
pub fn reply_format(
    format_param: Option<&str>,
    request: Option<Format>,
) -> Result<Format, CodecError> {
    match format_param {
        Some("json") => Ok(Format::Json),
        Some("msgpack") => Ok(Format::MsgPack),
        Some(other) => Err(CodecError::BadFormatParam(other.to_string())),
        None => Ok(request.unwrap_or(Format::MsgPack)),
    }
}

/// The format of the answer to a command: as [`reply_format`], except that an `estop` whose
/// `format` parameter cannot be read is still answered, in JSON (readable by a person and by
/// every client), because refusing it would leave the robot moving.
pub fn command_reply_format(
    verb: Option<Verb>,
    format_param: Option<&str>,
    request: Option<Format>,
) -> Result<Format, CodecError> {
    match reply_format(format_param, request) {
        Err(_) if verb == Some(Verb::Estop) => Ok(Format::Json),
        other => other,
    }
}

/// Refuses a request payload above [`MAX_REQUEST_PAYLOAD_BYTES`], given only its size, so a
/// caller can check before it copies or reads a byte.
pub fn check_request_size(size_bytes: usize) -> Result<(), CodecError> {
    if size_bytes > MAX_REQUEST_PAYLOAD_BYTES {
        return Err(CodecError::TooLarge {
            size_bytes,
            limit_bytes: MAX_REQUEST_PAYLOAD_BYTES,
        });
    }
    Ok(())
}

/// Writes a value in a format.
pub fn encode<T: Serialize>(value: &T, format: Format) -> Result<Vec<u8>, CodecError> {
    match format {
        Format::MsgPack => {
            rmp_serde::to_vec_named(value).map_err(|e| CodecError::Encode(e.to_string()))
        }
        Format::Json => serde_json::to_vec(value).map_err(|e| CodecError::Encode(e.to_string())),
    }
}

fn classify(format: &'static str, detail: String) -> CodecError {
    if detail.contains("unknown field") {
        CodecError::UnknownField(detail)
    } else {
        CodecError::Malformed { format, detail }
    }
}

/// Reads a value in a known format; an empty payload reads as an empty map.
pub fn decode_as<T: DeserializeOwned>(bytes: &[u8], format: Format) -> Result<T, CodecError> {
    let bytes: &[u8] = if bytes.iter().all(u8::is_ascii_whitespace) {
        match format {
            Format::Json => b"{}",
            Format::MsgPack => &[0x80],
        }
    } else {
        bytes
    };
    match format {
        Format::Json => serde_json::from_slice(bytes).map_err(|e| classify("json", e.to_string())),
        Format::MsgPack => {
            let mut rest: &[u8] = bytes;
            let mut de = rmp_serde::Deserializer::new(&mut rest);
            let value = T::deserialize(&mut de).map_err(|e| classify("msgpack", e.to_string()))?;
            drop(de);
            let rest = rest.len();
            if rest != 0 {
                return Err(CodecError::Malformed {
                    format: "msgpack",
                    detail: format!("{rest} bytes after the message"),
                });
            }
            Ok(value)
        }
    }
}

/// Reads a request in a known format: within the size limit, a map with named fields (an
/// empty payload is an empty map), then the message itself.
pub fn decode_request_as<T: DeserializeOwned>(
    bytes: &[u8],
    format: Format,
) -> Result<T, CodecError> {
    check_request_size(bytes.len())?;
    // Syntax errors are left for the message's own decode to report; only a wrong shape (the
    // visitor's expectations name positional input) is told apart.
    match decode_as::<named::NamedFields>(bytes, format) {
        Err(CodecError::Malformed { format, detail }) if detail.contains(named::POSITIONAL) => {
            return Err(CodecError::NotNamed { format, detail })
        }
        _ => {}
    }
    decode_as(bytes, format)
}

/// Reads a request, choosing the format from the encoding string and the payload.
pub fn decode_request<T: DeserializeOwned>(
    bytes: &[u8],
    encoding: &str,
) -> Result<(T, Format), CodecError> {
    let format = payload_format(encoding, bytes);
    decode_request_as(bytes, format).map(|v| (v, format))
}

/// Reads a value, choosing the format from the encoding string and the payload.
pub fn decode<T: DeserializeOwned>(
    bytes: &[u8],
    encoding: &str,
) -> Result<(T, Format), CodecError> {
    let format = payload_format(encoding, bytes);
    decode_as(bytes, format).map(|v| (v, format))
}

/// What the payload of `cmd/{verb}` reads as: a controller command, or one of the fleet's
/// reports to the robot (they carry names, so they are not [`Command`]s).
#[derive(Debug, Clone, PartialEq)]
pub enum VerbRequest {
    /// A command for the controller.
    Command(Command),
    /// `holder`: the holder's report.
    Holder(HolderArgs),
    /// `resupply`: a support robot's announcement.
    Resupply(ResupplyArgs),
}

/// Reads the payload of `cmd/{verb}`: the verb's arguments as a map with named fields (an empty
/// map or an empty payload for a verb without arguments), within the size limit. `estop` takes
/// any payload, unread. Ranges are the receiver's to check.
pub fn decode_verb(
    verb: Verb,
    bytes: &[u8],
    encoding: &str,
) -> Result<(VerbRequest, Format), Rejected> {
    let format = payload_format(encoding, bytes);
    let command = match verb {
        Verb::Estop => Command::Estop,
        Verb::Open => Command::Open(decode_request_as::<OpenArgs>(bytes, format)?),
        Verb::Brace => Command::Brace(decode_request_as::<BraceArgs>(bytes, format)?),
        Verb::Drill => Command::Drill(decode_request_as::<DrillArgs>(bytes, format)?),
        Verb::Cancel => Command::Cancel(decode_request_as::<CancelArgs>(bytes, format)?),
        Verb::Holder => {
            let args = decode_request_as::<HolderArgs>(bytes, format)?;
            return Ok((VerbRequest::Holder(args), format));
        }
        Verb::Resupply => {
            let args = decode_request_as::<ResupplyArgs>(bytes, format)?;
            return Ok((VerbRequest::Resupply(args), format));
        }
        Verb::Release | Verb::Abort | Verb::Reset => {
            decode_request_as::<NoArgs>(bytes, format)?;
            match verb {
                Verb::Release => Command::Release,
                Verb::Abort => Command::Abort,
                _ => Command::Reset,
            }
        }
    };
    Ok((VerbRequest::Command(command), format))
}

/// Reads the payload of a controller command of `verb` ([`decode_verb`]); a fleet report's
/// verb (`holder`, `resupply`) is refused as `unknown_verb` here.
pub fn decode_command(
    verb: Verb,
    bytes: &[u8],
    encoding: &str,
) -> Result<(Command, Format), Rejected> {
    match decode_verb(verb, bytes, encoding)? {
        (VerbRequest::Command(c), f) => Ok((c, f)),
        _ => Err(Rejected {
            code: RejectCode::UnknownVerb,
            reason: format!("{verb} is a fleet report, not a controller command"),
        }),
    }
}

/// The payload of a command, as a client sends it on `cmd/{verb}`.
pub fn encode_command(command: &Command, format: Format) -> Result<Vec<u8>, CodecError> {
    match command {
        Command::Open(a) => encode(a, format),
        Command::Brace(a) => encode(a, format),
        Command::Drill(a) => encode(a, format),
        Command::Cancel(a) => encode(a, format),
        Command::Release | Command::Abort | Command::Estop | Command::Reset => {
            encode(&NoArgs {}, format)
        }
    }
}

#[cfg(test)]
mod tests;
