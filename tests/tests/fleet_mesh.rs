//! The host fleet on a mesh of routers (`stingerctl fleet --routers N`, issue 21, docs/fleet.md
//! "A mesh of routers"): three routers in this process, meshed on loopback; the sample
//! campaign's four robots spread round them, each a client of all three with its home first.
//!
//! - every router carries the robots whose home it is, and links to both others;
//! - s2's home router closed while s2 drills: s2 answers again through another router within
//!   the stated time, and the campaign ends with every site drilled or skipped with a reason,
//!   no event of s2 lost or doubled.

use std::time::{Duration, Instant};

use stinger_campaign::{run_campaign, start_fleet_with_routers, LaunchOptions, RunOptions};
use stinger_proto::mission::Phase;
use zenoh::query::ConsolidationMode;

/// How soon a robot whose router closed answers again through another: a router that closes
/// says so on its links, and the client tries every router at once.
const FAILOVER_WITHIN: Duration = Duration::from_secs(3);

/// Per router: its sessions' kinds (`client`, `router`), from its own admin space (Zenoh 1.10:
/// `@/{zid}/session/transport/unicast/{peer}`, `whatami` in each).
async fn sessions_of(router: &zenoh::Session) -> Vec<String> {
    let replies = router
        .get(format!("@/{}/session/transport/unicast/*", router.zid()))
        .consolidation(ConsolidationMode::None)
        .await
        .expect("admin query");
    let mut kinds = Vec::new();
    while let Ok(reply) = replies.recv_async().await {
        let Ok(sample) = reply.result() else { continue };
        let info: serde_json::Value =
            serde_json::from_slice(&sample.payload().to_bytes()).expect("admin JSON");
        kinds.push(info["whatami"].as_str().unwrap_or("?").to_string());
    }
    kinds.sort();
    kinds
}

#[test]
fn three_routers_carry_the_fleet_and_one_closed_mid_campaign_loses_nothing() {
    let file = stinger_tests::compose::root().join("fleet/campaigns/koutzi-sample.toml");
    let (campaign, mine) = stinger_campaign::load(&file).expect("the sample campaign");
    let rt = stinger_tests::compose::tokio();
    rt.block_on(async {
        let options = LaunchOptions {
            programs: stinger_tests::programs_under_test!(),
            time_scale: campaign.time_scale,
            robot_logs: std::env::var_os("STINGER_ROBOT_LOGS").is_some(),
            agent_args: vec![],
            secure: None,
        };
        let mut local = start_fleet_with_routers(&campaign, &options, 3)
            .await
            .expect("the fleet starts on three routers");
        let mesh = local.mesh.take().expect("plain mode: the routers");
        // Start order s1, s2, d1, u1: homes 1, 2, 3, 1. Every robot's token has reached the
        // first router; the last links between the others may still be opening.
        let count = |kinds: &[String], kind: &str| kinds.iter().filter(|k| *k == kind).count();
        let deadline = Instant::now() + Duration::from_secs(5);
        let spread = loop {
            let mut spread = Vec::new();
            for router in &mesh.sessions {
                spread.push(sessions_of(router).await);
            }
            let linked = spread.iter().all(|k| count(k, "router") == 2);
            if linked || Instant::now() > deadline {
                break spread;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        };
        eprintln!("sessions per router: {spread:?}");
        let clients: Vec<usize> = spread.iter().map(|k| count(k, "client")).collect();
        assert_eq!(clients, [2, 1, 1], "the robots round the routers");
        for (k, kinds) in spread.iter().enumerate() {
            assert_eq!(
                count(kinds, "router"),
                2,
                "router {} links to both others",
                k + 1
            );
        }

        let s2 = local
            .fleet
            .wait_for_robot("s2", Duration::from_secs(10))
            .await
            .expect("s2")
            .with_timeout(Duration::from_millis(500));
        let (fleet, campaign_ref) = (local.fleet.clone(), &campaign);
        let run = run_campaign(
            &fleet,
            campaign_ref,
            mine.depot_station_m,
            RunOptions::default(),
        );
        let close = async {
            let deadline = Instant::now() + Duration::from_secs(120);
            while !s2.status().await.is_ok_and(|s| s.phase == Phase::Drilling) {
                assert!(Instant::now() < deadline, "s2 never drilled");
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            let closed = Instant::now();
            mesh.sessions[1].close().await.expect("close s2's router");
            let back = loop {
                if s2.status().await.is_ok() {
                    break closed.elapsed();
                }
                assert!(
                    closed.elapsed() < Duration::from_secs(20),
                    "s2 never answered again"
                );
                tokio::time::sleep(Duration::from_millis(20)).await;
            };
            eprintln!(
                "s2's router closed while it drilled; s2 answered through another {:.3} s later",
                back.as_secs_f64()
            );
            back
        };
        let (report, back) = tokio::join!(run, close);
        let report = report.expect("the campaign runs");
        local.procs.stop_all(Duration::from_secs(5));
        assert!(
            back < FAILOVER_WITHIN,
            "s2 back {back:?} after its router closed; stated: within {FAILOVER_WITHIN:?}"
        );
        let (drilled, skipped, failed) = report.counts();
        eprintln!("{drilled} drilled, {skipped} skipped, {failed} failed");
        assert!(
            failed == 0 && drilled >= 1 && report.succeeded(),
            "{:#?}",
            report.sites
        );
        let link = report
            .links
            .iter()
            .find(|l| l.stinger == "s2")
            .expect("s2's link");
        eprintln!("{link:?}");
        assert!(!link.lost && link.runs == 1, "{link:?}");
        assert_eq!(
            (link.duplicates, link.gaps, link.missed),
            (0, 0, 0),
            "s2's events: none twice, none missing"
        );
    });
}
