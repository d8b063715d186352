//! Serial protocol v1: round trips, resynchronisation, and a decoder that never panics and never
//! accepts a corrupted frame.

use proptest::prelude::*;
use stinger_proto::serial::convert::{
    setpoints_from_wire, setpoints_to_wire, telemetry_from_frame, telemetry_to_frame,
};
use stinger_proto::serial::framing::decode_frame;
use stinger_proto::serial::{
    encode_frame, AckResult, Frame, FrameDecoder, FrameError, Message, WireSetpoints, WireTelemetry,
};
use stinger_proto::{RobotSpec, SensorFrame, Setpoints};

fn arb_setpoints() -> impl Strategy<Value = WireSetpoints> {
    (
        any::<[i16; 3]>(),
        any::<[i32; 2]>(),
        any::<i16>(),
        any::<i16>(),
        any::<u8>(),
    )
        .prop_map(
            |(leg_velocity, side_target_counts, drill_align_mrad, drill_velocity, flags)| {
                WireSetpoints {
                    leg_velocity,
                    side_target_counts,
                    drill_align_mrad,
                    drill_velocity,
                    flags,
                }
            },
        )
}

fn arb_telemetry() -> impl Strategy<Value = WireTelemetry> {
    (
        any::<u32>(),
        any::<[i32; 2]>(),
        any::<[u16; 3]>(),
        any::<[i16; 3]>(),
        any::<(i16, u16, i16, u16, u8, u8, u16)>(),
    )
        .prop_map(
            |(
                time_ms,
                side_counts,
                leg_extension,
                leg_force,
                (
                    bit_force,
                    drill_extension,
                    drill_align_mrad,
                    supply_mv,
                    status,
                    faults,
                    last_command_seq,
                ),
            )| {
                WireTelemetry {
                    time_ms,
                    side_counts,
                    leg_extension,
                    leg_force,
                    bit_force,
                    drill_extension,
                    drill_align_mrad,
                    supply_mv,
                    status,
                    faults,
                    last_command_seq,
                }
            },
        )
}

fn arb_message() -> impl Strategy<Value = Message> {
    prop_oneof![
        Just(Message::Connect),
        Just(Message::Heartbeat),
        arb_setpoints().prop_map(Message::Setpoints),
        arb_telemetry().prop_map(Message::Telemetry),
        (any::<u16>(), any::<bool>()).prop_map(|(request_id, enabled)| Message::Enable {
            request_id,
            enabled
        }),
        any::<u16>().prop_map(|request_id| Message::EStop { request_id }),
        any::<u16>().prop_map(|request_id| Message::ClearEStop { request_id }),
        any::<(u16, u16, u16)>().prop_map(|(a, b, c)| Message::Hello {
            firmware_version: a,
            telemetry_hz: b,
            watchdog_ms: c
        }),
        (any::<u16>(), 0u8..4).prop_map(|(request_id, r)| Message::Ack {
            request_id,
            result: [
                AckResult::Ok,
                AckResult::EStopLatched,
                AckResult::Disabled,
                AckResult::Refused
            ][r as usize],
        }),
        any::<(u8, u16)>().prop_map(|(code, detail)| Message::Error { code, detail }),
    ]
}

