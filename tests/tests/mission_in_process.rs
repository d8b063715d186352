//! A full mission over Zenoh against an agent running in this process.

use std::time::Duration;

use stinger_client::ClientError;
use stinger_proto::mission::{BraceArgs, DrillArgs, OpenArgs, Phase};
use stinger_proto::wire::{GoalState, RejectCode, WorkspaceRequest};
use stinger_proto::WorkspaceKind;
use stinger_tests::{agent_config, free_port, robot_on, start_agent};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn open_brace_drill_release_over_zenoh() {
    let port = free_port();
    let agent = start_agent(&agent_config("s1", port, &[])).await.unwrap();
    let robot = robot_on(&[port], "s1", Duration::from_secs(5))
        .await
        .unwrap();
    // Stowed: no current anchors, so the workspace needs them given.
    match robot.workspace(&WorkspaceRequest::default()).await {
        Err(ClientError::Rejected(r)) => assert_eq!(r.code, RejectCode::WrongPhase, "{r}"),
        other => panic!("workspace while stowed: {other:?}"),
    }
    let given = WorkspaceRequest {
        anchors_m: Some([[0.0, 0.0], [-0.758, 1.3125], [0.758, 1.3125]]),
        tol_m: None,
    };
    let ws = robot.workspace(&given).await.unwrap();
    assert_eq!(ws.anchors[1], [-0.758, 1.3125]);
    let t0 = std::time::Instant::now();
    let g = robot.open(OpenArgs::default()).await.unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(20)).await.unwrap();
    eprintln!("open {:?} at {:?}", r.state, t0.elapsed());
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    assert_eq!(robot.status().await.unwrap().phase, Phase::Open);

    let g = robot.brace(BraceArgs::default()).await.unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(30)).await.unwrap();
    eprintln!("brace {:?} at {:?}", r.state, t0.elapsed());
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    let braced = robot.status().await.unwrap();
    assert_eq!(braced.phase, Phase::Braced);
    eprintln!("braced forces {:?}", braced.forces);

    // Braced: the workspace of the current anchors holds the body's own position.
    let ws = robot.workspace(&WorkspaceRequest::default()).await.unwrap();
    assert_ne!(ws.kind, WorkspaceKind::Empty, "{ws:?}");
    let config = robot.config().await.unwrap();
    assert_eq!(config.robot_id, "s1");
    assert_eq!(config.controller["hard_threshold_n"], 140.0);

    let g = robot
        .drill(DrillArgs {
            depth_m: 0.05,
            thrust_n: 300.0,
            align_rad: None,
        })
        .await
        .unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(60)).await.unwrap();
    eprintln!("drill {:?} {:?} at {:?}", r.state, r.message, t0.elapsed());
    let drilled = robot.status().await.unwrap();
    eprintln!("drilled forces {:?}", drilled.forces);

    let g = robot.release().await.unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(30)).await.unwrap();
    eprintln!("release {:?} at {:?}", r.state, t0.elapsed());
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    assert_eq!(robot.status().await.unwrap().phase, Phase::Stowed);
    let last = agent.shutdown("test over").await.unwrap();
    assert_eq!(last.phase, Phase::Stowed);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_running_goal_is_cancelled_by_id() {
    let port = free_port();
    let agent = start_agent(&agent_config("s1", port, &[])).await.unwrap();
    let robot = robot_on(&[port], "s1", Duration::from_secs(5))
        .await
        .unwrap();
    let g = robot.brace(BraceArgs::default()).await.unwrap();
    let running = robot.status().await.unwrap();
    assert_eq!(
        running.goal.as_ref().map(|g| g.state),
        Some(GoalState::Active)
    );
    robot.cancel(g).await.unwrap();
    let end = robot.wait_goal(g, Duration::from_secs(10)).await.unwrap();
    assert_eq!(end.state, GoalState::Cancelled, "{end:?}");
    // Cancelling it again: it is no longer running.
    match robot.cancel(g).await {
        Err(stinger_client::ClientError::Rejected(r)) => {
            assert_eq!(r.code, stinger_proto::wire::RejectCode::UnknownGoal, "{r}")
        }
        other => panic!("second cancel: {other:?}"),
    }
    agent.shutdown("test over").await.unwrap();
}
