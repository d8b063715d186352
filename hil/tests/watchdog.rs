//! The AVR hardware watchdog resets a hung loop. The test build (`build/stinger-hang.elf`: the
//! firmware with a hook that hangs its main loop while PF7 is high, never flashed) runs in
//! simavr with the legs moving; once the loop hangs nothing feeds the link watchdog's check nor
//! the outputs, and only the chip's own watchdog (120 ms) can stop them: it resets the chip,
//! every output is off, and the firmware is back in its boot state (boot Hello, then
//! Error{3: watchdog reset}), answering a new session.

use stinger_hil::{elf, Rig};
use stinger_proto::serial::{encode_frame, Frame, FrameDecoder, Message, WireSetpoints};

fn frames(rig: &mut Rig, dec: &mut FrameDecoder) -> Vec<Frame> {
    let mut out = Vec::new();
    dec.push(&rig.take(), |r| {
        if let Ok(f) = r {
            out.push(f)
        }
    });
    out
}

fn legs_out(seq: u16) -> Vec<u8> {
    encode_frame(
        seq,
        &Message::Setpoints(WireSetpoints {
            leg_velocity: [1000; 3],
            side_target_counts: [-1571; 2],
            drill_align_mrad: 0,
            drill_velocity: 0,
            flags: 0,
        }),
    )
}

#[test]
fn the_hardware_watchdog_resets_a_hung_loop_with_every_output_off() {
    let Some(elf) = elf::hang_for_test() else {
        return;
    };
    let scenario = stinger_sim::resolve_scenario("paper").expect("paper scenario");
    let mut rig = Rig::new(&elf, &scenario).expect("the test build boots");
    let mut dec = FrameDecoder::new();
    rig.run_ms(20).unwrap();
    rig.send(&encode_frame(0, &Message::Connect));
    rig.send(&encode_frame(
        1,
        &Message::Enable {
            request_id: 1,
            enabled: true,
        },
    ));
    for k in 0..10 {
        rig.send(&legs_out(2 + k));
        rig.run_ms(10).unwrap();
    }
    frames(&mut rig, &mut dec);
    assert!(!rig.outputs().all_off(), "the legs move before the hang");
    assert_eq!(rig.resets(), 0);

    rig.request_hang(true);
    let hung_at = rig.time_ms();
    let mut reset_at = None;
    for _ in 0..400 {
        rig.run_ms(1).unwrap();
        if rig.resets() > 0 {
            reset_at = Some(rig.time_ms());
            break;
        }
        // Hung: the outputs stay as the loop left them (no control step runs to stop them).
        assert!(
            !rig.outputs().all_off(),
            "only the hardware watchdog stops a hung loop's outputs ({} ms)",
            rig.time_ms() - hung_at
        );
    }
    let reset_at = reset_at.expect("the hardware watchdog reset the chip");
    rig.request_hang(false);
    let after = reset_at - hung_at;
    // WDTO_120MS: 16384 cycles of the 128 kHz watchdog oscillator, 128 ms nominal.
    eprintln!("hung at {hung_at} ms, reset {after} ms later");
    assert!(
        (100..=140).contains(&after),
        "reset {after} ms after the hang"
    );
    assert!(rig.outputs().all_off(), "every output off at the reset");
    assert!(!rig.outputs().drivers_on, "the drivers asleep");

    rig.run_ms(30).unwrap();
    let boot = frames(&mut rig, &mut dec);
    // The transmit interrupt ran on while the loop hung: what was queued before still left.
    let kinds: Vec<_> = boot
        .iter()
        .map(|f| f.message)
        .skip_while(|m| !matches!(m, Message::Hello { .. }))
        .collect();
    assert!(
        matches!(
            kinds.as_slice(),
            [Message::Hello { .. }, Message::Error { code: 3, detail }, ..] if detail & 0x08 != 0
        ),
        "boot Hello then Error{{3: watchdog reset}}: {kinds:?}"
    );
    assert!(
        kinds.iter().all(|m| !matches!(m, Message::Telemetry(_))),
        "no telemetry before a new Connect (the session was forgotten)"
    );
    assert!(rig.outputs().all_off(), "still off after boot");
    // The board is whole again: a new session streams, forces and all.
    rig.send(&encode_frame(0, &Message::Connect));
    rig.run_ms(100).unwrap();
    let got = frames(&mut rig, &mut dec);
    let telemetry: Vec<_> = got
        .iter()
        .filter_map(|f| match f.message {
            Message::Telemetry(t) => Some(t),
            _ => None,
        })
        .collect();
    assert!(telemetry.len() >= 18, "200 Hz again: {}", telemetry.len());
    let last = telemetry.last().expect("telemetry");
    assert_eq!(
        last.faults & 0x01,
        0,
        "every load cell answers after the reset"
    );
    assert_eq!(last.status & 0x40, 0, "motors disabled until Enable");
}
