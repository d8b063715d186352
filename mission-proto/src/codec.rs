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

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::mission::{BraceArgs, CancelArgs, Command, DrillArgs, OpenArgs, Verb};
use crate::wire::{NoArgs, RejectCode, Rejected};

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

/// Reads the payload of a command of `verb`: the verb's arguments as a map with named fields
/// (an empty map or an empty payload for a verb without arguments), within the size limit.
/// `estop` takes any payload, unread. Ranges are the controller's to check.
pub fn decode_command(
    verb: Verb,
    bytes: &[u8],
    encoding: &str,
) -> Result<(Command, Format), Rejected> {
    let format = payload_format(encoding, bytes);
    let command = match verb {
        Verb::Estop => Command::Estop,
        Verb::Open => Command::Open(decode_request_as::<OpenArgs>(bytes, format)?),
        Verb::Brace => Command::Brace(decode_request_as::<BraceArgs>(bytes, format)?),
        Verb::Drill => Command::Drill(decode_request_as::<DrillArgs>(bytes, format)?),
        Verb::Cancel => Command::Cancel(decode_request_as::<CancelArgs>(bytes, format)?),
        Verb::Release | Verb::Abort | Verb::Reset => {
            decode_request_as::<NoArgs>(bytes, format)?;
            match verb {
                Verb::Release => Command::Release,
                Verb::Abort => Command::Abort,
                _ => Command::Reset,
            }
        }
    };
    Ok((command, format))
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
mod tests {
    use super::*;
    use crate::mission::GoalId;
    use crate::wire::CommandReply;

    #[test]
    fn negotiation_follows_the_contract() {
        assert_eq!(payload_format("application/json", b"[1]"), Format::Json);
        assert_eq!(payload_format("zenoh/bytes", b"  {\"a\":1}"), Format::Json);
        assert_eq!(payload_format("", b"{}"), Format::Json);
        assert_eq!(payload_format("zenoh/bytes", &[0x80]), Format::MsgPack);
        assert_eq!(payload_format("application/msgpack", b"{"), Format::MsgPack);
        assert_eq!(reply_format(Some("json"), None), Ok(Format::Json));
        assert_eq!(reply_format(None, Some(Format::Json)), Ok(Format::Json));
        assert_eq!(reply_format(None, None), Ok(Format::MsgPack));
        assert!(matches!(
            reply_format(Some("xml"), None),
            Err(CodecError::BadFormatParam(_))
        ));
    }

    #[test]
    fn msgpack_has_named_fields_and_round_trips() {
        let reply = CommandReply::Accepted {
            goal_id: Some(GoalId(7)),
            verb: Verb::Drill,
        };
        let bytes = encode(&reply, Format::MsgPack).unwrap();
        // A fixmap of 3 entries whose first key is the string "result".
        assert_eq!(bytes[0], 0x83);
        assert_eq!(&bytes[2..8], b"result");
        let back: CommandReply = decode_as(&bytes, Format::MsgPack).unwrap();
        assert_eq!(back, reply);
        let json = encode(&reply, Format::Json).unwrap();
        assert_eq!(
            String::from_utf8(json).unwrap(),
            r#"{"result":"accepted","goal_id":7,"verb":"drill"}"#
        );
    }

    #[test]
    fn commands_decode_from_json_msgpack_and_empty() {
        let (r, f) = decode_command(
            Verb::Drill,
            br#"{"depth_m": 0.05, "thrust_n": 200}"#,
            "zenoh/bytes",
        )
        .unwrap();
        let want = Command::Drill(DrillArgs {
            depth_m: 0.05,
            thrust_n: 200.0,
            align_rad: None,
        });
        assert_eq!((r, f), (want, Format::Json));
        let bytes = encode_command(&r, Format::MsgPack).unwrap();
        let (r2, f2) = decode_command(Verb::Drill, &bytes, MSGPACK_ENCODING).unwrap();
        assert_eq!((r2, f2), (r, Format::MsgPack));
        assert_eq!(
            decode_command(Verb::Release, b"", "").unwrap().0,
            Command::Release
        );
        assert_eq!(
            decode_command(Verb::Brace, b"", "").unwrap().0,
            Command::Brace(BraceArgs::default())
        );
        let (c, _) = decode_command(Verb::Cancel, br#"{"goal_id": 3}"#, JSON_ENCODING).unwrap();
        assert_eq!(c, Command::Cancel(CancelArgs { goal_id: GoalId(3) }));
    }

    #[test]
    fn typos_garbage_and_missing_fields_are_refused_by_name() {
        let e = decode_command(
            Verb::Drill,
            br#"{"depht_m": 0.05, "thrust_n": 1}"#,
            JSON_ENCODING,
        )
        .unwrap_err();
        assert_eq!(e.code, RejectCode::UnknownField);
        assert!(e.reason.contains("depht_m"), "{}", e.reason);
        let mp = rmp_serde::to_vec_named(&serde_json::json!({"force": 1})).unwrap();
        let e = decode_command(Verb::Abort, &mp, MSGPACK_ENCODING).unwrap_err();
        assert_eq!(e.code, RejectCode::UnknownField);
        assert!(e.reason.contains("force"), "{}", e.reason);
        let e = decode_command(Verb::Drill, b"{not json", JSON_ENCODING).unwrap_err();
        assert_eq!(e.code, RejectCode::MalformedPayload);
        let e = decode_command(Verb::Cancel, b"{}", JSON_ENCODING).unwrap_err();
        assert!(e.reason.contains("goal_id"), "{}", e.reason);
        let e = decode_command(Verb::Drill, &[0xc1, 0x00], "").unwrap_err();
        assert_eq!(e.code, RejectCode::MalformedPayload);
        let e = decode_command(
            Verb::Drill,
            br#"{"depth_m": "deep", "thrust_n": 1}"#,
            JSON_ENCODING,
        )
        .unwrap_err();
        assert_eq!(e.code, RejectCode::MalformedPayload);
    }

    #[test]
    fn estop_takes_any_payload_and_any_format_param() {
        let junk: [(&[u8], &str); 7] = [
            (br#"{"speed": 3}"#, JSON_ENCODING),
            (b"null", JSON_ENCODING),
            (&[0xc0], MSGPACK_ENCODING),
            (b"", ""),
            (&[0xc1, 0xff, 0x00], ""),
            (b"[1, 2]", JSON_ENCODING),
            (b"{not json", "text/plain"),
        ];
        for (bytes, encoding) in junk {
            let (c, _) = decode_command(Verb::Estop, bytes, encoding).unwrap();
            assert_eq!(c, Command::Estop, "{bytes:?}");
        }
        let big = vec![b'x'; 2 * MAX_REQUEST_PAYLOAD_BYTES];
        assert_eq!(
            decode_command(Verb::Estop, &big, "").unwrap().0,
            Command::Estop
        );
        assert_eq!(
            command_reply_format(Some(Verb::Estop), Some("xml"), Some(Format::MsgPack)),
            Ok(Format::Json)
        );
        assert_eq!(
            command_reply_format(Some(Verb::Estop), Some("msgpack"), Some(Format::Json)),
            Ok(Format::MsgPack)
        );
        // The same junk stays refused on every other verb.
        for verb in [Verb::Abort, Verb::Reset, Verb::Release] {
            let e = decode_command(verb, b"null", JSON_ENCODING).unwrap_err();
            assert_eq!(e.code, RejectCode::MalformedPayload, "{verb:?}");
            let e = decode_command(verb, br#"{"speed": 3}"#, JSON_ENCODING).unwrap_err();
            assert_eq!(e.code, RejectCode::UnknownField, "{verb:?}");
            assert!(
                command_reply_format(Some(verb), Some("xml"), None).is_err(),
                "{verb:?}"
            );
        }
    }

    #[test]
    fn positional_payloads_are_refused_naming_why() {
        // Each of these would decode as a real drill through serde's positional fields.
        let json_array = b"[0.05, 1200]".to_vec();
        let mp_array = rmp_serde::to_vec(&(0.05, 1200.0)).unwrap();
        let mut int_keys = std::collections::BTreeMap::new();
        int_keys.insert(0u8, 0.05);
        int_keys.insert(1u8, 1200.0);
        let mp_int_keys = rmp_serde::to_vec(&int_keys).unwrap();
        assert!(decode_as::<DrillArgs>(&mp_int_keys, Format::MsgPack).is_ok());
        let cases = [
            (json_array, JSON_ENCODING, "sequence"),
            (mp_array.clone(), MSGPACK_ENCODING, "sequence"),
            (mp_int_keys, MSGPACK_ENCODING, "integer"),
        ];
        for (bytes, encoding, what) in cases {
            let e = decode_command(Verb::Drill, &bytes, encoding).unwrap_err();
            assert_eq!(e.code, RejectCode::MalformedPayload, "{}", e.reason);
            assert!(e.reason.contains("named fields"), "{}", e.reason);
            assert!(e.reason.contains(what), "{}", e.reason);
        }
        let e = decode_command(Verb::Cancel, &rmp_serde::to_vec(&(3,)).unwrap(), "").unwrap_err();
        assert!(e.reason.contains("named fields"), "{}", e.reason);
        let e = decode_command(Verb::Brace, &mp_array, "").unwrap_err();
        assert_eq!(e.code, RejectCode::MalformedPayload);
        // Arrays inside a named field are the contract, not positional input.
        let (c, _) = decode_command(
            Verb::Open,
            br#"{"side_angle_target_rad": [1.0, 1.0]}"#,
            JSON_ENCODING,
        )
        .unwrap();
        assert!(matches!(c, Command::Open(_)));
        // A syntax error is still reported as one, not as a shape.
        let e = decode_command(Verb::Drill, b"{not json", JSON_ENCODING).unwrap_err();
        assert!(!e.reason.contains("named fields"), "{}", e.reason);
    }

    #[test]
    fn oversized_requests_are_refused_before_reading() {
        let at_limit = vec![b' '; MAX_REQUEST_PAYLOAD_BYTES];
        assert!(decode_command(Verb::Abort, &at_limit, JSON_ENCODING).is_ok());
        let mut junk = vec![b'{'; MAX_REQUEST_PAYLOAD_BYTES - 1];
        junk[1] = b'!';
        let e = decode_command(Verb::Drill, &junk, JSON_ENCODING).unwrap_err();
        assert_eq!(e.code, RejectCode::MalformedPayload, "{}", e.reason);
        let big = vec![b'{'; MAX_REQUEST_PAYLOAD_BYTES + 1];
        let e = decode_command(Verb::Drill, &big, JSON_ENCODING).unwrap_err();
        assert_eq!(e.code, RejectCode::PayloadTooLarge);
        assert!(e
            .reason
            .contains(&(MAX_REQUEST_PAYLOAD_BYTES + 1).to_string()));
        assert!(e.reason.contains(&MAX_REQUEST_PAYLOAD_BYTES.to_string()));
        assert!(check_request_size(MAX_REQUEST_PAYLOAD_BYTES).is_ok());
        let r = decode_request::<crate::wire::WorkspaceRequest>(&big, "");
        assert!(matches!(r, Err(CodecError::TooLarge { .. })));
    }
}
