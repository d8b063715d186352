//! Frames on the wire: `COBS(header | payload | crc32) 0x00`.
//!
//! The header is `version u8, type u8, seq u16 LE, len u8` (len = payload bytes). The CRC is
//! CRC-32/ISO-HDLC (the zlib CRC) of header and payload, little-endian. A reader that starts in
//! the middle of a frame, or meets garbage, drops bytes up to the next zero and is back in step.

use crate::serial::message::Message;
use crate::serial::PROTOCOL_VERSION;

/// Longest encoded frame a decoder accepts before it drops the bytes as garbage.
pub const MAX_FRAME_BYTES: usize = 256;

const HEADER_BYTES: usize = 5;
const CRC_BYTES: usize = 4;
const CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// One decoded frame: its sequence number and message.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Sender's sequence number (per direction, +1 per frame, wrapping).
    pub seq: u16,
    /// The message.
    pub message: Message,
}

/// Why bytes between two delimiters were not a valid frame. Every one is dropped and counted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// The COBS encoding is broken.
    #[error("bad COBS encoding")]
    Cobs,
    /// Fewer bytes than a header and a CRC.
    #[error("frame too short: {0} bytes")]
    TooShort(usize),
    /// More bytes than any frame has before a delimiter.
    #[error("no delimiter within {MAX_FRAME_BYTES} bytes")]
    Overflow,
    /// The CRC does not match.
    #[error("CRC mismatch")]
    Crc,
    /// A protocol version this side does not speak.
    #[error("protocol version {0}, expected {PROTOCOL_VERSION}")]
    Version(u8),
    /// The header's length disagrees with the bytes received.
    #[error("length field {field} but {actual} payload bytes")]
    Length {
        /// The header's length field.
        field: usize,
        /// Payload bytes actually present.
        actual: usize,
    },
    /// A message type this side does not know, or a payload of the wrong size for it.
    #[error("message type 0x{kind:02x} with {len} payload bytes is not valid")]
    Message {
        /// The type byte.
        kind: u8,
        /// Payload length.
        len: usize,
    },
}

/// Encodes one frame, delimiter included, ready to write to the port.
pub fn encode_frame(seq: u16, message: &Message) -> Vec<u8> {
    let mut raw = Vec::with_capacity(64);
    raw.push(PROTOCOL_VERSION);
    raw.push(message.kind());
    raw.extend_from_slice(&seq.to_le_bytes());
    raw.push(0);
    message.write_payload(&mut raw);
    raw[4] = (raw.len() - HEADER_BYTES) as u8;
    let crc = CRC32.checksum(&raw);
    raw.extend_from_slice(&crc.to_le_bytes());
    let mut out = cobs::encode_vec(&raw);
    out.push(0);
    out
}

/// Decodes the bytes between two delimiters (without the delimiter).
pub fn decode_frame(encoded: &[u8]) -> Result<Frame, FrameError> {
    let raw = cobs::decode_vec(encoded).map_err(|_| FrameError::Cobs)?;
    if raw.len() < HEADER_BYTES + CRC_BYTES {
        return Err(FrameError::TooShort(raw.len()));
    }
    let (body, crc) = raw.split_at(raw.len() - CRC_BYTES);
    let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if CRC32.checksum(body) != crc {
        return Err(FrameError::Crc);
    }
    if body[0] != PROTOCOL_VERSION {
        return Err(FrameError::Version(body[0]));
    }
    let kind = body[1];
    let seq = u16::from_le_bytes([body[2], body[3]]);
    let payload = &body[HEADER_BYTES..];
    if usize::from(body[4]) != payload.len() {
        return Err(FrameError::Length {
            field: body[4].into(),
            actual: payload.len(),
        });
    }
    let message = Message::read_payload(kind, payload).ok_or(FrameError::Message {
        kind,
        len: payload.len(),
    })?;
    Ok(Frame { seq, message })
}

/// Streaming decoder: feed it whatever the port gave, get frames and errors in order.
#[derive(Debug, Default)]
pub struct FrameDecoder {
    buf: Vec<u8>,
    overflowed: bool,
}

impl FrameDecoder {
    /// A decoder waiting for the first delimiter's worth of bytes.
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds bytes; calls `out` once per delimited chunk with the frame or why it was dropped.
    pub fn push(&mut self, bytes: &[u8], mut out: impl FnMut(Result<Frame, FrameError>)) {
        for &b in bytes {
            if b == 0 {
                if self.overflowed {
                    out(Err(FrameError::Overflow));
                } else if !self.buf.is_empty() {
                    out(decode_frame(&self.buf));
                }
                self.buf.clear();
                self.overflowed = false;
            } else if self.buf.len() < MAX_FRAME_BYTES {
                self.buf.push(b);
            } else {
                self.overflowed = true;
            }
        }
    }

    /// Forgets a partial frame (after a reconnect).
    pub fn reset(&mut self) {
        self.buf.clear();
        self.overflowed = false;
    }
}
