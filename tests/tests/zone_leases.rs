//! Zone leases on the network (`docs/fleet.md`, "Zone leases"): robots racing for one zone
//! through a router never hold it together; a robot's leases go with its session; a claim
//! waits for the holder and, past its bound, says who holds the zone; two deployment-robot
//! programs that reserve zones never stand in one lane, the second waiting for the first.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use stinger_client::{Fleet, Mode, ZenohOptions};
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::robot::RobotOutcome;
use stinger_node::lease::{LeaseKeeper, SETTLE};
use stinger_proto::zone::lease::{LeaseAnswer, LeaseRequest};
use stinger_tests::{fleet_robot_args, free_port, loopback, SpawnedAgent};
use tokio::sync::mpsc;

const DEPLOYER: &str = env!("CARGO_BIN_EXE_deployment-robot-under-test");
const NS: &str = "fleet";

async fn router(port: u16) -> zenoh::Session {
    ZenohOptions::loopback(Mode::Router, vec![loopback(port)], vec![])
        .open()
        .await
        .unwrap()
}

async fn client(router_port: u16) -> zenoh::Session {
    ZenohOptions::loopback(Mode::Client, vec![], vec![loopback(router_port)])
        .open()
        .await
        .unwrap()
}

/// A keeper for `fleet/deployer/{id}` on `session`, at time scale 1, and where its answers come.
fn keeper(
    session: &zenoh::Session,
    id: &str,
) -> (
    mpsc::UnboundedSender<LeaseRequest>,
    mpsc::UnboundedReceiver<LeaseAnswer>,
) {
    let (tx, rx) = mpsc::unbounded_channel();
    let requests = LeaseKeeper::spawn(
        session.clone(),
        NS,
        &format!("{NS}/deployer/{id}"),
        1.0,
        Box::new(move |a| {
            let _ = tx.send(a);
        }),
    );
    (requests, rx)
}

