//! Zone stops over loopback (docs/fleet.md, "Zone stop"): a Stinger and a deployment robot
//! (a program of its own) answer one order; the robot in the zone (the Stinger, which does not
//! know its station, takes every stop as its own) is stopped before it answers, the one
//! outside keeps the fence and is stopped as it drives into the zone, before the zone proper;
//! `reset` is refused until the zone is cleared, then each robot's own reset moves it again.
//! Every robot logs each order with who sent it. A stranger answering in a robot's name is not
//! counted, and a bad order is refused naming its field and changes nothing.

use std::time::Duration;

use stinger_agent::config::{AgentConfig, HolderMode};
use stinger_client::{ClientError, Fleet, Mode, ZenohOptions};
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::robot::{RobotEvent, RobotEventMessage};
use stinger_proto::mission::Phase;
use stinger_proto::wire::{AgentEvent, EventBody, NoArgs, RejectCode};
use stinger_proto::zone::{ZoneAction, ZoneAnswer, ZoneOrder};
use stinger_tests::{
    agent_config, fleet, fleet_robot_args, free_port, loopback, raw_get, start_agent, SpawnedAgent,
};

const DEPLOYER: &str = env!("CARGO_BIN_EXE_deployment-robot-under-test");
const TIME_SCALE: f64 = 50.0;
const WAIT: Duration = Duration::from_secs(60);
const ASK: Duration = Duration::from_secs(3);

fn order(from_m: f64, to_m: f64) -> ZoneOrder {
    ZoneOrder {
        by: "shift-boss".into(),
        from_m,
        to_m,
        margin_m: 3.0,
    }
}

fn answer<'a>(answers: &'a [ZoneAnswer], robot: &str) -> &'a ZoneAnswer {
    answers
        .iter()
        .find(|a| a.robot == robot)
        .unwrap_or_else(|| panic!("no answer from {robot}: {answers:?}"))
}

