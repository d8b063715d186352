//! Zone stops in secure mode (`docs/fleet.md`, "Zone stop"; `secure/src/acl.rs`): only a
//! mission subject may stop or clear a zone. An observer's order reaches no robot (its query
//! is dropped at the first hop) and stops nothing; a mission's order stops the Stinger, whose
//! answer passes the access control back; a robot's certificate may answer but not order. A
//! Stinger started during the stop learns it from the other through the policy.

use std::time::Duration;

use stinger_proto::mission::Phase;
use stinger_proto::zone::{ZoneAction, ZoneOrder};
use stinger_tests::secure::{secure_loopback, SecureFleet};
use stinger_tests::{free_port, start_agent};

const WAIT: Duration = Duration::from_secs(10);
const ASK: Duration = Duration::from_secs(2);

fn order(by: &str) -> ZoneOrder {
    ZoneOrder {
        by: by.into(),
        from_m: 0.0,
        to_m: 50.0,
        margin_m: 3.0,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_a_mission_stops_or_clears_a_zone() {
    let certs = SecureFleet::generate("zone", &["s1", "s2"]).unwrap();
    let port = free_port();
    let agent = start_agent(&certs.agent_config("s1", port)).await.unwrap();

    // An observer's stop: nobody hears it, nothing stops.
    let observer = certs.fleet("observer-viewer", port).await.unwrap();
    let watcher = observer.wait_for_robot("s1", WAIT).await.unwrap();
    let report = observer
        .zone("zone-1", ZoneAction::Stop, &order("viewer"), ASK)
        .await
        .unwrap();
    assert!(report.answers.is_empty(), "{report:?}");
    assert_eq!(report.silent, ["stinger/s1"], "{report:?}");
    assert_eq!(watcher.status().await.unwrap().phase, Phase::Stowed);

    // Another Stinger's certificate may answer orders but not send one.
    let s2 = certs.fleet("stinger-s2", port).await.unwrap();
    let report = s2
        .zone("zone-1", ZoneAction::Stop, &order("s2"), ASK)
        .await
        .unwrap();
    assert!(report.answers.is_empty(), "{report:?}");
    assert_eq!(watcher.status().await.unwrap().phase, Phase::Stowed);

    // A mission's stop stops the Stinger, and its answer comes back through the policy.
    let mission = certs.fleet("mission-ops", port).await.unwrap();
    let robot = mission.wait_for_robot("s1", WAIT).await.unwrap();
    let report = mission
        .zone("zone-1", ZoneAction::Stop, &order("ops"), ASK)
        .await
        .unwrap();
    assert!(
        report.silent.is_empty() && report.untrusted.is_empty(),
        "{report:?}"
    );
    assert!(
        report.answers.len() == 1 && report.answers[0].stopped,
        "{report:?}"
    );
    assert_eq!(watcher.status().await.unwrap().phase, Phase::EStop);

    // A Stinger started now learns the stop from s1 through the policy (`zone-learn`).
    let port2 = free_port();
    let late = start_agent(&stinger_agent::config::AgentConfig {
        connect: vec![secure_loopback(port)],
        ..certs.agent_config("s2", port2)
    })
    .await
    .unwrap();
    let mission2 = certs.fleet("mission-ops", port2).await.unwrap();
    let robot2 = mission2.wait_for_robot("s2", WAIT).await.unwrap();
    let learnt = robot2.status().await.unwrap();
    assert_eq!(learnt.phase, Phase::EStop, "{learnt:?}");
    assert_eq!(
        learnt.zone_stop.map(|f| (f.zone, f.by)),
        Some(("zone-1".to_string(), "ops".to_string()))
    );

    // The observer cannot lift it either; the mission can, then the robot's own reset.
    let report = observer
        .zone("zone-1", ZoneAction::Clear, &order("viewer"), ASK)
        .await
        .unwrap();
    assert!(report.answers.is_empty(), "{report:?}");
    assert!(robot.reset().await.is_err(), "still held by the zone");
    let report = mission
        .zone("zone-1", ZoneAction::Clear, &order("ops"), ASK)
        .await
        .unwrap();
    assert!(
        report.answers.len() == 1 && !report.answers[0].stopped,
        "{report:?}"
    );
    robot.reset().await.unwrap();
    assert_eq!(watcher.status().await.unwrap().phase, Phase::Stowed);
    let report = mission2
        .zone("zone-1", ZoneAction::Clear, &order("ops"), ASK)
        .await
        .unwrap();
    assert!(report.answers.iter().all(|a| !a.stopped), "{report:?}");
    robot2.reset().await.unwrap();
    assert_eq!(robot2.status().await.unwrap().phase, Phase::Stowed);
    late.shutdown("test over").await.unwrap();
    agent.shutdown("test over").await.unwrap();
}
