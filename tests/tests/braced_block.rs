//! A braced Stinger blocks the lane (`docs/fleet.md`, "A braced Stinger blocks the lane"): its
//! agent holds a braced token while its legs may be out, and a deployment-robot program refuses
//! every drive past it, naming it, whoever asks; a Stinger whose agent is gone still blocks
//! (its body is there) until its own status says its legs are in.

use std::time::Duration;

use stinger_agent::config::AgentConfig;
use stinger_client::{RoleRobot, SimWorld};
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::robot::RobotOutcome;
use stinger_proto::fleet::SimPlace;
use stinger_proto::mission::{OpenArgs, Phase};
use stinger_tests::{agent_config, fleet, fleet_robot_args, free_port, start_agent, SpawnedAgent};

const DEPLOYER: &str = env!("CARGO_BIN_EXE_deployment-robot-under-test");
/// The shipped planned section: the Stinger is set down in it at [`AT_M`].
const SITE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sim-backend/scenarios/koutzi-plan.toml"
);
/// In zone-1 of the sample mine (18-39 m), where the deployer's default mine has a lane.
const AT_M: f64 = 23.5;
const WAIT: Duration = Duration::from_secs(30);

/// `goto station_m` on `d`, to its end.
async fn goto(d: &RoleRobot, station_m: f64) -> RobotOutcome {
    let g = d
        .goal("goto", &serde_json::json!({ "station_m": station_m }))
        .await
        .unwrap();
    stinger_tests::deployer_outcome(d, g, WAIT).await
}

fn refused_for(outcome: &RobotOutcome, why: &str) {
    match outcome {
        RobotOutcome::Failed { reason, .. } => {
            assert!(
                reason.starts_with("no way: ") && reason.contains(why),
                "{reason}"
            )
        }
        other => panic!("expected a refusal naming {why:?}, got {other:?}"),
    }
}

fn succeeded(outcome: &RobotOutcome) {
    assert!(
        matches!(outcome, RobotOutcome::Succeeded { .. }),
        "{outcome:?}"
    );
}

async fn status(d: &RoleRobot) -> DeployerStatus {
    d.status::<DeployerStatus>().await.unwrap()
}

/// Waits until `d` knows of exactly the blocks `want` says of its list.
async fn wait_blocks(d: &RoleRobot, what: &str, want: impl Fn(&DeployerStatus) -> bool) {
    d.wait_status(what, WAIT, |s: &DeployerStatus| want(s))
        .await
        .unwrap_or_else(|e| panic!("{what}: {e}"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn no_robot_drives_past_a_braced_stinger_even_once_its_agent_is_gone() {
    let (agent_port, deployer_port) = (free_port(), free_port());
    let config = AgentConfig {
        scenario: Some(SITE.into()),
        time_scale: 50.0,
        ..agent_config("s1", agent_port, &[])
    };
    let scenario = stinger_agent::cli::placed_for(&config).unwrap().scenario;
    let agent = start_agent(&config).await.unwrap();
    let _d1 = SpawnedAgent::spawn(
        DEPLOYER,
        &fleet_robot_args(
            "d1",
            deployer_port,
            &[agent_port],
            20.0,
            &["--max-speed-mps", "2"],
        ),
    )
    .unwrap();
    let fleet = fleet(&[agent_port, deployer_port]).await.unwrap();
    let d1 = fleet.deployer("d1").unwrap();
    d1.wait_present(&fleet, WAIT).await.unwrap();
    let s1 = fleet.wait_for_robot("s1", WAIT).await.unwrap();
    let world = SimWorld::new(fleet.session().clone(), "fleet", "s1").unwrap();
    let place = SimPlace {
        section_m: scenario.tunnel.points_m().to_vec(),
        pose: scenario.placement,
        gravity_mps2: scenario.gravity_mps2,
        friction_mu: scenario.rock.friction_mu,
        station_m: AT_M,
    };
    world.place(&place).await.unwrap();
    assert!(
        status(&d1).await.braced_stingers.is_empty(),
        "stowed: no block"
    );

    // Its side legs open at 23.5 m: d1 (at the depot) may not drive past it, but to it and back.
    s1.open(OpenArgs::default()).await.unwrap();
    wait_blocks(&d1, "s1 braced", |s| {
        s.braced_stingers.len() == 1 && !s.braced_stingers[0].unconfirmed
    })
    .await;
    assert_eq!(status(&d1).await.braced_stingers[0].station_m, AT_M);
    refused_for(&goto(&d1, 30.0).await, "stinger/s1 is braced at 23.50 m");
    assert_eq!(status(&d1).await.station_m, 0.0, "it did not move");
    succeeded(&goto(&d1, AT_M).await);
    succeeded(&goto(&d1, 10.0).await);

    // Its legs in (release): the lane is free at once, by its status.
    let g = s1.release().await.unwrap();
    s1.wait_status("s1 stowed", WAIT, |s| {
        s.phase == Phase::Stowed && s.goal.as_ref().is_some_and(|x| x.goal_id == g)
    })
    .await
    .unwrap();
    wait_blocks(&d1, "s1 stowed", |s| s.braced_stingers.is_empty()).await;
    succeeded(&goto(&d1, 30.0).await);

    // Open again with d1 beyond it: d1 is shut in, and stays shut in when s1's agent is gone.
    s1.open(OpenArgs::default()).await.unwrap();
    wait_blocks(&d1, "s1 braced again", |s| s.braced_stingers.len() == 1).await;
    agent.shutdown("test: the agent dies").await.unwrap();
    wait_blocks(&d1, "s1 unconfirmed", |s| {
        s.braced_stingers.len() == 1 && s.braced_stingers[0].unconfirmed
    })
    .await;
    refused_for(
        &goto(&d1, 0.0).await,
        "stinger/s1 was braced at 23.50 m and has not said since that its legs are in",
    );

    // A new agent comes up stowed and nowhere (its status says so): then the way is free.
    let again = start_agent(&config).await.unwrap();
    wait_blocks(&d1, "s1 back, stowed", |s| s.braced_stingers.is_empty()).await;
    succeeded(&goto(&d1, 0.0).await);
    again.shutdown("test over").await.unwrap();
}
