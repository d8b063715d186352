//! A Stinger has one holder, and nobody else can take over or fake its hand-over (issue 19),
//! over loopback with scouting off, in plain and in secure mode:
//!
//! - a peer with no deployment robot's session token cannot report a grip; a second live
//!   deployment robot's report is refused naming the holder; a holder that falls silent is no
//!   grip once its report is stale (`release` refused), and is heard again when it speaks;
//! - a second holder speaking during a hand-over faults the brace, and the real holder is asked
//!   for (and keeps) its full grip: no `brace_verified`;
//! - a deployment robot's `grip` of a Stinger another deployment robot holds is refused naming
//!   it, and the real holder's repeated reports keep the grip fresh;
//! - in secure mode a deployment robot's certificate cannot report in another's name at all.

use std::time::Duration;

use stinger_agent::config::{AgentConfig, HolderMode};
use stinger_client::{ClientError, EventStream, Fleet, Robot, SimWorld, ZenohOptions};
use stinger_fleet::deployer::DeployerStatus;
use stinger_proto::codec::{self, Format};
use stinger_proto::fleet::{HolderArgs, SimGrip, HOLDER_STALE_AFTER_S};
use stinger_proto::mission::{BraceArgs, Command, EventKind, Phase};
use stinger_proto::wire::{AgentEvent, EventBody, GoalState, RejectCode};
use stinger_tests::holder::HandHolder;
use stinger_tests::secure::{secure_loopback, SecureFleet};
use stinger_tests::{
    agent_config, fleet, fleet_robot_args, free_port, raw_get, start_agent, SpawnedAgent,
};

const SITE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sim-backend/scenarios/koutzi-plan.toml"
);
const MINE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../fleet/mines/koutzi-sample.toml"
);
const DEPLOYER: &str = env!("CARGO_BIN_EXE_deployment-robot-under-test");
const TIME_SCALE: f64 = 50.0;
const WAIT: Duration = Duration::from_secs(30);

fn remote(config: AgentConfig) -> AgentConfig {
    AgentConfig {
        scenario: Some(SITE.into()),
        holder: HolderMode::Remote,
        time_scale: TIME_SCALE,
        ..config
    }
}

fn refused(result: Result<impl std::fmt::Debug, ClientError>) -> (RejectCode, String) {
    match result {
        Err(ClientError::Rejected(r)) => (r.code, r.reason),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stranger_cannot_report_a_grip_a_second_holder_is_refused_and_silence_is_no_grip() {
    let port = free_port();
    let agent = start_agent(&remote(agent_config("s1", port, &[])))
        .await
        .unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let robot = fleet.wait_for_robot("s1", WAIT).await.unwrap();
    // Braced with nobody holding it (no hand-over): retracting would now drop it.
    let g = robot.brace(BraceArgs::default()).await.unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(60)).await.unwrap();
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");

    // A peer that is no deployment robot on the network says it grips: refused.
    let evil = HolderArgs {
        holder_id: "evil".into(),
        load_fraction: 1.0,
        moved_m: 0.0,
        station_m: None,
    };
    let (code, reason) = refused(robot.holder(&evil).await);
    assert_eq!(code, RejectCode::HolderOffline, "{reason}");
    assert!(reason.contains("evil"), "{reason}");
    assert_eq!(refused(robot.release().await).0, RejectCode::NotHeld);
    assert!(robot.status().await.unwrap().holder.is_none());

    // The real holder grips; a second live deployment robot is refused, naming it.
    let d1 = HandHolder::declare(fleet.session(), "fleet", "d1", robot.clone())
        .await
        .unwrap();
    let d2 = HandHolder::declare(fleet.session(), "fleet", "d2", robot.clone())
        .await
        .unwrap();
    d1.report(1.0, 0.0, None).await.unwrap();
    let (code, reason) = refused(d2.report(1.0, 0.0, None).await);
    assert_eq!(code, RejectCode::HeldByOther, "{reason}");
    assert!(reason.contains("held by d1"), "{reason}");
    let s = robot.status().await.unwrap();
    let h = s.holder.expect("the bound holder");
    assert_eq!((h.holder_id.as_str(), h.load_fraction), ("d1", 1.0));
    assert_eq!(
        s.phase,
        Phase::Braced,
        "a refused report faults nothing at rest"
    );

    // The holder falls silent: once its report is stale it is no grip.
    d1.fall_silent().await;
    let s = robot
        .wait_status("the holder's report stale", WAIT, |s| {
            s.holder.as_ref().is_some_and(|h| h.stale)
        })
        .await
        .unwrap();
    let h = s.holder.unwrap();
    assert!(h.age_s > HOLDER_STALE_AFTER_S, "{h:?}");
    let (code, reason) = refused(robot.release().await);
    assert_eq!(code, RejectCode::NotHeld, "{reason}");
    assert_eq!(robot.status().await.unwrap().phase, Phase::Braced);
    // Stale is still bound: the second robot may not take over.
    assert_eq!(
        refused(d2.report(1.0, 0.0, None).await).0,
        RejectCode::HeldByOther
    );
    let said_stale = robot.recent_events().await.unwrap().into_iter().any(|e| {
        matches!(&e.event, EventBody::Agent(AgentEvent::HolderStale { holder_id, .. }) if holder_id == "d1")
    });
    assert!(said_stale, "no holder_stale event");

    // Heard again, the grip counts again: the release goes through.
    d1.report(1.0, 0.0, None).await.unwrap();
    let g = robot.release().await.unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(60)).await.unwrap();
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    assert_eq!(robot.status().await.unwrap().phase, Phase::Stowed);
    drop((d1, d2));
    agent.shutdown("test over").await.unwrap();
}

