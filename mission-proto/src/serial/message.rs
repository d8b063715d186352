//! The messages of protocol v1 and their payload layouts (all integers little-endian).
//! The tables in `docs/serial-protocol.md` are the contract; this file implements them.

/// Result code of an acknowledged request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AckResult {
    /// Done.
    Ok = 0,
    /// Refused: e-stop latched.
    EStopLatched = 1,
    /// Refused: motors disabled.
    Disabled = 2,
    /// Refused for another reason.
    Refused = 3,
}

impl AckResult {
    fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => AckResult::Ok,
            1 => AckResult::EStopLatched,
            2 => AckResult::Disabled,
            3 => AckResult::Refused,
            _ => return None,
        })
    }
}

/// Agent to firmware: what every motor should do until the next setpoints (type 0x02).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WireSetpoints {
    /// Leg extension speed, 0.01 mm/s units, positive extends; central, left, right.
    pub leg_velocity: [i16; 3],
    /// Side joint position targets, encoder counts; left, right.
    pub side_target_counts: [i32; 2],
    /// Drill alignment target, milliradians.
    pub drill_align_mrad: i16,
    /// Drill extension speed, 0.01 mm/s units, positive towards the rock.
    pub drill_velocity: i16,
    /// Bit 0 drive left joint, 1 drive right joint, 2 drive drill alignment, 3 spin the bit.
    pub flags: u8,
}

/// Flag bits of [`WireSetpoints::flags`].
pub mod setpoint_flags {
    /// Drive the left joint to its target (clear: motor off, the worm gear holds).
    pub const DRIVE_LEFT: u8 = 1 << 0;
    /// Drive the right joint to its target.
    pub const DRIVE_RIGHT: u8 = 1 << 1;
    /// Drive the drill's alignment joint to its target.
    pub const DRIVE_ALIGN: u8 = 1 << 2;
    /// Spin the bit.
    pub const SPIN: u8 = 1 << 3;
}

/// Firmware to agent: one sensor reading (type 0x82).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WireTelemetry {
    /// Firmware clock, milliseconds since boot.
    pub time_ms: u32,
    /// Side joint encoders, counts (see `convert::COUNTS_PER_RAD`); left, right.
    pub side_counts: [i32; 2],
    /// Leg extensions beyond the minimum length, 0.01 mm; central, left, right.
    pub leg_extension: [u16; 3],
    /// Leg tip forces, 0.1 N, compression positive; central, left, right.
    pub leg_force: [i16; 3],
    /// Bit force, 0.1 N.
    pub bit_force: i16,
    /// Drill extension, 0.1 mm.
    pub drill_extension: u16,
    /// Drill alignment, milliradians.
    pub drill_align_mrad: i16,
    /// Supply voltage, millivolts.
    pub supply_mv: u16,
    /// Bits: 0 left min switch, 1 left max, 2 right min, 3 right max, 4 bit spinning,
    /// 5 e-stop latched, 6 motors enabled, 7 watchdog tripped.
    pub status: u8,
    /// Fault bits: 0 a force sensor is not answering, 1 a motor driver reports a fault,
    /// 2 supply below 10.5 V.
    pub faults: u8,
    /// Sequence number of the last valid command frame received.
    pub last_command_seq: u16,
}

/// Bits of [`WireTelemetry::status`].
pub mod status_bits {
    /// Left joint's -90 deg switch pressed.
    pub const LEFT_MIN: u8 = 1 << 0;
    /// Left joint's +90 deg switch pressed.
    pub const LEFT_MAX: u8 = 1 << 1;
    /// Right joint's -90 deg switch pressed.
    pub const RIGHT_MIN: u8 = 1 << 2;
    /// Right joint's +90 deg switch pressed.
    pub const RIGHT_MAX: u8 = 1 << 3;
    /// The bit is rotating.
    pub const SPINNING: u8 = 1 << 4;
    /// E-stop latched: every motor off until `ClearEStop`.
    pub const ESTOP: u8 = 1 << 5;
    /// Motors enabled.
    pub const ENABLED: u8 = 1 << 6;
    /// The command watchdog stopped the motors.
    pub const WATCHDOG: u8 = 1 << 7;
}

/// One message of protocol v1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Message {
    /// 0x01 agent: start a session; answered by `Hello`.
    Connect,
    /// 0x02 agent: setpoints (also feeds the watchdog).
    Setpoints(WireSetpoints),
    /// 0x03 agent: feeds the watchdog when nothing moves.
    Heartbeat,
    /// 0x04 agent: enable or disable the motor drivers; acknowledged.
    Enable {
        /// Request id echoed in the `Ack`.
        request_id: u16,
        /// Enable (true) or disable.
        enabled: bool,
    },
    /// 0x05 agent: latch the e-stop; acknowledged.
    EStop {
        /// Request id.
        request_id: u16,
    },
    /// 0x06 agent: clear a latched e-stop; acknowledged.
    ClearEStop {
        /// Request id.
        request_id: u16,
    },
    /// 0x81 firmware: sent at boot and in answer to `Connect`.
    Hello {
        /// Firmware build.
        firmware_version: u16,
        /// Telemetry rate.
        telemetry_hz: u16,
        /// Command watchdog time.
        watchdog_ms: u16,
    },
    /// 0x82 firmware: telemetry.
    Telemetry(WireTelemetry),
    /// 0x83 firmware: a request's result.
    Ack {
        /// The request's id.
        request_id: u16,
        /// Its result.
        result: AckResult,
    },
    /// 0x84 firmware: something went wrong on the firmware side.
    Error {
        /// Error code (1 bad frame received, 2 unknown message, 3 the hardware watchdog reset
        /// the board).
        code: u8,
        /// Detail (the count of bad frames; for 3 the reset flags, MCUSR).
        detail: u16,
    },
}

