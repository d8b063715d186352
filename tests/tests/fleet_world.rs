//! The Stinger's side of the fleet over Zenoh (docs/fleet.md), beyond the hand-over: a need
//! raised by a low battery and met by a refill in the simulated world; bad world requests
//! refused by name; an agent whose holder is the world's own takes no holder reports.

use std::time::Duration;

use stinger_agent::config::AgentConfig;
use stinger_client::SimWorld;
use stinger_proto::fleet::{ResupplyArgs, SimGrip, SimRefill, Supply};
use stinger_proto::mission::EventKind;
use stinger_proto::wire::{AgentEvent, EventBody, EventMessage, StatusReport};
use stinger_tests::{agent_config, event_kind as kind, fleet, free_port, raw_get, start_agent};

/// A scenario file: the paper's drift with a small battery, so the idle draw runs it low.
fn small_battery_scenario(dir: &std::path::Path) -> String {
    let file = dir.join("small-battery.toml");
    std::fs::write(
        &file,
        "name = \"small-battery\"\n[tunnel]\nshape = \"rectangle\"\nwidth_m = 1.4\nheight_m = 1.55\n\
         [placement]\nx_m = 0.0\ny_m = 0.75\nyaw_rad = 0.0\n[power]\nbattery_energy_j = 400.0\n\
         idle_power_w = 5.0\n",
    )
    .unwrap();
    file.to_string_lossy().into_owned()
}

