//! A simulated gate over loopback (docs/fleet.md, "Gates"): a light curtain in the mine file,
//! run as a device on its own session. Its beam broken, it stops the zone it guards: the
//! deployment robot driving in that zone is stopped within 100 ms of the trip by its own
//! stamp, the one at the depot keeps the fence and goes on, the Stinger (which does not know its
//! station) takes the stop as its own; each one's event and status name the gate. The stop
//! latches: a reset is refused until a person clears the zone. A bad trip is refused naming
//! its field and stops nobody; a gate that is not there is not answered for.

use std::time::Duration;

use stinger_agent::config::{AgentConfig, HolderMode};
use stinger_client::{ClientError, Fleet, Mode, ZenohOptions};
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::gate::Gate;
use stinger_fleet::mine::Mine;
use stinger_fleet::robot::{RobotEvent, RobotEventMessage};
use stinger_node::gate::serve_gate;
use stinger_node::zone::now_unix_ms;
use stinger_proto::mission::Phase;
use stinger_proto::wire::{NoArgs, RejectCode};
use stinger_proto::zone::{ZoneAction, ZoneOrder};
use stinger_tests::{
    agent_config, fleet, fleet_robot_args, free_port, loopback, raw_get, start_agent, SpawnedAgent,
};

const DEPLOYER: &str = env!("CARGO_BIN_EXE_deployment-robot-under-test");
const TIME_SCALE: f64 = 50.0;
const WAIT: Duration = Duration::from_secs(60);
const ASK: Duration = Duration::from_secs(3);

/// The sample mine (depot 0-5 | zone-0 5-12 | bay-15 | zone-1 18-39 | bay-42 | zone-2 45-70),
/// read from its file, with its curtain at 30 m.
fn sample_curtain() -> Gate {
    let mine = Mine::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fleet/mines/koutzi-sample.toml"
    )))
    .unwrap();
    let gates = mine.gates();
    assert_eq!(gates.len(), 1, "{gates:?}");
    gates[0].clone()
}

