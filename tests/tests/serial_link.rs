//! The whole mission over the serial link: the agent's `SerialBackend` on the real `serialport`
//! code path, against the firmware emulator on a pseudo-terminal.

use std::time::{Duration, Instant};

use stinger_agent::serial_backend::{SerialBackend, SerialConfig};
use stinger_control::backend::{Backend, LinkHealth};
use stinger_control::controller::{Controller, ControllerConfig, Input};
use stinger_control::runner::{paper_plan, Outcome, RunOptions, Runner};
use stinger_proto::mission::{Command, FaultReason, Phase};
use stinger_proto::RobotSpec;
use stinger_tests::Emulator;

const EMULATOR: &str = env!("CARGO_BIN_EXE_stinger-firmware-emu-under-test");

/// One emulated mission at a time: each runs the physics in real time (scaled), so parallel ones
/// would compete for the two cores and miss their deadlines.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serialised() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

/// The test's link time-out: the hardware default (100 ms) with room for a loaded test machine.
const LINK_TIMEOUT: Duration = Duration::from_millis(500);

fn backend(path: &str) -> SerialBackend {
    let config = SerialConfig {
        link_timeout: LINK_TIMEOUT,
        ..SerialConfig::new(path)
    };
    SerialBackend::new(config, RobotSpec::default())
}

fn controller() -> Controller {
    // Telemetry carries forces in 0.1 N steps, so an unloaded sensor may repeat its reading
    // exactly: the bit-identical "frozen" check is for noisy full-resolution sensors.
    let config = ControllerConfig {
        force_noise_expected: false,
        ..ControllerConfig::default()
    };
    Controller::new(config, RobotSpec::default()).expect("paper config")
}

#[test]
fn full_mission_over_the_pseudo_terminal() {
    let _one = serialised();
    let emu = Emulator::spawn(EMULATOR, &[]);
    let options = RunOptions {
        max_time_s: 400.0,
        ..RunOptions::default()
    };
    let report = Runner::new(backend(&emu.path), controller(), paper_plan(), options)
        .expect("serial link up")
        .run();
    assert!(
        matches!(
            report.outcome,
            Outcome::Done {
                phase: Phase::Braced
            }
        ),
        "{:?}",
        report.outcome
    );
    let seen: Vec<Phase> = report.phases.iter().map(|p| p.phase).collect();
    for phase in [
        Phase::Opening,
        Phase::InitialBracing,
        Phase::HardBracing,
        Phase::Drilling,
    ] {
        assert!(seen.contains(&phase), "{phase:?} missing from {seen:?}");
    }
    let hard = report
        .phases
        .iter()
        .find(|p| p.phase == Phase::HardBracing)
        .unwrap();
    assert!(
        hard.leg_force_n.iter().all(|f| *f > 100.0),
        "braced hard: {:?}",
        hard.leg_force_n
    );
}

#[test]
fn cable_pulled_during_hard_bracing_faults_then_recovers_after_reset() {
    let _one = serialised();
    let mut emu = Emulator::spawn(EMULATOR, &[]);
    let mut b = backend(&emu.path);
    b.connect().expect("link up");
    let mut c = controller();
    let mut plan: Vec<Command> = paper_plan();
    plan.reverse();
    let started = Instant::now();
    let mut pulled_at: Option<Instant> = None;
    let mut fault_after: Option<Duration> = None;
    let mut held_lengths: Option<[f64; 3]> = None;
    let mut reset_sent = false;
    let mut t = 0.0;
    loop {
        assert!(
            started.elapsed() < Duration::from_secs(150),
            "mission stuck in {:?}",
            c.phase()
        );
        let rest = matches!(c.phase(), Phase::Stowed | Phase::Open | Phase::Braced);
        if rest && c.pending_events().is_empty() {
            if let Some(cmd) = plan.pop() {
                c.command(t, cmd).expect("plan command accepted");
            } else if reset_sent {
                break;
            }
        }
        let frame = b.read();
        let sp = match &frame {
            Ok(f) => {
                t = f.time_s;
                c.step(t, Input::Frame(f))
            }
            // As the agent's loop does: no new frame, no new time.
            Err(_) => c.step(t, Input::LinkLost),
        };
        let _ = b.write(&sp);
        c.drain_events().for_each(drop);
        if c.phase() == Phase::HardBracing && pulled_at.is_none() {
            emu.send("pause 1.5");
            pulled_at = Some(Instant::now());
        }
        if c.phase() == Phase::Fault && fault_after.is_none() {
            fault_after = pulled_at.map(|p| p.elapsed());
            assert_eq!(
                c.fault(),
                Some(FaultReason::LinkLost {
                    phase: Phase::HardBracing
                }),
                "{:?}",
                c.fault()
            );
        }
        if fault_after.is_some() && !reset_sent {
            if let Ok(f) = &frame {
                if b.link_health() == LinkHealth::Up {
                    // The link is back: nothing moved while the robot was in Fault.
                    let first = *held_lengths.get_or_insert(f.leg_length_m);
                    for (k, (now, held)) in f.leg_length_m.iter().zip(first).enumerate() {
                        assert!((now - held).abs() < 2e-4, "leg {k} moved in Fault");
                    }
                    if Instant::now() > pulled_at.unwrap() + Duration::from_millis(2500) {
                        c.command(t, Command::Reset)
                            .expect("reset once the link is back");
                        reset_sent = true;
                        // Hard bracing starts over from wherever the legs are.
                        plan = paper_plan();
                        plan.reverse();
                    }
                }
            }
        }
    }
    let fault_after = fault_after.expect("the lost link was noticed");
    assert!(
        fault_after < LINK_TIMEOUT + Duration::from_millis(300),
        "fault {fault_after:?} after the pull"
    );
    emu.expect_line("EVENT watchdog_tripped", Duration::from_secs(1));
    assert_eq!(
        c.phase(),
        Phase::Braced,
        "mission completed after the reset"
    );
    assert!(b.link_counters().reconnects >= 1 || b.link_counters().seq_gaps > 0);
}

