//! The loop at rest: it wakes a rest period's worth of ticks at a time, runs every control step
//! all the same, and a command then lands and moves exactly as at full rate. Driven by hand
//! (no thread, no clock): the ticks a wake finds due are given, as [`super::pace`] would.

use std::sync::atomic::{AtomicBool, AtomicU64};
use std::sync::Arc;

use stinger_proto::mission::{Command, Phase};
use stinger_proto::wire::StatusReport;
use tokio::sync::{mpsc, oneshot, watch};

use super::pace::Due;
use super::*;
use crate::config::AgentConfig;

/// A loop over the paper scenario's simulator, as the agent builds it, with its channels.
fn a_loop() -> (
    ControlLoop,
    mpsc::Receiver<TelemetrySample>,
    watch::Receiver<StatusReport>,
) {
    let (l, _requests, telemetry, status) = a_fed_loop();
    (l, telemetry, status)
}

/// [`a_loop`], with the sender of its requests.
fn a_fed_loop() -> (
    ControlLoop,
    std_mpsc::Sender<Request>,
    mpsc::Receiver<TelemetrySample>,
    watch::Receiver<StatusReport>,
) {
    let config = AgentConfig::default();
    let controller = crate::cli::controller_for(&config).expect("controller");
    let backend = crate::cli::backend_for(&config).expect("backend");
    let first = report::status_report(
        "s1",
        0,
        &controller.status(),
        &SensorFrame::default(),
        LinkHealth::default(),
    );
    let (status_tx, status_rx) = watch::channel(first);
    let (events_tx, _events_rx) = mpsc::unbounded_channel();
    // Room for every sample of the test: a dropped one would not show a difference.
    let (telemetry_tx, telemetry_rx) = mpsc::channel(100_000);
    let (requests_tx, requests_rx) = std_mpsc::channel();
    let params = LoopParams {
        robot_id: "s1".into(),
        backend_name: "sim".into(),
        pacing: config.pacing(),
        nominal_dt_s: 1.0 / config.loop_hz,
        holder_remote: false,
        rest_hz: config.rest_hz(),
    };
    let out = Outputs {
        status: status_tx,
        events: events_tx,
        telemetry: telemetry_tx,
        telemetry_watched: Arc::new(AtomicBool::new(false)),
        queries_shed: Arc::new(AtomicU64::new(0)),
    };
    let mut l = ControlLoop::new(controller, backend, params, requests_rx, out);
    l.stepper
        .start(l.backend.as_mut(), &mut l.controller)
        .expect("start");
    (l, requests_tx, telemetry_rx, status_rx)
}

fn ticks(n: u64) -> Due {
    Due {
        ticks: n,
        overrun: false,
    }
}

/// Everything a step changes that the test can see: the newest frame (the simulated world's
/// truth through its seeded noise), the controller's state, the setpoints and the clock. Debug
/// prints a float's shortest exact digits, so equal text is equal bits.
fn state_of(l: &ControlLoop) -> String {
    format!(
        "{:?} {:?} {:?} {}",
        l.frame,
        l.controller.status(),
        l.controller.last_setpoints(),
        l.stepper.time_s().to_bits()
    )
}

fn brace(l: &mut ControlLoop) {
    let (reply, answer) = oneshot::channel();
    assert!(l
        .serve(Request::Command {
            command: Command::Brace(Default::default()),
            reply,
        })
        .is_none());
    answer
        .blocking_recv()
        .expect("answered")
        .expect("brace accepted");
}

#[test]
fn at_rest_the_loop_wakes_a_25th_as_often_and_steps_exactly_as_at_full_rate() {
    let (mut full, _t1, _s1) = a_loop();
    let (mut rest, mut rest_telemetry, _s2) = a_loop();
    let spt = full.params.pacing.steps_per_tick();
    // 10 s of rest: 2500 ticks, one wake each at full rate, 100 wakes of 25 ticks at rest.
    assert!(rest.at_rest(), "stowed, no goal, nobody watching");
    for _ in 0..2500 {
        full.run_ticks(ticks(1), spt, false);
    }
    for _ in 0..100 {
        rest.run_ticks(ticks(25), spt, true);
    }
    assert_eq!(full.wakes, 2500);
    assert_eq!(
        rest.wakes, 100,
        "the loop's wakes at rest are bounded by the rest rate"
    );
    assert_eq!(rest.step, full.step, "every control step still runs");
    assert_eq!(rest.step, 10_000);
    assert_eq!(state_of(&rest), state_of(&full));
    // One telemetry sample per wake at rest.
    let mut samples = 0;
    while rest_telemetry.try_recv().is_ok() {
        samples += 1;
    }
    assert_eq!(samples, 100);

    // A command to the idle robot is answered and moves it exactly as at full rate.
    brace(&mut full);
    brace(&mut rest);
    assert!(!rest.at_rest(), "a goal runs: full rate");
    for tick in 0..20_000 {
        full.run_ticks(ticks(1), spt, false);
        rest.run_ticks(ticks(1), spt, false);
        if tick % 500 == 0 {
            assert_eq!(state_of(&rest), state_of(&full), "tick {tick}");
        }
    }
    assert_eq!(state_of(&rest), state_of(&full));
    assert_ne!(
        rest.controller.phase(),
        Phase::Stowed,
        "the brace moved the legs"
    );
}

#[test]
fn the_loop_keeps_its_full_tick_while_anyone_watches_telemetry_or_a_goal_runs() {
    let (mut l, _t, _s) = a_loop();
    assert!(l.at_rest());
    l.out.telemetry_watched.store(true, Ordering::Relaxed);
    assert!(
        !l.at_rest(),
        "a telemetry subscriber gets every tick's sample"
    );
    l.out.telemetry_watched.store(false, Ordering::Relaxed);
    brace(&mut l);
    assert!(!l.at_rest(), "a goal runs");
    l.params.rest_hz = None;
    assert!(!l.at_rest(), "hardware never rests");
}

#[test]
fn at_rest_a_stop_lands_before_the_ticks_owed_and_any_other_command_after_them() {
    // 20 ms of ticks have fallen due when each request comes (the rest period is longer).
    let run = |command: Command| {
        let (mut l, requests, _t, _s) = a_fed_loop();
        assert!(l.at_rest());
        let tick_hz = l.params.pacing.tick_hz().unwrap_or(1000.0);
        let period = Duration::from_secs_f64(1.0 / tick_hz);
        let rest_ticks = TickClock::rest_ticks_for(tick_hz, l.params.rest_hz);
        assert!(rest_ticks > 10, "{rest_ticks}");
        let mut clock = TickClock::new(Instant::now() - period * 5, period, rest_ticks);
        let (reply, answer) = oneshot::channel();
        requests.send(Request::Command { command, reply }).unwrap();
        let spt = l.params.pacing.steps_per_tick();
        assert_eq!(l.serve_requests(&mut clock, spt), None);
        let _ = answer.blocking_recv().expect("answered");
        (l.step, l.controller.phase())
    };
    let (stop_step, stop_phase) = run(Command::Estop);
    assert_eq!(stop_phase, Phase::EStop);
    assert_eq!(stop_step, 0, "the stop waited for no owed tick");
    let (open_step, open_phase) = run(Command::Open(Default::default()));
    assert_eq!(open_phase, Phase::Opening);
    assert!(open_step > 0, "the owed ticks ran before the command");
}
