//! The agent program itself, as a child process: a full mission with its phases and forces
//! checked, a clean stop on SIGTERM, and a killed agent's liveliness token going away.

use std::time::Duration;

use stinger_client::fleet::Presence;
use stinger_proto::mission::{BraceArgs, DrillArgs, EventKind, OpenArgs, Phase};
use stinger_proto::wire::{EventBody, GoalState};
use stinger_proto::Leg;
use stinger_tests::{agent_args, fleet, free_port, robot_on, SpawnedAgent};

const AGENT: &str = env!("CARGO_BIN_EXE_stinger-agent-under-test");

/// `value` within `tol` (relative) of `want`.
fn near(value: f64, want: f64, tol: f64) -> bool {
    (value - want).abs() <= tol * want
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn full_mission_against_the_agent_program() {
    let port = free_port();
    let mut agent = SpawnedAgent::spawn(AGENT, &agent_args("s1", port)).unwrap();
    let robot = robot_on(&[port], "s1", Duration::from_secs(10))
        .await
        .unwrap();
    let mut events = robot.events().await.unwrap();

    let g = robot.open(OpenArgs::default()).await.unwrap();
    assert_eq!(
        robot
            .wait_goal(g, Duration::from_secs(20))
            .await
            .unwrap()
            .state,
        GoalState::Succeeded
    );
    let g = robot.brace(BraceArgs::default()).await.unwrap();
    assert_eq!(
        robot
            .wait_goal(g, Duration::from_secs(30))
            .await
            .unwrap()
            .state,
        GoalState::Succeeded
    );
    let braced = robot.status().await.unwrap();
    assert_eq!(braced.phase, Phase::Braced);
    // The paper: about 140 N on each side leg and 280 N on the central leg after hard bracing.
    let f = braced.forces.leg_force_n;
    assert!(near(f[Leg::Central.index()], 280.0, 0.2), "{f:?}");
    assert!(near(f[Leg::Left.index()], 140.0, 0.2), "{f:?}");
    assert!(near(f[Leg::Right.index()], 140.0, 0.2), "{f:?}");

    let g = robot
        .drill(DrillArgs {
            depth_m: 0.05,
            thrust_n: 1200.0,
            align_rad: None,
        })
        .await
        .unwrap();
    let drilled = robot.wait_goal(g, Duration::from_secs(60)).await.unwrap();
    // Either the hole is done or the drill halted at the safety limit; never a fault.
    assert!(
        matches!(drilled.state, GoalState::Succeeded | GoalState::Halted),
        "{drilled:?}"
    );
    let g = robot.release().await.unwrap();
    assert_eq!(
        robot
            .wait_goal(g, Duration::from_secs(30))
            .await
            .unwrap()
            .state,
        GoalState::Succeeded
    );
    assert_eq!(robot.status().await.unwrap().phase, Phase::Stowed);

    // Every phase of the mission went by on `events`, in order.
    let mut phases = Vec::new();
    while phases.last() != Some(&Phase::Stowed) {
        let e = tokio::time::timeout(Duration::from_secs(3), events.next())
            .await
            .unwrap()
            .unwrap();
        if let EventBody::Controller(EventKind::PhaseChanged { to, .. }) = e.event {
            phases.push(to);
        }
    }
    let want = [
        Phase::Opening,
        Phase::Open,
        Phase::InitialBracing,
        Phase::HardBracing,
        Phase::Braced,
        Phase::Drilling,
        Phase::Braced,
        Phase::Releasing,
        Phase::Stowed,
    ];
    let mut rest = phases.iter();
    for p in want {
        assert!(
            rest.any(|q| *q == p),
            "{p} missing or out of order in {phases:?}"
        );
    }

    let status = agent.terminate(Duration::from_secs(10)).unwrap();
    assert!(
        status.is_some_and(|s| s.success()),
        "clean exit on SIGTERM: {status:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killed_agent_loses_its_liveliness_token() {
    let port = free_port();
    let mut agent = SpawnedAgent::spawn(AGENT, &agent_args("doomed", port)).unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let mut presence = fleet.presence().await.unwrap();
    assert_eq!(
        next(&mut presence).await,
        Presence {
            id: "doomed".into(),
            alive: true
        }
    );
    assert_eq!(
        fleet.list(Duration::from_secs(1)).await.unwrap(),
        vec!["doomed".to_string()]
    );
    agent.child.kill().unwrap();
    agent.child.wait().unwrap();
    assert_eq!(
        next(&mut presence).await,
        Presence {
            id: "doomed".into(),
            alive: false
        }
    );
    assert!(fleet.list(Duration::from_secs(1)).await.unwrap().is_empty());
}

async fn next(p: &mut stinger_client::fleet::PresenceStream) -> Presence {
    tokio::time::timeout(Duration::from_secs(10), p.next())
        .await
        .expect("a presence change")
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_while_drilling_stops_the_drill_and_holds_the_brace() {
    let port = free_port();
    let mut agent = SpawnedAgent::spawn(AGENT, &agent_args("s2", port)).unwrap();
    let robot = robot_on(&[port], "s2", Duration::from_secs(10))
        .await
        .unwrap();
    let g = robot.brace(BraceArgs::default()).await.unwrap();
    assert_eq!(
        robot
            .wait_goal(g, Duration::from_secs(30))
            .await
            .unwrap()
            .state,
        GoalState::Succeeded
    );
    let mut events = robot.events().await.unwrap();
    robot
        .drill(DrillArgs {
            depth_m: 0.05,
            thrust_n: 1200.0,
            align_rad: None,
        })
        .await
        .unwrap();
    robot
        .wait_status("drilling", Duration::from_secs(30), |s| {
            s.phase == Phase::Drilling
        })
        .await
        .unwrap();
    let status = agent.terminate(Duration::from_secs(10)).unwrap();
    assert!(
        status.is_some_and(|s| s.success()),
        "clean exit on SIGTERM: {status:?}"
    );
    // The last event says the agent stopped, and where the robot was left: braced, not
    // drilling, every leg still pressing on the rock.
    let last = loop {
        let e = tokio::time::timeout(Duration::from_secs(3), events.next())
            .await
            .unwrap()
            .unwrap();
        if matches!(
            e.event,
            EventBody::Agent(stinger_proto::wire::AgentEvent::Stopping { .. })
        ) {
            break e;
        }
    };
    assert!(
        last.phase.is_braced_family() && last.phase != Phase::Drilling,
        "{last:?}"
    );
    assert!(
        last.leg_force_n.iter().all(|f| *f > 100.0),
        "brace held: {last:?}"
    );
}

/// The agent's memory high-water mark (VmHWM), MiB, from /proc.
fn high_water_mib(pid: u32) -> f64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let kib: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap();
    kib / 1024.0
}

/// Query payloads past the robot's reassembly cap (`stinger_client::limits`) are dropped by
/// Zenoh before the agent holds them: no reply, the agent's memory high-water mark grows by far
/// less than one payload, and the link stays up (the next status is answered).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn oversize_payloads_are_dropped_before_the_agent_holds_them() {
    const PAYLOAD_MIB: usize = 32;
    let port = free_port();
    let agent = SpawnedAgent::spawn(AGENT, &agent_args("s1", port)).unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let robot = fleet
        .wait_for_robot("s1", Duration::from_secs(10))
        .await
        .unwrap();
    // Each payload is well past the cap, so a cap that did not hold shows in the high-water mark.
    const _: () =
        assert!(PAYLOAD_MIB * 1024 * 1024 > 4 * stinger_client::limits::ROBOT_MAX_MESSAGE_BYTES);
    robot.status().await.unwrap();
    let before = high_water_mib(agent.child.id());
    let big = vec![b' '; PAYLOAD_MIB * 1024 * 1024];
    let key = "fleet/stinger/s1/cmd/open";
    // Every reply but Zenoh's own "Timeout" error (the agent's refusal would be a reply).
    let send = || async {
        let replies = fleet
            .session()
            .get(key)
            .payload(big.clone())
            .encoding(zenoh::bytes::Encoding::APPLICATION_JSON)
            .timeout(Duration::from_secs(5))
            .await
            .unwrap();
        let mut answered = 0;
        while let Ok(reply) = replies.recv_async().await {
            let timed_out = reply
                .result()
                .err()
                .is_some_and(|e| e.payload().try_to_string().is_ok_and(|t| t == "Timeout"));
            answered += usize::from(!timed_out);
        }
        answered
    };
    let (a, b, c) = tokio::join!(send(), send(), send());
    assert_eq!((a, b, c), (0, 0, 0), "an oversize payload was answered");
    let after = high_water_mib(agent.child.id());
    assert!(
        after - before < PAYLOAD_MIB as f64 / 2.0,
        "the agent's high-water mark grew {before:.0} -> {after:.0} MiB for three {PAYLOAD_MIB} MiB \
         payloads"
    );
    assert_eq!(robot.status().await.unwrap().phase, Phase::Stowed);
}