/// The next event of one of `kinds`, within a time-out.
async fn next_of(events: &mut stinger_client::EventStream, kinds: &[&str]) -> EventMessage {
    let wait = async {
        loop {
            let e = events.next().await.expect("event");
            if kinds.contains(&kind(&e).as_str()) {
                return e;
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(30), wait)
        .await
        .unwrap_or_else(|_| panic!("no {kinds:?} in time"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_low_battery_raises_a_need_that_a_refill_meets() {
    let dir = std::env::temp_dir().join(format!("stinger-fleet-needs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let port = free_port();
    let config = AgentConfig {
        scenario: Some(small_battery_scenario(&dir)),
        ..agent_config("s1", port, &[])
    };
    let agent = start_agent(&config).await.unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let robot = fleet
        .wait_for_robot("s1", Duration::from_secs(5))
        .await
        .unwrap();
    let world = SimWorld::new(fleet.session().clone(), "fleet", "s1").unwrap();
    let mut events = robot.events().await.unwrap();
    // 400 J at 5 W: below 20 % after 64 s of mission time.
    let raised = next_of(&mut events, &["need_raised"]).await;
    match raised.event {
        EventBody::Controller(EventKind::NeedRaised {
            supply,
            level,
            threshold,
        }) => {
            assert_eq!(supply, Supply::Battery);
            assert!(level < threshold && threshold == 0.2, "{level} {threshold}");
        }
        other => panic!("{other:?}"),
    }
    let s: StatusReport = robot.status().await.unwrap();
    assert_eq!(s.needs.len(), 1, "{:?}", s.needs);
    assert_eq!(s.needs[0].supply, Supply::Battery);
    // The support robot says what it does, then does it in the world.
    robot
        .resupply(&ResupplyArgs {
            by: "p1".into(),
            supplies: vec![Supply::Battery],
        })
        .await
        .unwrap();
    let said = next_of(&mut events, &["resupplied"]).await;
    assert!(
        matches!(&said.event, EventBody::Agent(AgentEvent::Resupplied { by, .. }) if by == "p1"),
        "{said:?}"
    );
    let refilled = world
        .refill(&SimRefill {
            supplies: vec![Supply::Battery],
        })
        .await
        .unwrap();
    assert_eq!(refilled.consumables.battery_energy_j, 400.0);
    let met = next_of(&mut events, &["need_met"]).await;
    assert!(matches!(
        met.event,
        EventBody::Controller(EventKind::NeedMet {
            supply: Supply::Battery
        })
    ));
    assert!(robot.status().await.unwrap().needs.is_empty());
    agent.shutdown("test over").await.unwrap();
    std::fs::remove_dir_all(&dir).ok();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_world_requests_are_refused_by_name_and_a_world_holder_takes_no_reports() {
    let port = free_port();
    let agent = start_agent(&agent_config("s1", port, &[])).await.unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let robot = fleet
        .wait_for_robot("s1", Duration::from_secs(5))
        .await
        .unwrap();
    let session = fleet.session();
    let sim = |act: &str| format!("fleet/sim/stinger/s1/{act}");
    let json = Some("application/json");
    let cases: Vec<(String, &str, &str, &str)> = vec![
        (
            sim("place"),
            r#"{"pose": {"x_m": 0, "y_m": 0.75, "yaw_rad": 0}}"#,
            "malformed_payload",
            "section_m",
        ),
        (
            sim("grip"),
            r#"{"action": "squeeze"}"#,
            "malformed_payload",
            "squeeze",
        ),
        (
            sim("grip"),
            r#"{"action": "ease", "load_fraction": 1.5}"#,
            "out_of_range",
            "load_fraction",
        ),
        (
            sim("grip"),
            r#"{"action": "grip", "force": 3}"#,
            "unknown_field",
            "force",
        ),
        (
            sim("refill"),
            r#"{"supplies": []}"#,
            "out_of_range",
            "supplies",
        ),
        (
            sim("refill"),
            r#"{"supplies": ["coffee"]}"#,
            "malformed_payload",
            "coffee",
        ),
        (
            sim("place"),
            r#"{"section_m": [[0,0],[1,0],[0,1]], "pose": {"x_m": 5, "y_m": 5, "yaw_rad": 0},
                "gravity_mps2": [0, -9.81], "friction_mu": 0.6, "station_m": 1}"#,
            "out_of_range",
            "pose = 5 is out of range",
        ),
        (sim("teleport"), "{}", "unknown_verb", "place, grip, refill"),
        (sim("*"), "{}", "wildcard_key", "wildcard"),
        (
            "fleet/stinger/s1/cmd/holder/d1".into(),
            r#"{"holder_id": "d1", "load_fraction": 1}"#,
            "unavailable",
            "--holder remote",
        ),
        (
            "fleet/stinger/s1/cmd/holder".into(),
            r#"{"holder_id": "d1", "load_fraction": 1}"#,
            "out_of_range",
            "cmd/holder/{holder_id}",
        ),
        (
            "fleet/stinger/s1/cmd/holder/d2".into(),
            r#"{"holder_id": "d1", "load_fraction": 1}"#,
            "out_of_range",
            "holder_id",
        ),
        (
            "fleet/stinger/s1/cmd/resupply".into(),
            r#"{"by": "p 1", "supplies": ["bit"]}"#,
            "out_of_range",
            "by",
        ),
    ];
    let before = robot.status().await.unwrap();
    for (key, payload, code, names) in cases {
        let replies = raw_get(session, &key, Some((payload.as_bytes().to_vec(), json)))
            .await
            .unwrap();
        assert_eq!(replies.len(), 1, "{key} {payload}: {replies:?}");
        let r = &replies[0];
        assert!(!r.ok, "{key} {payload}: {r:?}");
        assert_eq!(r.body["code"], code, "{key} {payload}: {r:?}");
        let reason = r.body["reason"].as_str().unwrap_or_default();
        assert!(reason.contains(names), "{key} {payload}: {reason}");
    }
    let after = robot.status().await.unwrap();
    assert_eq!((after.phase, after.goal), (before.phase, before.goal));
    // The world's own grip is the holder here, and it still holds.
    let grip = SimWorld::new(session.clone(), "fleet", "s1")
        .unwrap()
        .grip(SimGrip::Report)
        .await
        .unwrap();
    assert_eq!(grip.load_fraction, 1.0);
    assert_eq!(
        after.holder.map(|h| h.holder_id),
        Some(stinger_proto::wire::WORLD_HOLDER_ID.to_string())
    );
    agent.shutdown("test over").await.unwrap();
}
