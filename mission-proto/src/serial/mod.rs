//! The serial link between the agent and the robot's Arduino Mega: protocol v1, as specified in
//! `docs/serial-protocol.md`. Pure: bytes in, typed frames out, and back.
//!
//! - [`framing`]: COBS framing with a zero delimiter, header, CRC-32; the streaming decoder that
//!   resynchronises after garbage.
//! - [`message`]: the typed messages in both directions and their byte layouts.
//! - [`convert`]: scaling between wire integers and the SI [`SensorFrame`](crate::SensorFrame) /
//!   [`Setpoints`](crate::Setpoints) the controller uses.

pub mod convert;
pub mod framing;
pub mod message;

pub use framing::{encode_frame, Frame, FrameDecoder, FrameError};
pub use message::{AckResult, Message, WireSetpoints, WireTelemetry};

/// Protocol version carried in every frame's header.
pub const PROTOCOL_VERSION: u8 = 1;

/// How late a telemetry force can be for the controller, s: the firmware's HX711 cells convert
/// at 80 Hz (a reading up to 12.5 ms old), telemetry leaves every 5 ms and takes 4 ms on the
/// wire, setpoints take 2 ms back, and the host adds its 1 kHz poll and scheduling (a few ms):
/// about 30 ms (docs/firmware.md, "Force lag"). The serial backend declares it as its force lag.
pub const FORCE_LAG_S: f64 = 0.03;

/// Default baud rate (8N1).
pub const DEFAULT_BAUD: u32 = 115_200;

/// The firmware stops every motor when no valid command frame arrived for this long.
pub const WATCHDOG_MS: u16 = 200;