fn refused_code<T: std::fmt::Debug>(r: Result<T, ClientError>) -> RejectCode {
    match r {
        Err(ClientError::Rejected(r)) => r.code,
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_tripped_gate_stops_its_zone_until_a_person_clears_it() {
    let port = free_port();
    let config = AgentConfig {
        holder: HolderMode::Remote,
        ..agent_config("s1", port, &[])
    };
    let agent = start_agent(&config).await.unwrap();
    let (p1, p2) = (free_port(), free_port());
    let slow = ["--max-speed-mps", "0.5"];
    let mut d1 = SpawnedAgent::spawn(
        DEPLOYER,
        &fleet_robot_args("d1", p1, &[port], TIME_SCALE, &slow),
    )
    .unwrap();
    let mut d2 = SpawnedAgent::spawn(
        DEPLOYER,
        &fleet_robot_args("d2", p2, &[port, p1], TIME_SCALE, &slow),
    )
    .unwrap();
    let ports = [port, p1, p2];
    // The gate, from the mine file, on a session of its own (a device on the network): it
    // listens, since the robots are peers that do not route for each other.
    let gate = sample_curtain();
    assert_eq!(
        (gate.name.as_str(), gate.zones[0].name.as_str()),
        ("curtain-30", "zone-1")
    );
    let g_port = free_port();
    let device_options = ZenohOptions::loopback(
        Mode::Peer,
        vec![loopback(g_port)],
        ports.iter().map(|p| loopback(*p)).collect(),
    );
    let device_session = Fleet::connect(&device_options, "fleet").await.unwrap();
    let device = serve_gate(&device_session, gate.spec(3.0), ASK)
        .await
        .unwrap();
    let fleet: Fleet = fleet(&[port, p1, p2, g_port]).await.unwrap();
    let stinger = fleet.wait_for_robot("s1", WAIT).await.unwrap();
    let (a, b) = (fleet.deployer("d1").unwrap(), fleet.deployer("d2").unwrap());
    a.wait_present(&fleet, WAIT).await.unwrap();
    b.wait_present(&fleet, WAIT).await.unwrap();

    // A trip that says nobody broke the beam is refused, naming the field; nobody stops.
    let bad = rmp_serde::to_vec_named(&serde_json::json!({"by": ""})).unwrap();
    let replies = raw_get(
        fleet.session(),
        "fleet/gate/curtain-30/trip",
        Some((bad, Some("application/msgpack"))),
    )
    .await
    .unwrap();
    assert_eq!(replies.len(), 1, "{replies:?}");
    assert!(!replies[0].ok, "{replies:?}");
    assert!(
        replies[0].body["reason"]
            .as_str()
            .unwrap()
            .starts_with("by "),
        "{replies:?}"
    );
    assert_ne!(stinger.status().await.unwrap().phase, Phase::EStop);
    // No gate of that name: nobody answers for it.
    assert!(matches!(
        fleet.trip_gate("curtain-99", "test", ASK).await,
        Err(ClientError::NoReply { .. })
    ));

    // d1 drives into zone-1 (slowly: it is still driving there when the beam breaks).
    a.goal("goto", &serde_json::json!({"station_m": 36.0}))
        .await
        .unwrap();
    a.wait_status("d1 in zone-1", WAIT, |s: &DeployerStatus| {
        (22.0..30.0).contains(&s.station_m)
    })
    .await
    .unwrap();
    let moving: DeployerStatus = a.status().await.unwrap();
    assert_ne!(moving.state, "e_stop", "{moving:?}");
    let mut d1_events = a.events::<RobotEventMessage>().await.unwrap();

    // The beam broken: the gate stops zone-1.
    let sent_ms = now_unix_ms().unwrap();
    let answer = fleet
        .trip_gate("curtain-30", "a person walking in", ASK + ASK)
        .await
        .unwrap();
    assert_eq!(answer.gate, "curtain-30");
    assert_eq!(answer.tripped_by, "a person walking in");
    let z = &answer.zones[0];
    assert_eq!(z.zone, "zone-1");
    let mut stopped = z.stopped.clone();
    stopped.sort();
    assert_eq!(stopped, ["deployer/d1", "stinger/s1"], "{answer:?}");
    assert_eq!(z.outside, ["deployer/d2"], "{answer:?}");
    assert!(z.silent.is_empty() && z.refused.is_empty(), "{answer:?}");

    // d1's own stamp: within 100 ms of the trip; the event names the gate.
    let event = loop {
        let e = tokio::time::timeout(WAIT, d1_events.next())
            .await
            .expect("d1's zone event")
            .unwrap();
        if let RobotEvent::Zone(z) = e.event {
            break z;
        }
    };
    assert!(
        event.stopped_now && event.by == "gate/curtain-30",
        "{event:?}"
    );
    let delay_ms = event.at_unix_ms.unwrap() as i64 - sent_ms as i64;
    assert!(
        (0..100).contains(&delay_ms),
        "stopped {delay_ms} ms after the trip"
    );

    // Stopped where it was, and held there; its status and the Stinger's name the gate.
    let held: DeployerStatus = a
        .wait_status("d1 stopped", WAIT, |s: &DeployerStatus| s.state == "e_stop")
        .await
        .unwrap();
    assert!((22.0..39.0).contains(&held.station_m), "{held:?}");
    tokio::time::sleep(Duration::from_millis(300)).await;
    let later: DeployerStatus = a.status().await.unwrap();
    assert_eq!(later.station_m, held.station_m, "nothing moves it");
    assert_eq!(
        later.zone_stop.as_ref().map(|f| f.by.as_str()),
        Some("gate/curtain-30")
    );
    let s = stinger.status().await.unwrap();
    assert_eq!(s.phase, Phase::EStop);
    assert_eq!(
        s.zone_stop.map(|f| f.by).as_deref(),
        Some("gate/curtain-30")
    );
    // d2 at the depot goes on: it drives to bay-15, outside the fence (15 m < 18 - 3).
    let g = b
        .goal("goto", &serde_json::json!({"station_m": 14.0}))
        .await
        .unwrap();
    b.wait_status("d2 arrived", WAIT, |s: &DeployerStatus| {
        s.goal
            .as_ref()
            .is_some_and(|x| x.goal_id == g && x.state.is_final())
    })
    .await
    .unwrap();

    // The stop latches: the beam is long restored, and the reset is still refused.
    assert_eq!(
        refused_code(a.command("reset", &NoArgs {}).await),
        RejectCode::ZoneStopped
    );
    assert_eq!(refused_code(stinger.reset().await), RejectCode::ZoneStopped);
    // Tripped again while stopped: the same stop, nothing new moves or stops.
    let again = fleet
        .trip_gate("curtain-30", "again", ASK + ASK)
        .await
        .unwrap();
    assert_eq!(again.zones[0].outside, ["deployer/d2"], "{again:?}");

    // A person clears the zone; each robot's own reset moves it again.
    let clear = ZoneOrder {
        by: "shift-boss".into(),
        from_m: 0.0,
        to_m: 0.0,
        margin_m: 0.0,
    };
    let report = fleet
        .zone("zone-1", ZoneAction::Clear, &clear, ASK)
        .await
        .unwrap();
    assert!(report.answers.iter().all(|a| !a.stopped), "{report:?}");
    a.command("reset", &NoArgs {}).await.unwrap();
    stinger.reset().await.unwrap();
    let g = a
        .goal("goto", &serde_json::json!({"station_m": 36.0}))
        .await
        .unwrap();
    let arrived: DeployerStatus = a
        .wait_status("d1 arrived", WAIT, |s: &DeployerStatus| {
            s.goal
                .as_ref()
                .is_some_and(|x| x.goal_id == g && x.state.is_final())
        })
        .await
        .unwrap();
    assert_eq!(arrived.station_m, 36.0);

    drop(device);
    let _ = d1.terminate(Duration::from_secs(5));
    let _ = d2.terminate(Duration::from_secs(5));
    agent.shutdown("test done").await.unwrap();
}