fn claim(token: u64, zone: &str, wait_s: f64) -> LeaseRequest {
    LeaseRequest::Claim {
        token,
        zones: vec![zone.into()],
        wait_s,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn robots_racing_for_one_zone_never_hold_it_together() {
    let port = free_port();
    let _router = router(port).await;
    // Each robot claims zone-1, holds it 20 ms, lets it go, and again: (robot, from, to).
    let spans: Arc<Mutex<Vec<(usize, Instant, Instant)>>> = Arc::default();
    let mut robots = Vec::new();
    for i in 0..4 {
        let session = client(port).await;
        let spans = spans.clone();
        robots.push(tokio::spawn(async move {
            let (requests, mut answers) = keeper(&session, &format!("d{i}"));
            for round in 0..8u64 {
                requests.send(claim(round, "zone-1", 60.0)).unwrap();
                let a = answers.recv().await.unwrap();
                assert_eq!(a.token, round);
                assert_eq!(a.result, Ok(()), "d{i} round {round}");
                let from = Instant::now();
                tokio::time::sleep(Duration::from_millis(20)).await;
                let to = Instant::now();
                spans.lock().unwrap().push((i, from, to));
                requests
                    .send(LeaseRequest::Release {
                        zones: vec!["zone-1".into()],
                    })
                    .unwrap();
            }
            drop(requests);
            session.close().await.unwrap();
        }));
    }
    for r in robots {
        r.await.unwrap();
    }
    let mut spans = spans.lock().unwrap().clone();
    assert_eq!(spans.len(), 32, "every claim granted");
    spans.sort_by_key(|s| s.1);
    for w in spans.windows(2) {
        assert!(
            w[1].1 >= w[0].2,
            "d{} held zone-1 while d{} still did",
            w[1].0,
            w[0].0
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_claim_names_the_holder_and_a_dead_robots_leases_go_with_its_session() {
    let port = free_port();
    let _router = router(port).await;
    let (a_session, b_session) = (client(port).await, client(port).await);
    let (a, mut a_answers) = keeper(&a_session, "d1");
    let (b, mut b_answers) = keeper(&b_session, "d2");

    // Before its link has settled a keeper claims nothing, and says why.
    b.send(claim(1, "zone-0", 0.5)).unwrap();
    let early = b_answers.recv().await.unwrap();
    assert!(
        early
            .result
            .as_ref()
            .is_err_and(|e| e.contains("no router or peer")),
        "{early:?}"
    );

    a.send(claim(1, "zone-0", 30.0)).unwrap();
    let t = Instant::now();
    assert_eq!(a_answers.recv().await.unwrap().result, Ok(()));
    assert!(t.elapsed() >= SETTLE - Duration::from_secs(1));
    // Held by d1: d2 waits its bound and is refused, naming d1.
    b.send(claim(2, "zone-0", 1.0)).unwrap();
    let refused = b_answers.recv().await.unwrap();
    assert_eq!(
        refused.result,
        Err("zone-0 held by deployer/d1 (waited 1 s)".into())
    );
    // Another zone is free.
    b.send(claim(3, "zone-2", 10.0)).unwrap();
    assert_eq!(b_answers.recv().await.unwrap().result, Ok(()));

    // d2 waits for zone-0; d1's session dies: the lease goes with it and d2 gets the zone.
    b.send(claim(4, "zone-0", 30.0)).unwrap();
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert!(b_answers.try_recv().is_err(), "granted while d1 held it");
    let died = Instant::now();
    a_session.close().await.unwrap();
    let granted = tokio::time::timeout(Duration::from_secs(10), b_answers.recv())
        .await
        .expect("d2 granted once d1 is gone")
        .unwrap();
    assert_eq!(granted.result, Ok(()));
    eprintln!(
        "zone-0 granted {:.0} ms after its holder's session closed",
        died.elapsed().as_secs_f64() * 1e3
    );
    drop((a, b));
    b_session.close().await.unwrap();
}

async fn deployer_status(d: &stinger_client::RoleRobot) -> DeployerStatus {
    d.status::<DeployerStatus>().await.unwrap()
}

async fn goal_outcome(
    d: &stinger_client::RoleRobot,
    g: stinger_proto::mission::GoalId,
) -> RobotOutcome {
    stinger_tests::deployer_outcome(d, g, Duration::from_secs(60)).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_deployers_that_reserve_zones_never_stand_in_one_lane() {
    let port = free_port();
    let _router = router(port).await;
    let args = |id: &str| {
        let mut a = fleet_robot_args(
            id,
            free_port(),
            &[port],
            20.0,
            &[
                "--mode",
                "client",
                "--reserve-zones",
                "--max-speed-mps",
                "2",
            ],
        );
        // A client listens nowhere.
        let at = a.iter().position(|x| x == "--listen").unwrap();
        a.drain(at..at + 2);
        a
    };
    let _d1 = SpawnedAgent::spawn(DEPLOYER, &args("d1")).unwrap();
    let _d2 = SpawnedAgent::spawn(DEPLOYER, &args("d2")).unwrap();
    let options = ZenohOptions::loopback(Mode::Client, vec![], vec![loopback(port)]);
    let fleet = Fleet::connect(&options, NS).await.unwrap();
    let (d1, d2) = (fleet.deployer("d1").unwrap(), fleet.deployer("d2").unwrap());
    d1.wait_present(&fleet, Duration::from_secs(20))
        .await
        .unwrap();
    d2.wait_present(&fleet, Duration::from_secs(20))
        .await
        .unwrap();

    // d1 to 30 m (zone-1 of the sample mine, 18-39 m); then d2 to 25 m, in the same lane.
    let g1 = d1
        .goal("goto", &serde_json::json!({"station_m": 30.0}))
        .await
        .unwrap();
    assert!(matches!(
        goal_outcome(&d1, g1).await,
        RobotOutcome::Succeeded { .. }
    ));
    assert_eq!(deployer_status(&d1).await.zones_held, ["zone-1"]);
    let g2 = d2
        .goal("goto", &serde_json::json!({"station_m": 25.0}))
        .await
        .unwrap();
    // d2 waits at the depot while d1 stands in zone-1 (2 s of wall clock: 40 s of its time).
    tokio::time::sleep(Duration::from_secs(2)).await;
    let s2 = deployer_status(&d2).await;
    assert!(s2.waiting_for_way, "{s2:?}");
    assert_eq!(s2.station_m, 0.0, "d2 drove into d1's lane");
    // d1 comes back to the depot: zone-1 is let go behind it, and d2 goes.
    let back = d1
        .goal("goto", &serde_json::json!({"station_m": 1.0}))
        .await
        .unwrap();
    assert!(matches!(
        goal_outcome(&d1, back).await,
        RobotOutcome::Succeeded { .. }
    ));
    assert!(matches!(
        goal_outcome(&d2, g2).await,
        RobotOutcome::Succeeded { .. }
    ));
    let (s1, s2) = (deployer_status(&d1).await, deployer_status(&d2).await);
    assert!(s1.zones_held.is_empty(), "{s1:?}");
    assert_eq!(s2.zones_held, ["zone-1"]);
    assert_eq!(s2.station_m, 25.0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_lease_outlives_a_router_restart_and_nobody_takes_the_zone_meanwhile() {
    let port = free_port();
    let first = router(port).await;
    let a_session = client(port).await;
    let (a, mut a_answers) = keeper(&a_session, "d1");
    a.send(claim(1, "zone-1", 30.0)).unwrap();
    assert_eq!(a_answers.recv().await.unwrap().result, Ok(()));

    // The router goes and comes back on the same port; d1's session reconnects on its own
    // schedule (Zenoh's retry), while d2 starts at once and asks for zone-1: it must never be
    // granted it while d1 lives, though the new router has not seen d1's lease yet.
    first.close().await.unwrap();
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let _second = router(port).await;
    let b_session = client(port).await;
    let (b, mut b_answers) = keeper(&b_session, "d2");
    b.send(claim(2, "zone-1", 15.0)).unwrap();
    let answer = tokio::time::timeout(Duration::from_secs(30), b_answers.recv())
        .await
        .expect("d2's claim answered within its bound")
        .unwrap();
    assert_eq!(
        answer.result,
        Err("zone-1 held by deployer/d1 (waited 15 s)".into()),
        "d1's lease must be back on the new router before d2 may claim"
    );
    // And d1's lease is seen by a newcomer.
    let observer = client(port).await;
    let replies = observer
        .liveliness()
        .get("fleet/*/*/lease/*")
        .timeout(Duration::from_secs(2))
        .await
        .unwrap();
    let mut seen = Vec::new();
    while let Ok(r) = replies.recv_async().await {
        if let Ok(s) = r.result() {
            seen.push(s.key_expr().as_str().to_string());
        }
    }
    assert_eq!(seen, ["fleet/deployer/d1/lease/zone-1"]);
    drop((a, b));
    for s in [a_session, b_session, observer] {
        s.close().await.unwrap();
    }
}