fn refused_code<T: std::fmt::Debug>(r: Result<T, ClientError>) -> RejectCode {
    match r {
        Err(ClientError::Rejected(r)) => r.code,
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_zone_stop_holds_every_robot_in_it_until_cleared_and_reset() {
    let port = free_port();
    let config = AgentConfig {
        holder: HolderMode::Remote,
        ..agent_config("s1", port, &[])
    };
    let agent = start_agent(&config).await.unwrap();
    let d_port = free_port();
    let mut deployer = SpawnedAgent::spawn(
        DEPLOYER,
        &fleet_robot_args("d1", d_port, &[port], TIME_SCALE, &["--max-speed-mps", "2"]),
    )
    .unwrap();
    // A stranger on the network, which will answer in the Stinger's name.
    let s_port = free_port();
    let stranger = zenoh::open(
        ZenohOptions::loopback(Mode::Peer, vec![loopback(s_port)], vec![])
            .to_config()
            .unwrap(),
    )
    .await
    .unwrap();
    // It answers every clear in the Stinger's name; its token, declared after the queryable on
    // the same link, says when the fleet's session has heard of both.
    let forged = stranger
        .declare_queryable("fleet/zone/*/clear")
        .callback(|q| {
            let a = serde_json::json!({"robot": "stinger/s1", "zone": "zone-1", "action": "clear",
                "stopped": false, "stopped_by_zone": null, "station_m": 5.0, "note": "all clear"});
            let bytes = rmp_serde::to_vec_named(&a).unwrap_or_default();
            let key = q.key_expr().clone();
            tokio::spawn(async move {
                let _ = q.reply(key, bytes).await;
            });
        })
        .await
        .unwrap();
    let probe = stranger
        .liveliness()
        .declare_token("fleet/stranger/probe")
        .await
        .unwrap();
    let fleet: Fleet = fleet(&[port, d_port, s_port]).await.unwrap();
    let heard = tokio::time::timeout(WAIT, async {
        while fleet
            .session()
            .liveliness()
            .get("fleet/stranger/probe")
            .await
            .unwrap()
            .recv_async()
            .await
            .is_err()
        {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await;
    assert!(heard.is_ok(), "the fleet never heard the stranger");
    let stinger = fleet.wait_for_robot("s1", WAIT).await.unwrap();
    let d = fleet.deployer("d1").unwrap();
    d.wait_present(&fleet, WAIT).await.unwrap();
    let mut s_events = stinger.events().await.unwrap();
    let mut d_events = d.events::<RobotEventMessage>().await.unwrap();

    // A bad order is refused by each robot, naming the field, and stops nobody.
    let bad =
        rmp_serde::to_vec_named(&serde_json::json!({"by": "x", "from_m": 30.0, "to_m": 20.0}))
            .unwrap();
    let replies = raw_get(
        fleet.session(),
        "fleet/zone/zone-1/stop",
        Some((bad, Some("application/msgpack"))),
    )
    .await
    .unwrap();
    assert_eq!(replies.len(), 2, "{replies:?}");
    for r in &replies {
        assert!(!r.ok, "{r:?}");
        assert_eq!(r.body["code"], "out_of_range", "{r:?}");
        assert!(
            r.body["reason"].as_str().unwrap().starts_with("to_m"),
            "{r:?}"
        );
    }
    assert_eq!(stinger.status().await.unwrap().phase, Phase::Stowed);
    // A query meant for other keys that the zone queryable's key also meets is not an order:
    // only the two status queryables answer it.
    let replies = raw_get(fleet.session(), "fleet/*/*/status", None)
        .await
        .unwrap();
    assert_eq!(replies.len(), 2, "{replies:?}");
    assert!(replies.iter().all(|r| r.ok), "{replies:?}");

    // Stop 20-30 m: the deployer at the depot (0 m) is outside, the Stinger does not know
    // where it is. Each answer comes after its robot's loop applied the order.
    let report = fleet
        .zone("zone-1", ZoneAction::Stop, &order(20.0, 30.0), ASK)
        .await
        .unwrap();
    assert!(
        report.silent.is_empty() && report.untrusted.is_empty(),
        "{report:?}"
    );
    let s = answer(&report.answers, "stinger/s1");
    assert!(s.stopped && s.station_m.is_none(), "{s:?}");
    let da = answer(&report.answers, "deployer/d1");
    assert!(!da.stopped && da.station_m == Some(0.0), "{da:?}");
    assert_eq!(stinger.status().await.unwrap().phase, Phase::EStop);
    assert_eq!(refused_code(stinger.reset().await), RejectCode::ZoneStopped);

    // The deployer drives for 25 m and is stopped at the fence (17 m with the margin), before
    // the zone proper.
    d.goal("goto", &serde_json::json!({"station_m": 25.0}))
        .await
        .unwrap();
    let ds: DeployerStatus = d
        .wait_status("the deployer stopped", WAIT, |s: &DeployerStatus| {
            s.state == "e_stop"
        })
        .await
        .unwrap();
    assert!(
        (17.0..20.0).contains(&ds.station_m),
        "stopped at {} m",
        ds.station_m
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    let later: DeployerStatus = d.status().await.unwrap();
    assert_eq!(later.station_m, ds.station_m, "nothing moves it");
    assert_eq!(
        refused_code(d.command("reset", &NoArgs {}).await),
        RejectCode::ZoneStopped
    );
    assert_eq!(
        refused_code(
            d.command("goto", &serde_json::json!({"station_m": 0.0}))
                .await
        ),
        RejectCode::WrongPhase
    );

    // The stranger's answer in the Stinger's name is not counted; the clear reaches both.
    let report = fleet
        .zone("zone-1", ZoneAction::Clear, &order(0.0, 0.0), ASK)
        .await
        .unwrap();
    assert_eq!(report.untrusted.len(), 1, "{report:?}");
    assert!(report.answers.iter().all(|a| !a.stopped), "{report:?}");
    let s = answer(&report.answers, "stinger/s1");
    assert!(s.note.contains("cleared by shift-boss"), "{s:?}");
    drop((forged, probe));

    // Each robot's own reset, then it moves again.
    stinger.reset().await.unwrap();
    d.command("reset", &NoArgs {}).await.unwrap();
    let g = d
        .goal("goto", &serde_json::json!({"station_m": 25.0}))
        .await
        .unwrap();
    let ds: DeployerStatus = d
        .wait_status("arrived", WAIT, |s: &DeployerStatus| {
            s.goal
                .as_ref()
                .is_some_and(|x| x.goal_id == g && x.state.is_final())
        })
        .await
        .unwrap();
    assert_eq!(ds.station_m, 25.0);

    // Both logs say who stopped and cleared.
    let mut zone_events = Vec::new();
    while zone_events.len() < 2 {
        let e = tokio::time::timeout(WAIT, s_events.next())
            .await
            .expect("the Stinger's zone events")
            .unwrap();
        if let EventBody::Agent(AgentEvent::Zone(z)) = e.event {
            zone_events.push(z);
        }
    }
    assert_eq!(
        zone_events
            .iter()
            .map(|z| (z.action, z.by.as_str(), z.stopped_now))
            .collect::<Vec<_>>(),
        vec![
            (ZoneAction::Stop, "shift-boss", true),
            (ZoneAction::Clear, "shift-boss", false)
        ]
    );
    let mut zone_events = Vec::new();
    while zone_events.len() < 3 {
        let e = tokio::time::timeout(WAIT, d_events.next())
            .await
            .expect("the deployer's zone events")
            .unwrap();
        if let RobotEvent::Zone(z) = e.event {
            zone_events.push(z);
        }
    }
    // Heard the stop (not in it), came into it (stopped), heard the clear.
    assert_eq!(
        zone_events
            .iter()
            .map(|z| (z.action, z.stopped, z.stopped_now))
            .collect::<Vec<_>>(),
        vec![
            (ZoneAction::Stop, false, false),
            (ZoneAction::Stop, true, true),
            (ZoneAction::Clear, false, false)
        ]
    );
    assert!(zone_events.iter().all(|z| z.by == "shift-boss"));

    let _ = deployer.terminate(Duration::from_secs(5));
    agent.shutdown("test done").await.unwrap();
    stranger.close().await.unwrap();
}

/// A robot started after a stop learns it from the robots already up (docs/fleet.md, "Zone
/// stop"): a Stinger started while a zone it may be in (it does not know its station) is
/// stopped is stopped before its token is up, says who stopped the zone, and its reset is
/// refused until the clear; a deployment robot started at the depot, in a stopped zone there,
/// is stopped the same way. A peer that answers the fences query with garbage changes nothing.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_started_after_a_stop_learns_it_from_the_fleet() {
    let port = free_port();
    let s1 = start_agent(&agent_config("s1", port, &[])).await.unwrap();
    let first = fleet(&[port]).await.unwrap();
    first.wait_for_robot("s1", WAIT).await.unwrap();
    let report = first
        .zone("zone-1", ZoneAction::Stop, &order(20.0, 30.0), ASK)
        .await
        .unwrap();
    assert!(answer(&report.answers, "stinger/s1").stopped, "{report:?}");
    first
        .zone("depot", ZoneAction::Stop, &order(-2.0, 2.0), ASK)
        .await
        .unwrap();

    // A liar whose fences are not fences.
    let l_port = free_port();
    let liar = zenoh::open(
        ZenohOptions::loopback(Mode::Peer, vec![loopback(l_port)], vec![])
            .to_config()
            .unwrap(),
    )
    .await
    .unwrap();
    let lies = liar
        .declare_queryable("fleet/zone/fences")
        .callback(|q| {
            let key = q.key_expr().clone();
            tokio::spawn(async move {
                let _ = q.reply(key, b"\xc1 not msgpack".to_vec()).await;
            });
        })
        .await
        .unwrap();

    let s2_port = free_port();
    let s2 = start_agent(&agent_config("s2", s2_port, &[port, l_port]))
        .await
        .unwrap();
    let d_port = free_port();
    let mut deployer = SpawnedAgent::spawn(
        DEPLOYER,
        &fleet_robot_args("d1", d_port, &[port], TIME_SCALE, &[]),
    )
    .unwrap();
    // Started, it is stopped already: the token the client waits for comes after the learning.
    let fleet = fleet(&[port, s2_port, d_port]).await.unwrap();
    let d = fleet.deployer("d1").unwrap();
    d.wait_present(&fleet, WAIT).await.unwrap();
    let ds: DeployerStatus = d.status().await.unwrap();
    assert_eq!(ds.state, "e_stop", "{ds:?}");
    assert_eq!(ds.zone_stop.map(|f| f.zone).as_deref(), Some("depot"));
    let late = fleet.wait_for_robot("s2", WAIT).await.unwrap();
    let status = late.status().await.unwrap();
    assert_eq!(status.phase, Phase::EStop, "{status:?}");
    let fence = status.zone_stop.expect("the zone stop behind its stop");
    assert_eq!(
        (fence.zone.as_str(), fence.by.as_str()),
        ("zone-1", "shift-boss")
    );
    assert_eq!((fence.from_m, fence.to_m), (17.0, 33.0), "the margin kept");
    assert_eq!(refused_code(late.reset().await), RejectCode::ZoneStopped);
    let learnt: Vec<_> = late
        .recent_events()
        .await
        .unwrap()
        .into_iter()
        .filter_map(|e| match e.event {
            EventBody::Agent(AgentEvent::Zone(z)) => Some(z),
            _ => None,
        })
        .collect();
    assert!(
        learnt
            .iter()
            .any(|z| z.zone == "zone-1" && z.by == "shift-boss" && z.stopped_now),
        "{learnt:?}"
    );

    // The clears reach it as any robot (the depot's stop holds a Stinger that does not know
    // its station too); then each robot's own reset moves it again.
    let report = fleet
        .zone("zone-1", ZoneAction::Clear, &order(0.0, 0.0), ASK)
        .await
        .unwrap();
    let a = answer(&report.answers, "stinger/s2");
    assert_eq!(a.stopped_by_zone.as_deref(), Some("depot"), "{report:?}");
    assert_eq!(
        refused_code(d.command("reset", &NoArgs {}).await),
        RejectCode::ZoneStopped,
        "the depot is still stopped"
    );
    let report = fleet
        .zone("depot", ZoneAction::Clear, &order(0.0, 0.0), ASK)
        .await
        .unwrap();
    assert!(report.answers.iter().all(|a| !a.stopped), "{report:?}");
    assert_eq!(report.answers.len(), 3, "{report:?}");
    d.command("reset", &NoArgs {}).await.unwrap();
    late.reset().await.unwrap();
    assert_ne!(late.status().await.unwrap().phase, Phase::EStop);
    assert!(late.status().await.unwrap().zone_stop.is_none());
    drop(lies);
    let _ = deployer.terminate(Duration::from_secs(5));
    s2.shutdown("test done").await.unwrap();
    s1.shutdown("test done").await.unwrap();
    liar.close().await.unwrap();
}