/// The next `holder_requested` on `events`, failing on a `brace_verified` before it.
async fn next_request(events: &mut EventStream) -> f64 {
    let wait = async {
        loop {
            let e = events.next().await.expect("event");
            match e.event {
                EventBody::Controller(EventKind::HolderRequested { load_fraction }) => {
                    return load_fraction
                }
                EventBody::Controller(EventKind::BraceVerified) => {
                    panic!("brace verified while the real holder still grips")
                }
                _ => {}
            }
        }
    };
    tokio::time::timeout(WAIT, wait)
        .await
        .expect("no holder request in time")
}

/// The real holder `d1` grips, the brace (commanded and followed on `robot`) starts its hand-over, `d1` eases one step as asked;
/// then `attack` speaks for another holder. The brace must fault `holder_changed` with `d1`
/// asked for its full grip, and `d1` (which grips again as asked) still carries the body.
async fn hand_over_under_attack<F, Fut>(robot: &Robot, world: &SimWorld, d1: &HandHolder, attack: F)
where
    F: FnOnce() -> Fut,
    Fut: std::future::Future<Output = ()>,
{
    let mut events = robot.events().await.unwrap();
    d1.report(1.0, 0.0, None).await.unwrap();
    let goal = stinger_tests::goal_as(robot, Command::Brace(BraceArgs::default()), "attack-brace")
        .await
        .unwrap();
    let first = next_request(&mut events).await;
    assert!(first < 1.0, "the hand-over eases first: {first}");
    let eased = world
        .grip(SimGrip::Ease {
            load_fraction: first,
        })
        .await
        .unwrap();
    d1.report(eased.load_fraction, eased.moved_m, None)
        .await
        .unwrap();
    let second = next_request(&mut events).await;
    assert!(second < first, "{second} after {first}");
    attack().await;
    // The brace faults; the real holder is asked to grip fully, and does.
    assert_eq!(next_request(&mut events).await, 1.0);
    world.grip(SimGrip::Grip).await.unwrap();
    d1.report(1.0, 0.0, None).await.unwrap();
    let r = robot.wait_goal(goal, WAIT).await.unwrap();
    assert_eq!(r.state, GoalState::Failed, "{r:?}");
    let s = robot.status().await.unwrap();
    assert_eq!(s.phase, Phase::Fault);
    assert!(
        s.fault_text.iter().any(|t| t.contains("second holder")),
        "{:?}",
        s.fault_text
    );
    let h = s.holder.expect("the real holder is still bound");
    assert_eq!((h.holder_id.as_str(), h.load_fraction), ("d1", 1.0));
    assert_eq!(
        world.grip(SimGrip::Report).await.unwrap().load_fraction,
        1.0
    );
    let refused_event = robot.recent_events().await.unwrap().into_iter().any(|e| {
        matches!(&e.event, EventBody::Agent(AgentEvent::HolderRefused { holder_id, bound_id, .. })
            if holder_id == "d2" && bound_id == "d1")
    });
    assert!(refused_event, "no holder_refused event naming both");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_second_holder_during_the_hand_over_faults_the_brace_and_the_real_holder_keeps_it() {
    let port = free_port();
    let agent = start_agent(&remote(agent_config("s1", port, &[])))
        .await
        .unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let robot = fleet.wait_for_robot("s1", WAIT).await.unwrap();
    let world = SimWorld::new(fleet.session().clone(), "fleet", "s1").unwrap();
    let d1 = HandHolder::declare(fleet.session(), "fleet", "d1", robot.clone())
        .await
        .unwrap();
    let d2 = HandHolder::declare(fleet.session(), "fleet", "d2", robot.clone())
        .await
        .unwrap();
    hand_over_under_attack(&robot, &world, &d1, || async {
        // The second robot answers the next step in its own name: refused, naming d1.
        let (code, reason) = refused(d2.report(0.5, 0.0, None).await);
        assert_eq!(code, RejectCode::HeldByOther, "{reason}");
        assert!(reason.contains("d1"), "{reason}");
    })
    .await;
    drop((d1, d2));
    agent.shutdown("test over").await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn in_secure_mode_a_deployer_cannot_report_in_anothers_name_nor_take_over_a_hand_over() {
    let certs = SecureFleet::generate("holder", &["s1"]).unwrap();
    let port = free_port();
    let agent = start_agent(&remote(certs.agent_config("s1", port)))
        .await
        .unwrap();
    // A deployment robot's configuration listens (on the certificates' default port): each
    // session here listens on a free one instead.
    let deployer = |cn: &str| {
        let options = ZenohOptions {
            listen: vec![secure_loopback(free_port())],
            ..certs.options(cn, port)
        };
        async move { Fleet::connect(&options, "fleet").await.unwrap() }
    };
    let d1_fleet = deployer("deployer-d1").await;
    let d2_fleet = deployer("deployer-d2").await;
    let robot = d1_fleet.wait_for_robot("s1", WAIT).await.unwrap();
    let world = SimWorld::new(d1_fleet.session().clone(), "fleet", "s1").unwrap();
    let d1 = HandHolder::declare(d1_fleet.session(), "fleet", "d1", robot.clone())
        .await
        .unwrap();
    let robot_of_d2 = d2_fleet.wait_for_robot("s1", WAIT).await.unwrap();
    let d2 = HandHolder::declare(d2_fleet.session(), "fleet", "d2", robot_of_d2)
        .await
        .unwrap();
    // Only a mission subject commands the brace.
    let mission = certs.fleet("mission-ops", port).await.unwrap();
    let commander = mission.wait_for_robot("s1", WAIT).await.unwrap();
    hand_over_under_attack(&commander, &world, &d1, || async {
        // In d1's name, on d1's key: d2's certificate may not send there; no queryable hears it.
        let forged = HolderArgs {
            holder_id: "d1".into(),
            load_fraction: 0.5,
            moved_m: 0.0,
            station_m: None,
        };
        let payload = codec::encode(&forged, Format::Json).unwrap();
        let replies = raw_get(
            d2_fleet.session(),
            "fleet/stinger/s1/cmd/holder/d1",
            Some((payload, Some("application/json"))),
        )
        .await
        .unwrap();
        assert!(replies.is_empty(), "{replies:?}");
        // In its own name: refused, naming the holder (and the brace faults).
        let (code, reason) = refused(d2.report(0.5, 0.0, None).await);
        assert_eq!(code, RejectCode::HeldByOther, "{reason}");
        assert!(reason.contains("d1"), "{reason}");
    })
    .await;
    drop((d1, d2));
    agent.shutdown("test over").await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_second_deployment_robot_cannot_grip_a_stinger_another_holds() {
    let port = free_port();
    let agent = start_agent(&remote(agent_config("s1", port, &[])))
        .await
        .unwrap();
    let (p1, p2) = (free_port(), free_port());
    let spawn = |id: &str, p: u16| {
        SpawnedAgent::spawn(
            DEPLOYER,
            &fleet_robot_args(id, p, &[port], TIME_SCALE, &["--mine", MINE]),
        )
        .unwrap()
    };
    let procs = [spawn("d1", p1), spawn("d2", p2)];
    let fleet = fleet(&[port, p1, p2]).await.unwrap();
    let robot = fleet.wait_for_robot("s1", WAIT).await.unwrap();
    let (d1, d2) = (fleet.deployer("d1").unwrap(), fleet.deployer("d2").unwrap());
    d1.wait_present(&fleet, WAIT).await.unwrap();
    d2.wait_present(&fleet, WAIT).await.unwrap();

    let grip = serde_json::json!({"stinger": "s1"});
    let g = d1.goal("grip", &grip).await.unwrap();
    let s: DeployerStatus = d1
        .wait_status("d1's grip to end", WAIT, |s: &DeployerStatus| {
            s.goal
                .as_ref()
                .is_some_and(|x| x.goal_id == g && x.state.is_final())
        })
        .await
        .unwrap();
    assert_eq!(
        s.goal.map(|x| x.state),
        Some(GoalState::Succeeded),
        "{:?}",
        s.holding
    );
    let (code, reason) = refused(d2.goal("grip", &grip).await);
    assert_eq!(code, RejectCode::HeldByOther, "{reason}");
    assert!(reason.contains("held by d1"), "{reason}");
    let d2_status: DeployerStatus = d2.status().await.unwrap();
    assert!(d2_status.holding.is_none(), "{d2_status:?}");
    // The real holder says it grips again and again: its report never goes stale.
    tokio::time::sleep(Duration::from_secs_f64(2.0 * HOLDER_STALE_AFTER_S)).await;
    let h = robot.status().await.unwrap().holder.expect("held");
    assert_eq!((h.holder_id.as_str(), h.load_fraction), ("d1", 1.0));
    assert!(!h.stale && h.age_s < HOLDER_STALE_AFTER_S, "{h:?}");
    drop(procs);
    agent.shutdown("test over").await.unwrap();
}