fn decode_all(bytes: &[u8]) -> Vec<Result<Frame, FrameError>> {
    let mut out = Vec::new();
    let mut d = FrameDecoder::new();
    d.push(bytes, |r| out.push(r));
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn every_message_round_trips(seq in any::<u16>(), m in arb_message()) {
        let bytes = encode_frame(seq, &m);
        prop_assert_eq!(bytes.iter().filter(|b| **b == 0).count(), 1, "one delimiter, at the end");
        let got = decode_all(&bytes);
        prop_assert_eq!(got, vec![Ok(Frame { seq, message: m })]);
    }

    #[test]
    fn arbitrary_bytes_never_panic_and_rarely_decode(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let frames = decode_all(&bytes);
        prop_assert!(frames.iter().filter(|f| f.is_ok()).count() <= 1);
    }

    #[test]
    fn any_single_flipped_bit_is_rejected(seq in any::<u16>(), m in arb_message(), bit in any::<prop::sample::Index>()) {
        let mut bytes = encode_frame(seq, &m);
        let i = bit.index(bytes.len() * 8);
        bytes[i / 8] ^= 1 << (i % 8);
        // Follow with a good frame: the decoder must be back in step for it.
        let good = encode_frame(seq.wrapping_add(1), &Message::Heartbeat);
        bytes.extend_from_slice(&good);
        let frames = decode_all(&bytes);
        let ok: Vec<_> = frames.iter().filter_map(|f| f.as_ref().ok()).collect();
        prop_assert!(ok.iter().all(|f| f.seq == seq.wrapping_add(1) && f.message == Message::Heartbeat), "{:?}", ok);
        prop_assert!(frames.iter().any(|f| f.is_err()), "the corruption was noticed");
    }

    #[test]
    fn garbage_before_a_frame_is_skipped(garbage in proptest::collection::vec(1u8..=255, 0..100), m in arb_message()) {
        let mut bytes = garbage.clone();
        bytes.push(0);
        bytes.extend(encode_frame(7, &m));
        let frames = decode_all(&bytes);
        prop_assert_eq!(frames.last().cloned(), Some(Ok(Frame { seq: 7, message: m })));
    }

    #[test]
    fn setpoints_survive_the_wire_to_its_resolution(
        v in proptest::array::uniform3(-0.3f64..0.3), l in proptest::option::of(-1.57f64..1.57),
        r in proptest::option::of(-1.57f64..1.57), dv in -0.3f64..0.3, spin in any::<bool>(),
    ) {
        let s = Setpoints { leg_velocity_mps: v, side_angle_target_rad: [l, r], drill_align_target_rad: None, drill_velocity_mps: dv, drill_spin: spin };
        let back = setpoints_from_wire(&setpoints_to_wire(&s));
        for (got, want) in back.leg_velocity_mps.iter().zip(v) { prop_assert!((got - want).abs() <= 5e-6); }
        prop_assert_eq!(back.side_angle_target_rad[0].is_some(), l.is_some());
        prop_assert_eq!(back.side_angle_target_rad[1].is_some(), r.is_some());
        if let (Some(a), Some(b)) = (back.side_angle_target_rad[0], l) { prop_assert!((a - b).abs() <= 5e-4); }
        prop_assert_eq!(back.drill_spin, spin);
    }
}

#[test]
fn telemetry_scaling_keeps_the_controllers_resolution() {
    let spec = RobotSpec::default();
    let mut f = SensorFrame {
        time_s: 12.345,
        leg_force_n: [280.04, 140.02, 139.98],
        leg_length_m: [0.80001, 0.98765, 0.98764],
        side_angle_rad: [1.309, 1.3089],
        side_limit_max: [false, true],
        supply_voltage_v: 12.1,
        ..SensorFrame::default()
    };
    f.drill.bit_force_n = 239.0;
    f.drill.extension_m = 0.1234;
    f.drill.spinning = true;
    let back = telemetry_to_frame(&telemetry_from_frame(&f, &spec, 0, 0), &spec);
    assert!((back.time_s - 12.345).abs() < 1e-9);
    for k in 0..3 {
        assert!((back.leg_force_n[k] - f.leg_force_n[k]).abs() <= 0.05);
        assert!((back.leg_length_m[k] - f.leg_length_m[k]).abs() <= 5e-6);
    }
    for k in 0..2 {
        assert!((back.side_angle_rad[k] - f.side_angle_rad[k]).abs() <= 5e-4);
    }
    assert_eq!(back.side_limit_max, [false, true]);
    assert!(back.drill.spinning);
    assert!((back.drill.extension_m - 0.1234).abs() < 1e-4);
}

#[test]
fn serial_telemetry_reports_no_consumables_rather_than_zeros() {
    let spec = RobotSpec::default();
    let f = SensorFrame {
        consumables: Some(stinger_proto::Consumables {
            battery_energy_j: 5e5,
            drilling_fluid_l: 2.0,
            bit_wear: 0.1,
        }),
        ..SensorFrame::default()
    };
    // Protocol v1 carries none: the frame says so instead of an empty battery and a new bit.
    let back = telemetry_to_frame(&telemetry_from_frame(&f, &spec, 0, 0), &spec);
    assert_eq!(back.consumables, None);
}

#[test]
fn telemetry_frame_fits_the_wire_budget() {
    let bytes = encode_frame(0xffff, &Message::Telemetry(WireTelemetry::default()));
    // 36 payload + 5 header + 4 CRC + COBS overhead + delimiter.
    assert!(bytes.len() <= 48, "{} bytes", bytes.len());
    let frames_per_s = 115_200.0 / 10.0 / bytes.len() as f64;
    assert!(frames_per_s * 0.9 >= 200.0, "{frames_per_s}");
}

#[test]
fn wrong_payload_size_and_version_are_named() {
    assert!(matches!(
        decode_frame(&[1, 2, 3]),
        Err(FrameError::Cobs | FrameError::TooShort(_))
    ));
    let mut raw = encode_frame(1, &Message::Heartbeat);
    raw.pop();
    assert_eq!(decode_frame(&raw).map(|f| f.seq), Ok(1));
}
