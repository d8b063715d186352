//! A status flood on the agent program: queries past the robot's rate are shed (`busy`,
//! counted in status as `link.queries_shed`) before the control loop's telemetry suffers. The
//! telemetry rate is measured by the agent's own clock (each sample's Zenoh timestamp), so a
//! receiver that is itself starved by the flood does not count as the agent falling behind.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use stinger_proto::wire::{RejectCode, Rejected};
use stinger_tests::{fleet, free_port, loopback, SpawnedAgent};

const AGENT: &str = env!("CARGO_BIN_EXE_stinger-agent-under-test");
/// How long the flood lasts.
const FLOOD: Duration = Duration::from_secs(3);
/// Queries in flight at once: enough to ask well past the robot's rate.
const IN_FLIGHT: usize = 24;
/// The floor of issue 21 (the loop ticks at 250 Hz, one sample a tick).
const MIN_TELEMETRY_HZ: f64 = 240.0;
/// The agent's shedding rate here (`--queries-per-s`): well below what the flood asks on any
/// machine that runs the tests (a slow one asked about 1000 a second, past the default of
/// 1000 only with its burst), so the flood always reaches past it.
const QUERIES_PER_S: f64 = 200.0;

/// What the flood's queries got.
#[derive(Debug, Default, Clone, Copy)]
struct Tally {
    answered: u64,
    busy: u64,
    other: u64,
}

/// `IN_FLIGHT` tasks asking `key` back to back for `FLOOD`.
async fn flood(session: &zenoh::Session, key: &str) -> Tally {
    let tally = Arc::new(Mutex::new(Tally::default()));
    let until = Instant::now() + FLOOD;
    let mut tasks = Vec::new();
    for _ in 0..IN_FLIGHT {
        let (session, key, tally) = (session.clone(), key.to_string(), tally.clone());
        tasks.push(tokio::spawn(async move {
            while Instant::now() < until {
                let Ok(replies) = session.get(&key).timeout(Duration::from_secs(5)).await else {
                    continue;
                };
                while let Ok(reply) = replies.recv_async().await {
                    let mut t = tally.lock().unwrap();
                    match reply.result() {
                        Ok(_) => t.answered += 1,
                        Err(e) => {
                            let bytes = e.payload().to_bytes();
                            match rmp_serde::from_slice::<Rejected>(&bytes) {
                                Ok(r) if r.code == RejectCode::Busy => t.busy += 1,
                                _ => t.other += 1,
                            }
                        }
                    }
                }
            }
        }));
    }
    for t in tasks {
        t.await.unwrap();
    }
    let t = *tally.lock().unwrap();
    t
}

/// The agent's timestamps (seconds) of the telemetry samples received.
type Stamps = Arc<Mutex<Vec<f64>>>;

/// Samples per second of the agent's clock over `stamps`.
fn rate(stamps: &[f64]) -> f64 {
    match (stamps.first(), stamps.last()) {
        (Some(a), Some(b)) if b > a => (stamps.len() - 1) as f64 / (b - a),
        _ => 0.0,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_status_flood_is_shed_before_telemetry_falls_below_240_hz() {
    let port = free_port();
    // Real time: one tick of four control steps every 4 ms, a telemetry sample each.
    let args: Vec<String> = [
        "--id",
        "s1",
        "--listen",
        &loopback(port),
        "--no-scouting",
        "--time-scale",
        "1",
        "--queries-per-s",
        &QUERIES_PER_S.to_string(),
    ]
    .map(String::from)
    .to_vec();
    let agent = SpawnedAgent::spawn(AGENT, &args).unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let robot = fleet
        .wait_for_robot("s1", Duration::from_secs(20))
        .await
        .unwrap();
    let stamps: Stamps = Default::default();
    let into = stamps.clone();
    let _telemetry = fleet
        .session()
        .declare_subscriber(robot.keys().telemetry())
        .callback(move |s: zenoh::sample::Sample| {
            if let Some(ts) = s.timestamp() {
                into.lock().unwrap().push(ts.get_time().as_secs_f64());
            }
        })
        .await
        .unwrap();
    // The agent sees the subscriber (its loop leaves the rest rate) and telemetry flows.
    let deadline = Instant::now() + Duration::from_secs(10);
    while stamps.lock().unwrap().len() < 250 {
        assert!(Instant::now() < deadline, "no telemetry at full rate");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let quiet = {
        let at = stamps.lock().unwrap().len();
        tokio::time::sleep(Duration::from_secs(1)).await;
        rate(&stamps.lock().unwrap()[at..])
    };
    let shed_before = robot.status().await.unwrap().link.queries_shed;

    let from = stamps.lock().unwrap().len();
    let t0 = Instant::now();
    let tally = flood(fleet.session(), &robot.keys().status()).await;
    let flood_s = t0.elapsed().as_secs_f64();
    let during = rate(&stamps.lock().unwrap()[from..]);
    let asked_per_s = (tally.answered + tally.busy + tally.other) as f64 / flood_s;
    // The status cell is rebuilt every tick: one after the last refusal counts it.
    tokio::time::sleep(Duration::from_millis(100)).await;
    let shed = robot.status().await.unwrap().link.queries_shed - shed_before;
    eprintln!(
        "flood: {asked_per_s:.0} queries/s ({} answered, {} busy, {} other); shed by the agent \
         {shed}; telemetry by the agent's clock {quiet:.1} Hz quiet, {during:.1} Hz flooded",
        tally.answered, tally.busy, tally.other
    );
    assert_eq!(tally.other, 0, "every query is answered or refused busy");
    assert!(
        tally.busy > 0 && asked_per_s > 2.0 * QUERIES_PER_S,
        "the flood ({asked_per_s:.0}/s) must ask more than the robot answers"
    );
    // The robot answers no more than its rate (a second's burst, then the rate).
    let most = QUERIES_PER_S * (1.0 + flood_s);
    assert!(
        tally.answered as f64 <= most,
        "{} answered in {flood_s:.1} s at {QUERIES_PER_S}/s (at most {most:.0})",
        tally.answered
    );
    assert_eq!(shed, tally.busy, "status counts every query shed");
    assert!(
        during >= MIN_TELEMETRY_HZ,
        "telemetry fell to {during:.1} Hz under the flood (quiet {quiet:.1} Hz)"
    );
    drop(agent);
}