#[test]
fn bit_errors_are_counted_and_never_acted_upon() {
    let _one = serialised();
    let mut emu = Emulator::spawn(EMULATOR, &["--ber", "1e-4", "--seed", "7"]);
    let options = RunOptions {
        max_time_s: 400.0,
        ..RunOptions::default()
    };
    let mut runner =
        Runner::new(backend(&emu.path), controller(), paper_plan(), options).expect("link up");
    let outcome = loop {
        if let Some(o) = runner.step() {
            break o.clone();
        }
    };
    assert!(
        matches!(
            outcome,
            Outcome::Done {
                phase: Phase::Braced
            }
        ),
        "{outcome:?}"
    );
    let agent = runner.backend().link_counters();
    let s = emu.stats();
    let sent = s["to_agent"]["frames"].as_u64().unwrap();
    let corrupted = s["to_agent"]["frames_corrupted"].as_u64().unwrap();
    assert!(corrupted > 10, "the link did corrupt frames: {s}");
    // Frames still in flight when the stats were taken may not have been read yet.
    assert!(
        agent.frames + corrupted <= sent,
        "no corrupted frame was accepted: {agent:?} {s}"
    );
    assert!(
        agent.bad_frames * 2 >= corrupted,
        "every corruption was noticed: {agent:?} {s}"
    );
    let fw_bad = s["firmware_bad_frames"].as_u64().unwrap();
    let fw_good = s["firmware_good_frames"].as_u64().unwrap();
    let to_fw = s["to_firmware"]["frames"].as_u64().unwrap();
    let to_fw_bad = s["to_firmware"]["frames_corrupted"].as_u64().unwrap();
    assert!(
        fw_good + to_fw_bad <= to_fw && fw_bad * 2 >= to_fw_bad,
        "firmware side: {s}"
    );
}

/// One control step as the agent's loop takes it: read, step the controller, write.
fn control_step(b: &mut SerialBackend, c: &mut Controller, t: &mut f64) -> bool {
    let frame = b.read();
    let sp = match &frame {
        Ok(f) => {
            assert!(f.time_s >= *t, "the controller's time never runs backwards");
            *t = f.time_s;
            c.step(*t, Input::Frame(f))
        }
        Err(_) => c.step(*t, Input::LinkLost),
    };
    let _ = b.write(&sp);
    c.drain_events().for_each(drop);
    frame.is_ok()
}

#[test]
fn a_board_reset_while_braced_is_a_lost_link_and_the_brace_holds() {
    let _one = serialised();
    let mut emu = Emulator::spawn(EMULATOR, &[]);
    let mut b = backend(&emu.path);
    b.connect().expect("link up");
    let mut c = controller();
    let mut t = 0.0;
    let started = Instant::now();
    c.command(t, Command::Brace(Default::default()))
        .expect("brace");
    while c.phase() != Phase::Braced {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "stuck in {:?}",
            c.phase()
        );
        control_step(&mut b, &mut c, &mut t);
    }
    let braced_forces = c.status().leg_force_n;
    emu.send("reset");
    emu.expect_line("EVENT board_reset", Duration::from_secs(2));
    let reset_at = Instant::now();
    while c.phase() != Phase::Fault {
        assert!(
            reset_at.elapsed() < Duration::from_secs(2),
            "the reboot went unnoticed"
        );
        control_step(&mut b, &mut c, &mut t);
    }
    assert!(
        matches!(c.fault(), Some(FaultReason::LinkLost { .. })),
        "{:?}",
        c.fault()
    );
    // The agent reconnects by itself; the controller waits for reset, and the legs hold.
    while !(b.link_health() == LinkHealth::Up && control_step(&mut b, &mut c, &mut t)) {
        assert!(reset_at.elapsed() < Duration::from_secs(10), "no reconnect");
    }
    assert!(b.link_counters().reconnects >= 1, "{:?}", b.link_counters());
    for _ in 0..50 {
        control_step(&mut b, &mut c, &mut t);
    }
    assert_eq!(c.phase(), Phase::Fault, "nothing resumes before reset");
    c.command(t, Command::Reset)
        .expect("reset once the link is back");
    for _ in 0..50 {
        control_step(&mut b, &mut c, &mut t);
    }
    assert_eq!(
        c.phase(),
        Phase::Braced,
        "the self-locking legs kept the brace"
    );
    for (now, before) in c.status().leg_force_n.iter().zip(braced_forces) {
        assert!((now - before).abs() < 0.2 * before, "{now} vs {before}");
    }
}