/// Little-endian reader over a payload; `None` when it runs short.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let (head, rest) = self.0.split_first_chunk::<N>()?;
        self.0 = rest;
        Some(*head)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take::<1>().map(|b| b[0])
    }
    fn u16(&mut self) -> Option<u16> {
        self.take().map(u16::from_le_bytes)
    }
    fn i16(&mut self) -> Option<i16> {
        self.take().map(i16::from_le_bytes)
    }
    fn u32(&mut self) -> Option<u32> {
        self.take().map(u32::from_le_bytes)
    }
    fn i32(&mut self) -> Option<i32> {
        self.take().map(i32::from_le_bytes)
    }
    fn done(&self) -> bool {
        self.0.is_empty()
    }
}

impl Message {
    /// The type byte.
    pub fn kind(&self) -> u8 {
        match self {
            Message::Connect => 0x01,
            Message::Setpoints(_) => 0x02,
            Message::Heartbeat => 0x03,
            Message::Enable { .. } => 0x04,
            Message::EStop { .. } => 0x05,
            Message::ClearEStop { .. } => 0x06,
            Message::Hello { .. } => 0x81,
            Message::Telemetry(_) => 0x82,
            Message::Ack { .. } => 0x83,
            Message::Error { .. } => 0x84,
        }
    }

    /// True for messages that count as a valid command for the firmware's watchdog.
    pub fn feeds_watchdog(&self) -> bool {
        self.kind() < 0x80
    }

    /// Appends the payload bytes.
    pub fn write_payload(&self, out: &mut Vec<u8>) {
        match self {
            Message::Connect | Message::Heartbeat => {}
            Message::Setpoints(s) => {
                for v in s.leg_velocity {
                    out.extend_from_slice(&v.to_le_bytes());
                }
                for v in s.side_target_counts {
                    out.extend_from_slice(&v.to_le_bytes());
                }
                out.extend_from_slice(&s.drill_align_mrad.to_le_bytes());
                out.extend_from_slice(&s.drill_velocity.to_le_bytes());
                out.push(s.flags);
            }
            Message::Enable {
                request_id,
                enabled,
            } => {
                out.extend_from_slice(&request_id.to_le_bytes());
                out.push(u8::from(*enabled));
            }
            Message::EStop { request_id } | Message::ClearEStop { request_id } => {
                out.extend_from_slice(&request_id.to_le_bytes());
            }
            Message::Hello {
                firmware_version,
                telemetry_hz,
                watchdog_ms,
            } => {
                for v in [firmware_version, telemetry_hz, watchdog_ms] {
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }
            Message::Telemetry(t) => {
                out.extend_from_slice(&t.time_ms.to_le_bytes());
                for v in t.side_counts {
                    out.extend_from_slice(&v.to_le_bytes());
                }
                for v in t.leg_extension {
                    out.extend_from_slice(&v.to_le_bytes());
                }
                for v in t.leg_force {
                    out.extend_from_slice(&v.to_le_bytes());
                }
                out.extend_from_slice(&t.bit_force.to_le_bytes());
                out.extend_from_slice(&t.drill_extension.to_le_bytes());
                out.extend_from_slice(&t.drill_align_mrad.to_le_bytes());
                out.extend_from_slice(&t.supply_mv.to_le_bytes());
                out.push(t.status);
                out.push(t.faults);
                out.extend_from_slice(&t.last_command_seq.to_le_bytes());
            }
            Message::Ack { request_id, result } => {
                out.extend_from_slice(&request_id.to_le_bytes());
                out.push(*result as u8);
            }
            Message::Error { code, detail } => {
                out.push(*code);
                out.extend_from_slice(&detail.to_le_bytes());
            }
        }
    }

    /// Reads a payload of type `kind`; `None` for an unknown type or a payload of the wrong size.
    pub fn read_payload(kind: u8, payload: &[u8]) -> Option<Message> {
        let mut r = Reader(payload);
        let m = match kind {
            0x01 => Message::Connect,
            0x02 => Message::Setpoints(WireSetpoints {
                leg_velocity: [r.i16()?, r.i16()?, r.i16()?],
                side_target_counts: [r.i32()?, r.i32()?],
                drill_align_mrad: r.i16()?,
                drill_velocity: r.i16()?,
                flags: r.u8()?,
            }),
            0x03 => Message::Heartbeat,
            0x04 => Message::Enable {
                request_id: r.u16()?,
                enabled: match r.u8()? {
                    0 => false,
                    1 => true,
                    _ => return None,
                },
            },
            0x05 => Message::EStop {
                request_id: r.u16()?,
            },
            0x06 => Message::ClearEStop {
                request_id: r.u16()?,
            },
            0x81 => Message::Hello {
                firmware_version: r.u16()?,
                telemetry_hz: r.u16()?,
                watchdog_ms: r.u16()?,
            },
            0x82 => Message::Telemetry(WireTelemetry {
                time_ms: r.u32()?,
                side_counts: [r.i32()?, r.i32()?],
                leg_extension: [r.u16()?, r.u16()?, r.u16()?],
                leg_force: [r.i16()?, r.i16()?, r.i16()?],
                bit_force: r.i16()?,
                drill_extension: r.u16()?,
                drill_align_mrad: r.i16()?,
                supply_mv: r.u16()?,
                status: r.u8()?,
                faults: r.u8()?,
                last_command_seq: r.u16()?,
            }),
            0x83 => Message::Ack {
                request_id: r.u16()?,
                result: AckResult::from_u8(r.u8()?)?,
            },
            0x84 => Message::Error {
                code: r.u8()?,
                detail: r.u16()?,
            },
            _ => return None,
        };
        r.done().then_some(m)
    }
}
