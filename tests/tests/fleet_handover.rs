//! The Stinger's side of the fleet over Zenoh (docs/fleet.md): a test plays the deployment
//! robot by hand with the client (the simulated world's `sim/.../place` and `grip`, the
//! robot's `cmd/holder`) through a whole site, and the refusals that keep a robot from falling
//! or being moved while it works.

use std::time::Duration;

use stinger_agent::config::{AgentConfig, HolderMode};
use stinger_client::{ClientError, Robot, SimWorld};
use stinger_proto::fleet::{HolderArgs, ResupplyArgs, SimGrip, SimPlace, Supply};
use stinger_proto::mission::{BraceArgs, DrillArgs, EventKind, GoalId, Phase};
use stinger_proto::wire::{EventBody, EventMessage, GoalState, RejectCode};
use stinger_tests::holder::HandHolder;
use stinger_tests::{agent_config, event_kind as kind, fleet, free_port, start_agent};

/// The shipped planned section (Koutzi x+061.0, real gravity): the agent starts there.
const SITE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sim-backend/scenarios/koutzi-plan.toml"
);
const STATION_M: f64 = 61.0;
const DEPLOYER: &str = "d1";

/// The fastest time scale the fleet runs the Stinger at (a network round trip is then the most
/// mission time).
const FLEET_TIME_SCALE: f64 = 50.0;

fn remote_agent(port: u16) -> AgentConfig {
    AgentConfig {
        scenario: Some(SITE.into()),
        holder: HolderMode::Remote,
        time_scale: FLEET_TIME_SCALE,
        ..agent_config("s1", port, &[])
    }
}

fn refused_code(result: Result<impl std::fmt::Debug, ClientError>) -> RejectCode {
    match result {
        Err(ClientError::Rejected(r)) => r.code,
        other => panic!("expected a refusal, got {other:?}"),
    }
}

fn holder(load_fraction: f64, moved_m: f64) -> HolderArgs {
    HolderArgs {
        holder_id: DEPLOYER.into(),
        load_fraction,
        moved_m,
        station_m: Some(STATION_M),
    }
}

