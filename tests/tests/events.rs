//! Events over the network, as the contract says: one gapless sequence from the agent's start
//! (`seq` 0) to its stop; a client that starts watching mid-mission sees every event once and in
//! order (history from the publisher's cache, then live); events missed on the live path (a
//! router gone for a while) are recovered; the goal state in status is the controller's, the
//! same the events tell.

use std::time::Duration;

use stinger_client::{EventStream, Fleet, Mode, Robot, ZenohOptions};
use stinger_proto::mission::{BraceArgs, EventKind, GoalId, OpenArgs, Phase};
use stinger_proto::wire::{AgentEvent, EventBody, EventMessage, GoalState};
use stinger_tests::{agent_config, fleet, free_port, loopback, start_agent};

/// The next event within `within`, or a panic naming what was awaited.
async fn next(events: &mut EventStream, what: &str, within: Duration) -> EventMessage {
    match tokio::time::timeout(within, events.next()).await {
        Ok(Ok(e)) => e,
        Ok(Err(e)) => panic!("{what}: {e}"),
        Err(_) => panic!("{what}: no event within {within:?}"),
    }
}

/// Events until (and with) the first for which `last` holds.
async fn until(
    events: &mut EventStream,
    what: &str,
    last: impl Fn(&EventMessage) -> bool,
) -> Vec<EventMessage> {
    let mut seen = Vec::new();
    loop {
        let e = next(events, what, Duration::from_secs(20)).await;
        let done = last(&e);
        seen.push(e);
        if done {
            return seen;
        }
    }
}

fn ends(goal: GoalId) -> impl Fn(&EventMessage) -> bool {
    move |e| e.finished_goal().is_some_and(|(id, _)| id == goal)
}

fn is_stopping(e: &EventMessage) -> bool {
    matches!(e.event, EventBody::Agent(AgentEvent::Stopping { .. }))
}

fn seqs(events: &[EventMessage]) -> Vec<u64> {
    events.iter().map(|e| e.seq).collect()
}

async fn robot(fleet: &Fleet) -> Robot {
    fleet
        .wait_for_robot("s1", Duration::from_secs(10))
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_watcher_from_mid_mission_sees_every_event_once_in_order() {
    let port = free_port();
    let agent = start_agent(&agent_config("s1", port, &[])).await.unwrap();
    let commander = fleet(&[port]).await.unwrap();
    let robot_c = robot(&commander).await;
    let open = robot_c.open(OpenArgs::default()).await.unwrap();
    robot_c
        .wait_goal(open, Duration::from_secs(20))
        .await
        .unwrap();
    let brace = robot_c.brace(BraceArgs::default()).await.unwrap();
    robot_c
        .wait_status("bracing", Duration::from_secs(20), |s| {
            matches!(s.phase, Phase::InitialBracing | Phase::HardBracing)
        })
        .await
        .unwrap();

    // A second client starts watching while the brace runs: history and live events overlap.
    let watcher = fleet(&[port]).await.unwrap();
    let robot_w = robot(&watcher).await;
    let mut events = robot_w.events().await.unwrap();
    let mut seen = until(&mut events, "the brace's end", ends(brace)).await;
    let done = robot_c
        .wait_goal(brace, Duration::from_secs(30))
        .await
        .unwrap();
    assert_eq!(done.state, GoalState::Succeeded, "{done:?}");

    // The goal in status is the controller's, and says what the goal's end event says.
    let status = robot_w.status().await.unwrap();
    let from_event = seen.last().and_then(EventMessage::finished_goal_status);
    assert_eq!(status.goal.as_ref(), from_event.as_ref());
    assert_eq!(status.goal.as_ref(), Some(&done));
    assert_eq!(done.verb, stinger_proto::mission::Verb::Brace);

    // A plain client's `events` query answers the same cache, as one list.
    let listed = seqs(&robot_w.recent_events().await.unwrap());
    assert_eq!(listed, (0..listed.len() as u64).collect::<Vec<_>>());
    assert!(listed.starts_with(&seqs(&seen)), "{listed:?}");

    agent.shutdown("test over").await.unwrap();
    seen.extend(until(&mut events, "the agent's stop", is_stopping).await);
    assert_eq!(
        seqs(&seen),
        (0..seen.len() as u64).collect::<Vec<_>>(),
        "every event once, in order, from 0"
    );
    assert!(
        matches!(&seen[0].event, EventBody::Agent(AgentEvent::Started { robot_id }) if robot_id == "s1"),
        "the run starts with the agent's start: {:?}",
        seen[0]
    );
    let accepted = seen.iter().any(|e| {
        matches!(e.event, EventBody::Controller(EventKind::GoalAccepted { goal_id, .. }) if goal_id == brace)
    });
    assert!(accepted, "the brace's acceptance came from history");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn events_missed_while_the_router_was_gone_are_recovered() {
    // The agent listens for the commander and connects to a router; the watcher reaches the
    // agent only through that router.
    let (agent_port, router_port) = (free_port(), free_port());
    let router_options = ZenohOptions::loopback(Mode::Router, vec![loopback(router_port)], vec![]);
    let router = router_options.open().await.unwrap();
    let agent = start_agent(&agent_config("s1", agent_port, &[router_port]))
        .await
        .unwrap();
    let commander = fleet(&[agent_port]).await.unwrap();
    let robot_c = robot(&commander).await;
    let watcher = Fleet::connect(
        &ZenohOptions::loopback(Mode::Client, vec![], vec![loopback(router_port)]),
        "fleet",
    )
    .await
    .unwrap();
    let robot_w = robot(&watcher).await;
    let mut events = robot_w.events().await.unwrap();

    let open = robot_c.open(OpenArgs::default()).await.unwrap();
    let mut seen = until(&mut events, "the open's end", ends(open)).await;

    // The router goes: the brace's events go out while the watcher cannot hear them.
    router.close().await.unwrap();
    let brace = robot_c.brace(BraceArgs::default()).await.unwrap();
    let done = robot_c
        .wait_goal(brace, Duration::from_secs(30))
        .await
        .unwrap();
    assert_eq!(done.state, GoalState::Succeeded, "{done:?}");
    let router = router_options.open().await.unwrap();

    // Back: the publisher's heartbeat shows what was missed and the watcher asks its cache.
    let before = seen.len();
    let rest = until(&mut events, "the brace's end, recovered", ends(brace)).await;
    let brace_accepted = rest.iter().any(|e| {
        matches!(e.event, EventBody::Controller(EventKind::GoalAccepted { goal_id, .. }) if goal_id == brace)
    });
    assert!(
        brace_accepted,
        "the brace's start, sent while the router was gone, came back"
    );
    seen.extend(rest);
    // (Through a router, the late-joiner history at the start can lose the race with the first
    // live event, so the watcher's sequence is checked from its first event on.)
    let first = seen[0].seq;
    assert_eq!(
        seqs(&seen),
        (first..first + seen.len() as u64).collect::<Vec<_>>(),
        "recovered events fill the gap, each once"
    );
    assert!(
        seen.len() > before + 5,
        "the brace made events: {:?}",
        seqs(&seen)
    );
    drop(events);
    agent.shutdown("test over").await.unwrap();
    router.close().await.unwrap();
}
