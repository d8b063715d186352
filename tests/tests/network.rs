//! The fleet on one network: two agents keep to their own commands and `list` finds both; a late
//! subscriber gets the recent events; a router in the middle with everyone in client mode.

use std::time::Duration;

use stinger_client::{Fleet, Mode, ZenohOptions};
use stinger_proto::mission::{EventKind, OpenArgs, Phase};
use stinger_proto::wire::{EventBody, EventMessage, GoalState};
use stinger_tests::{agent_config, fleet, free_port, loopback, raw_get, robot_on, start_agent};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_agents_never_answer_each_others_commands() {
    let (pa, pb) = (free_port(), free_port());
    let a = start_agent(&agent_config("alpha", pa, &[])).await.unwrap();
    let b = start_agent(&agent_config("bravo", pb, &[pa]))
        .await
        .unwrap();
    let fleet = fleet(&[pa, pb]).await.unwrap();
    let alpha = fleet
        .wait_for_robot("alpha", Duration::from_secs(5))
        .await
        .unwrap();
    let bravo = fleet
        .wait_for_robot("bravo", Duration::from_secs(5))
        .await
        .unwrap();
    assert_eq!(
        fleet.list(Duration::from_secs(1)).await.unwrap(),
        vec!["alpha".to_string(), "bravo".to_string()]
    );

    // Opening alpha moves alpha only.
    let g = alpha.open(OpenArgs::default()).await.unwrap();
    let done = alpha.wait_goal(g, Duration::from_secs(20)).await.unwrap();
    assert_eq!(done.state, GoalState::Succeeded);
    assert_eq!(alpha.status().await.unwrap().phase, Phase::Open);
    let sb = bravo.status().await.unwrap();
    assert_eq!((sb.phase, sb.goal), (Phase::Stowed, None));
    assert_eq!(sb.robot_id, "bravo");

    // A command key answers once, by its own robot; a wildcard over both robots is refused by
    // each, and accepted by none.
    let replies = raw_get(fleet.session(), "fleet/stinger/bravo/cmd/estop", None)
        .await
        .unwrap();
    assert_eq!(replies.len(), 1, "{replies:?}");
    assert!(replies[0].ok);
    let replies = raw_get(fleet.session(), "fleet/stinger/*/cmd/reset", None)
        .await
        .unwrap();
    assert_eq!(replies.len(), 2, "{replies:?}");
    assert!(
        replies
            .iter()
            .all(|r| !r.ok && r.body["code"] == "wildcard_key"),
        "{replies:?}"
    );
    assert_eq!(bravo.status().await.unwrap().phase, Phase::EStop);
    assert_eq!(alpha.status().await.unwrap().phase, Phase::Open);

    b.shutdown("test over").await.unwrap();
    a.shutdown("test over").await.unwrap();
}

fn is_phase_change(e: &EventMessage, to_phase: Phase) -> bool {
    matches!(e.event, EventBody::Controller(EventKind::PhaseChanged { to, .. }) if to == to_phase)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn late_subscriber_gets_the_recent_events() {
    let port = free_port();
    let agent = start_agent(&agent_config("s1", port, &[])).await.unwrap();
    {
        let robot = robot_on(&[port], "s1", Duration::from_secs(5))
            .await
            .unwrap();
        let g = robot.open(OpenArgs::default()).await.unwrap();
        robot.wait_goal(g, Duration::from_secs(20)).await.unwrap();
    }
    // A new session after the fact: the client's event stream starts with the history...
    let late = fleet(&[port]).await.unwrap();
    let robot = late
        .wait_for_robot("s1", Duration::from_secs(5))
        .await
        .unwrap();
    let mut events = robot.events().await.unwrap();
    let mut seen = Vec::new();
    while !seen.iter().any(|e| is_phase_change(e, Phase::Open)) {
        let e = tokio::time::timeout(Duration::from_secs(3), events.next())
            .await
            .expect("history arrives")
            .unwrap();
        seen.push(e);
    }
    assert!(
        matches!(seen[0].event, EventBody::Agent(_)),
        "starts at the agent's start: {:?}",
        seen[0]
    );
    assert!(seen.windows(2).all(|w| w[1].seq == w[0].seq + 1), "no gaps");
    assert!(seen.iter().any(|e| is_phase_change(e, Phase::Opening)));

    // ...and so does a zenoh-ext advanced subscriber, from the publisher's own cache.
    use zenoh_ext::{AdvancedSubscriberBuilderExt, HistoryConfig};
    let sub = late
        .session()
        .declare_subscriber("fleet/stinger/s1/events")
        .history(HistoryConfig::default().detect_late_publishers())
        .await
        .unwrap();
    let mut cached = Vec::new();
    while cached.len() < seen.len() {
        let s = tokio::time::timeout(Duration::from_secs(3), sub.recv_async())
            .await
            .expect("cached events arrive")
            .unwrap();
        let bytes = s.payload().to_bytes();
        let (e, _): (EventMessage, _) =
            stinger_proto::codec::decode(&bytes, &s.encoding().to_string()).unwrap();
        cached.push(e);
    }
    assert_eq!(
        cached.iter().map(|e| e.seq).collect::<Vec<_>>(),
        seen.iter().map(|e| e.seq).collect::<Vec<_>>()
    );
    drop(sub);
    agent.shutdown("test over").await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn through_a_router_in_client_mode() {
    let router_port = free_port();
    let router = ZenohOptions::loopback(Mode::Router, vec![loopback(router_port)], vec![])
        .open()
        .await
        .unwrap();
    let mut config = agent_config("s1", free_port(), &[router_port]);
    config.mode = "client".into();
    config.listen.clear();
    let agent = start_agent(&config).await.unwrap();
    let options = ZenohOptions::loopback(Mode::Client, vec![], vec![loopback(router_port)]);
    let fleet = Fleet::connect(&options, "fleet").await.unwrap();
    let robot = fleet
        .wait_for_robot("s1", Duration::from_secs(5))
        .await
        .unwrap();
    assert_eq!(
        fleet.list(Duration::from_secs(1)).await.unwrap(),
        vec!["s1".to_string()]
    );
    let g = robot.open(OpenArgs::default()).await.unwrap();
    let done = robot.wait_goal(g, Duration::from_secs(20)).await.unwrap();
    assert_eq!(done.state, GoalState::Succeeded);
    let status = robot.status().await.unwrap();
    assert_eq!(status.phase, Phase::Open);
    // Live publications reach a client through the router too.
    let mut statuses = robot.statuses().await.unwrap();
    let s = tokio::time::timeout(Duration::from_secs(3), statuses.next())
        .await
        .expect("a status publication")
        .unwrap();
    assert_eq!(s.phase, Phase::Open);
    agent.shutdown("test over").await.unwrap();
    router.close().await.unwrap();
}