/// Follows `goal` on `events` to its end, acting as the deployment robot on every
/// `holder_requested`: the world's grip eases (or grips), then the robot is told what it
/// carries. Returns every event seen, in order, and the longest round trip (mission time from
/// a request to the robot receiving the holder's answer).
async fn follow_as_deployer(
    robot: &Robot,
    hand: &HandHolder,
    world: &SimWorld,
    events: &mut stinger_client::EventStream,
    goal: GoalId,
) -> (Vec<EventMessage>, f64) {
    let mut seen = Vec::new();
    let mut round_trip_s: f64 = 0.0;
    let follow = async {
        loop {
            let e = events.next().await.expect("event");
            if let EventBody::Controller(EventKind::HolderRequested { load_fraction }) = e.event {
                let grip = if load_fraction >= 1.0 {
                    SimGrip::Grip
                } else {
                    SimGrip::Ease { load_fraction }
                };
                let report = world.grip(grip).await.expect("grip");
                assert!(
                    (report.load_fraction - load_fraction).abs() < 1e-9,
                    "{report:?}"
                );
                hand.report(report.load_fraction, report.moved_m, Some(STATION_M))
                    .await
                    .expect("holder report");
                // After the last step (load 0) the brace may already be verified and the holder
                // unbound: nothing bound, nothing to time.
                if let Some(heard) = robot.status().await.expect("status").holder {
                    round_trip_s = round_trip_s.max(heard.received_s - e.time_s);
                }
            }
            let done = e.finished_goal().is_some_and(|(g, _)| g == goal);
            seen.push(e);
            if done {
                return;
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(90), follow)
        .await
        .expect("goal did not end in time");
    (seen, round_trip_s)
}

fn position(events: &[EventMessage], what: &str) -> usize {
    events
        .iter()
        .position(|e| kind(e) == what)
        .unwrap_or_else(|| {
            panic!(
                "no {what} in {:?}",
                events.iter().map(kind).collect::<Vec<_>>()
            )
        })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_deployment_robot_played_by_hand_places_hands_over_and_takes_back_the_stinger() {
    let port = free_port();
    let config = remote_agent(port);
    let placed = stinger_agent::cli::placed_for(&config).unwrap();
    let plan = placed.plan.clone().expect("the site is planned");
    let agent = start_agent(&config).await.unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let robot = fleet
        .wait_for_robot("s1", Duration::from_secs(5))
        .await
        .unwrap();
    let world = SimWorld::new(fleet.session().clone(), "fleet", "s1").unwrap();
    let hand = HandHolder::declare(fleet.session(), "fleet", DEPLOYER, robot.clone())
        .await
        .unwrap();
    let mut events = robot.events().await.unwrap();

    // Nobody holds it yet: no holder in status.
    let s = robot.status().await.unwrap();
    assert_eq!((s.phase, s.holder.as_ref()), (Phase::Stowed, None));

    // The deployer puts it at the site, gripped, and says so.
    let scenario = &placed.scenario;
    let site = SimPlace {
        section_m: scenario.tunnel.points_m().to_vec(),
        pose: scenario.placement,
        gravity_mps2: scenario.gravity_mps2,
        friction_mu: scenario.rock.friction_mu,
        station_m: STATION_M,
    };
    let placed_report = world.place(&site).await.unwrap();
    assert_eq!(placed_report.grip.load_fraction, 1.0);
    hand.report(1.0, 0.0, Some(STATION_M)).await.unwrap();
    let s = robot.status().await.unwrap();
    let h = s.holder.expect("holder in status");
    assert_eq!((h.holder_id.as_str(), h.load_fraction), (DEPLOYER, 1.0));
    assert_eq!(s.station_m, Some(STATION_M));
    assert_eq!(s.phase, Phase::Stowed, "placing is no fault");

    // Brace with the plan's angles and capacity; hand over step by step.
    let brace = BraceArgs {
        side_angle_target_rad: Some(plan.side_angles_rad),
        thrust_capacity_n: Some(plan.thrust_capacity_n),
    };
    let goal = robot.brace(brace).await.unwrap();
    // Moving the body while it braces is refused, and changes nothing.
    assert_eq!(
        refused_code(world.place(&site).await),
        RejectCode::WrongPhase
    );
    let (seen, round_trip_s) = follow_as_deployer(&robot, &hand, &world, &mut events, goal).await;
    let (_, outcome) = seen.last().and_then(|e| e.finished_goal()).unwrap();
    assert_eq!(
        outcome,
        stinger_proto::mission::GoalOutcome::Succeeded,
        "{:?}",
        seen.iter().map(|e| &e.text).collect::<Vec<_>>()
    );
    let steps: Vec<f64> = seen
        .iter()
        .filter_map(|e| match e.event {
            EventBody::Controller(EventKind::LoadStepHeld { load_fraction }) => Some(load_fraction),
            _ => None,
        })
        .collect();
    assert_eq!(steps, vec![0.75, 0.5, 0.25, 0.0]);
    // Each easing step's round trip (event out, world grip, cmd/holder back) fits the
    // hand-over's holder time-out with room to spare, at this time scale.
    let timeout_s = robot.config().await.unwrap().controller["handover"]["holder_timeout_s"]
        .as_f64()
        .unwrap();
    eprintln!(
        "hand-over round trip at time scale {}: at most {round_trip_s:.3} s of mission time (time-out {timeout_s} s)",
        config.time_scale
    );
    assert!(round_trip_s > 0.0 && round_trip_s < 0.5 * timeout_s);
    assert!(position(&seen, "holder_requested") < position(&seen, "brace_verified"));
    assert!(position(&seen, "holder_reported") < position(&seen, "brace_verified"));
    // Let go outside a hand-over: the holder is unbound (the next may grip it).
    let s = robot
        .wait_status("the holder unbound", Duration::from_secs(5), |s| {
            s.holder.is_none()
        })
        .await
        .unwrap();
    assert_eq!(s.phase, Phase::Braced);
    assert_eq!(
        world.grip(SimGrip::Report).await.unwrap().load_fraction,
        0.0
    );
    // Braced, let go: the body cannot be placed elsewhere, nor released into a fall.
    assert_eq!(
        refused_code(world.place(&site).await),
        RejectCode::WrongPhase
    );
    assert_eq!(refused_code(robot.release().await), RejectCode::NotHeld);
    assert_eq!(robot.status().await.unwrap().phase, Phase::Braced);

    // Drill within the plan's capacity; no resupply while it drills.
    let goal = robot
        .drill(DrillArgs {
            depth_m: 0.02,
            thrust_n: 300.0_f64.min(0.8 * plan.thrust_capacity_n),
            align_rad: None,
        })
        .await
        .unwrap();
    let resupply = ResupplyArgs {
        by: "p1".into(),
        supplies: vec![Supply::Fluid],
    };
    assert_eq!(
        refused_code(robot.resupply(&resupply).await),
        RejectCode::WrongPhase
    );
    let (drilled, _) = follow_as_deployer(&robot, &hand, &world, &mut events, goal).await;
    let (_, outcome) = drilled.last().and_then(|e| e.finished_goal()).unwrap();
    assert_eq!(outcome, stinger_proto::mission::GoalOutcome::Succeeded);
    assert!(robot.status().await.unwrap().drill_depth_m >= 0.019);

    // Take it back: grip, say so, release, stowed.
    world.grip(SimGrip::Grip).await.unwrap();
    hand.report(1.0, 0.0, Some(STATION_M)).await.unwrap();
    let goal = robot.release().await.unwrap();
    let (released, _) = follow_as_deployer(&robot, &hand, &world, &mut events, goal).await;
    let (_, outcome) = released.last().and_then(|e| e.finished_goal()).unwrap();
    assert_eq!(outcome, stinger_proto::mission::GoalOutcome::Succeeded);
    let s = robot.status().await.unwrap();
    assert_eq!(s.phase, Phase::Stowed);
    assert!(s.faults.is_empty(), "{:?}", s.fault_text);
    // Stowed and gripped: the deployer may carry it to the next site.
    let next = SimPlace {
        station_m: STATION_M + 5.0,
        ..site
    };
    assert_eq!(world.place(&next).await.unwrap().grip.load_fraction, 1.0);
    // The controller takes the new world's frames as the same robot's: no fault, still stowed,
    // its consumables carried over (nothing refilled by moving).
    let t0 = s.time_s;
    let later = robot
        .wait_status("a second in the new world", Duration::from_secs(10), |st| {
            st.time_s > t0 + 1.0
        })
        .await
        .unwrap();
    assert_eq!(later.phase, Phase::Stowed);
    assert!(later.faults.is_empty(), "{:?}", later.fault_text);
    let (before, after) = (s.consumables.unwrap(), later.consumables.unwrap());
    assert!(after.battery_energy_j <= before.battery_energy_j);
    assert_eq!(after.bit_wear, before.bit_wear);
    agent.shutdown("test over").await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn release_is_refused_not_held_while_no_holder_has_reported() {
    let port = free_port();
    let agent = start_agent(&remote_agent(port)).await.unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let robot = fleet
        .wait_for_robot("s1", Duration::from_secs(5))
        .await
        .unwrap();
    // No holder reports: no hand-over, the brace ends braced.
    let g = robot.brace(BraceArgs::default()).await.unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(60)).await.unwrap();
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    let before = robot.status().await.unwrap();
    match robot.release().await {
        Err(ClientError::Rejected(r)) => {
            assert_eq!(r.code, RejectCode::NotHeld, "{r}");
            assert!(r.reason.contains("no holder"), "{r}");
        }
        other => panic!("release without a holder: {other:?}"),
    }
    let after = robot.status().await.unwrap();
    assert_eq!((after.phase, after.goal), (before.phase, before.goal));
    // A bad report is refused by field; a full grip lets it release.
    let bad = HolderArgs {
        load_fraction: 1.2,
        ..holder(1.0, 0.0)
    };
    match robot.holder(&bad).await {
        Err(ClientError::Rejected(r)) => {
            assert_eq!(r.code, RejectCode::OutOfRange, "{r}");
            assert!(r.reason.contains("load_fraction"), "{r}");
        }
        other => panic!("holder 1.2: {other:?}"),
    }
    let hand = HandHolder::declare(fleet.session(), "fleet", DEPLOYER, robot.clone())
        .await
        .unwrap();
    hand.report(1.0, 0.0, Some(STATION_M)).await.unwrap();
    let g = robot.release().await.unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(60)).await.unwrap();
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    agent.shutdown("test over").await.unwrap();
}
