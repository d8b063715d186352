//! Campaigns end to end over loopback (issue 11, docs/fleet.md): two Stingers, one deployment
//! robot and one support robot, each its own process (the programs of this crate's
//! `*-under-test` binaries), through the campaign runner of `stingerctl campaign`:
//!
//! - a campaign of several sites completes, and the events show every hand-over in order
//!   (held, brace verified, let go, drilled, gripped, retracted);
//! - a site the planner refuses is skipped with the planner's reason;
//! - a Stinger killed mid-drill is marked failed and the campaign finishes the other sites.
//!
//! Short holes and a high time scale keep each under two minutes on two cores.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use stinger_campaign::{run_campaign, start_fleet, LocalFleet, RunOptions};
use stinger_client::{ClientError, Fleet};
use stinger_fleet::campaign::{ActivityKind, Campaign, CampaignReport, SiteOutcome};
use stinger_fleet::robot::{RobotEvent, RobotEventMessage};
use stinger_proto::mission::{EventKind, GoalOutcome, Phase, Verb};
use stinger_proto::wire::EventBody;

/// Fast enough for CI, slow enough for four robots on two cores.
const TIME_SCALE: f64 = 40.0;

/// The test mine: two Koutzi sections the planner braces in (x+023.5 near 5 m, x+061.0 near
/// 15 m) and one it refuses (at 25 m: a drift 5 m wide, beyond what the legs span), short drives.
pub const TEST_MINE: &str = r#"
name = "e2e"
depot_station_m = 0.0
[[sections]]
station_m = 5.0
koutzi = "koutzi-x+023.5"
[[sections]]
station_m = 15.0
koutzi = "koutzi-x+061.0"
[[sections]]
station_m = 25.0
name = "too-wide"
points_m = [[-2.5, 0.0], [2.5, 0.0], [2.5, 2.5], [-2.5, 2.5]]
[[sites]]
id = "a"
station_m = 4.0
[[sites]]
id = "b"
station_m = 6.0
[[sites]]
id = "c"
station_m = 15.0
[[sites]]
id = "roof"
station_m = 25.0
"#;

/// A campaign file over the test mine in a fresh folder, resolved.
fn campaign(name: &str, body: &str) -> (Campaign, stinger_fleet::mine::Mine, PathBuf) {
    let dir = std::env::temp_dir().join(format!("stinger-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("mine.toml"), TEST_MINE).unwrap();
    let path = dir.join("campaign.toml");
    let text =
        format!("name = \"{name}\"\nmine = \"mine.toml\"\ntime_scale = {TIME_SCALE}\n{body}");
    std::fs::write(&path, text).unwrap();
    let (c, mine) = stinger_campaign::load(&path).unwrap();
    (c, mine, dir)
}

async fn launch(c: &Campaign) -> LocalFleet {
    let options =
        stinger_tests::local_options(stinger_tests::programs_under_test!(), c.time_scale, vec![]);
    start_fleet(c, &options).await.unwrap()
}

/// What the hand-over test watches, in the order it arrived: (Stinger, step, site if known).
type Log = Arc<Mutex<Vec<(String, &'static str, Option<String>)>>>;

/// Records the hand-over steps of `stingers` (their events) and of deployer `d1`.
async fn watch(fleet: &Fleet, stingers: &[&str], log: Log) -> Vec<tokio::task::JoinHandle<()>> {
    let mut tasks = Vec::new();
    for id in stingers {
        let robot = fleet.robot(id).unwrap();
        let mut events = robot.events().await.unwrap();
        let (log, id) = (log.clone(), id.to_string());
        tasks.push(tokio::spawn(async move {
            loop {
                let e = match events.next().await {
                    Ok(e) => e,
                    Err(ClientError::EventsMissed { count }) => panic!("{id}: {count} events lost"),
                    Err(_) => break,
                };
                let step = match e.event {
                    EventBody::Controller(EventKind::BraceVerified) => Some("brace verified"),
                    EventBody::Controller(EventKind::GoalFinished {
                        verb: Verb::Drill,
                        outcome: GoalOutcome::Succeeded | GoalOutcome::Halted { .. },
                        ..
                    }) => Some("drilled"),
                    EventBody::Controller(EventKind::GoalFinished {
                        verb: Verb::Release,
                        outcome: GoalOutcome::Succeeded,
                        ..
                    }) if e.phase == Phase::Stowed => Some("retracted"),
                    _ => None,
                };
                if let Some(step) = step {
                    log.lock().unwrap().push((id.clone(), step, None));
                }
            }
        }));
    }
    let d1 = fleet.deployer("d1").unwrap();
    let mut events = d1.events::<RobotEventMessage>().await.unwrap();
    tasks.push(tokio::spawn(async move {
        while let Ok(m) = events.next().await {
            let (who, step, site) = match m.event {
                RobotEvent::Placed { stinger, plan } => (stinger, "held", Some(plan.site)),
                RobotEvent::LetGo { stinger, .. } => (stinger, "let go", None),
                RobotEvent::Gripped { stinger, .. } => (stinger, "gripped", None),
                _ => continue,
            };
            log.lock().unwrap().push((who, step, site));
        }
    }));
    tasks
}

fn drilled(r: &CampaignReport) -> Vec<&str> {
    r.sites
        .iter()
        .filter(|s| {
            matches!(
                s.outcome,
                SiteOutcome::Succeeded | SiteOutcome::Halted { .. }
            )
        })
        .map(|s| s.site.as_str())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_campaign_of_several_sites_completes_with_every_hand_over_in_order() {
    let (c, mine, dir) = campaign(
        "several-sites",
        "sites = [\"a\", \"b\", \"c\"]\n[robots]\nstingers = [\"s1\", \"s2\"]\n\
         deployers = [\"d1\"]\nsupport = [\"u1\"]\n[drill]\ndepth_mm = 10\n",
    );
    let mut local = launch(&c).await;
    let log: Log = Arc::default();
    let watchers = watch(&local.fleet, &["s1", "s2"], log.clone()).await;
    let t = Instant::now();
    let report = run_campaign(
        &local.fleet,
        &c,
        mine.depot_station_m,
        RunOptions {
            verbose: true,
            lost_after: std::time::Duration::from_secs(2),
            ..RunOptions::default()
        },
    )
    .await
    .unwrap();
    eprintln!("{}", report.table());
    // Let the last events arrive before the robots stop.
    tokio::time::sleep(Duration::from_millis(500)).await;
    local.procs.stop_all(Duration::from_secs(5));
    for w in watchers {
        w.abort();
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(report.succeeded(), "{}", report.table());
    assert_eq!(drilled(&report), ["a", "b", "c"], "{}", report.table());
    let users: std::collections::BTreeSet<_> = report
        .sites
        .iter()
        .filter_map(|s| s.stinger.clone())
        .collect();
    assert_eq!(users.len(), 2, "both Stingers drilled: {users:?}");
    for s in &report.sites {
        let f = s.brace_forces_n.expect("brace forces");
        assert!(f.iter().all(|f| *f > 50.0), "{}: braced legs {f:?}", s.site);
        assert!(s.depth_m >= 0.009, "{}: {} m", s.site, s.depth_m);
        assert!(s.thrust_n.unwrap() <= s.thrust_capacity_n.unwrap() + 1e-9);
    }
    eprintln!("campaign took {:.1} s", t.elapsed().as_secs_f64());

    // Each mobile robot's track, from its status: d1 left the depot and stood at every site;
    // each Stinger blocked the lane at the sites it drilled; the traffic rules read from the
    // report alone give what the report says.
    let d1 = report.tracks.get("d1").expect("d1's track");
    assert_eq!(d1[0].place, "depot", "{d1:?}");
    for site in [4.0, 6.0, 15.0] {
        assert!(
            d1.iter().any(|p| (p.station_m - site).abs() < 1.0),
            "d1 never near {site} m: {d1:?}"
        );
    }
    assert!(d1.iter().any(|p| p.place == "zone-0"), "{d1:?}");
    assert!(
        report.tracks.contains_key("u1"),
        "{:?}",
        report.tracks.keys()
    );
    for s in &report.sites {
        let stinger = s.stinger.as_deref().unwrap();
        assert!(
            report
                .blocks
                .iter()
                .any(|b| b.stinger == stinger && (b.station_m - s.station_m).abs() < 1.0),
            "{stinger} did not block at {}: {:?}",
            s.site,
            report.blocks
        );
    }
    let json = serde_json::to_string(&report).unwrap();
    let read: CampaignReport = serde_json::from_str(&json).unwrap();
    let drift = c.drift.as_ref().expect("the campaign's drift");
    let again = stinger_fleet::campaign::TrafficFindings::check(
        &read.tracks,
        &read.blocks,
        &read.leases,
        read.campaign_s,
        drift,
    );
    assert_eq!(again, report.traffic);
    eprintln!("traffic: {:?}", report.traffic);
    // The schedule takes the far sites first and moves only the Stinger nearest the depot:
    // the deployer never drives past a braced Stinger (docs/fleet.md, "The campaign file").
    assert!(
        !report
            .traffic
            .passed_braced
            .iter()
            .any(|p| p.starts_with("d1 ")),
        "{:?}",
        report.traffic
    );

    // Two Stingers and one deployer: one of them waits for it at the start at least; every
    // wait says why and is a bar on the timeline.
    eprintln!("waits: {:?}", report.waits);
    assert!(
        report
            .waits
            .iter()
            .any(|w| w.why == "no deployment robot free"),
        "{:?}",
        report.waits
    );
    for w in &report.waits {
        assert!(w.end_s > w.start_s && !w.why.is_empty(), "{w:?}");
        assert!(
            report.timeline.iter().any(|a| a.robot == w.robot
                && a.kind == ActivityKind::Wait
                && a.start_s == w.start_s
                && a.end_s == w.end_s),
            "{w:?} not on the timeline"
        );
    }
    assert!(report.table().contains("waits: "), "{}", report.table());

    // Per Stinger, every site it drilled: held, brace verified, let go, drilled; and where it
    // went on to another site: gripped and retracted before it was held again.
    let log = log.lock().unwrap().clone();
    for id in ["s1", "s2"] {
        let steps: Vec<&str> = log
            .iter()
            .filter(|(w, ..)| w == id)
            .map(|(_, s, _)| *s)
            .collect();
        let sites = report
            .sites
            .iter()
            .filter(|s| s.stinger.as_deref() == Some(id))
            .count();
        let mut expected = Vec::new();
        for k in 0..sites {
            // Gripped where it stands: at the depot first, braced at its last site after.
            expected.push("gripped");
            if k > 0 {
                expected.push("retracted");
            }
            expected.extend(["held", "brace verified", "let go", "drilled"]);
        }
        assert_eq!(steps, expected, "{id}'s hand-overs: {log:?}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_site_the_planner_refuses_is_skipped_with_its_reason() {
    let (c, mine, dir) = campaign(
        "refused-site",
        "sites = [\"roof\", \"c\"]\n[robots]\nstingers = [\"s1\"]\n\
         deployers = [\"d1\"]\n[drill]\ndepth_mm = 10\n",
    );
    let mut local = launch(&c).await;
    let report = run_campaign(
        &local.fleet,
        &c,
        mine.depot_station_m,
        RunOptions {
            verbose: true,
            lost_after: std::time::Duration::from_secs(2),
            ..RunOptions::default()
        },
    )
    .await
    .unwrap();
    local.procs.stop_all(Duration::from_secs(5));
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{}", report.table());
    let refused = &report.sites[0];
    let SiteOutcome::Skipped { reason } = &refused.outcome else {
        panic!("roof not skipped: {}", report.table());
    };
    // The planner's own words for this section (too wide for the legs), for the
    // campaign's 10 mm hole: the hole the deployer was asked to plan.
    let mut roof = mine.site("roof").unwrap().clone();
    roof.depth_m = c.sites[0].depth_m;
    let plan = mine.plan_site(&roof, &Default::default()).unwrap();
    let stinger_plan::PlanOutcome::Infeasible(why) = plan else {
        panic!("the planner braces a 5 m wide drift now: choose another refused section");
    };
    let words = why.message.clone();
    assert!(
        reason.contains(&words),
        "skip reason {reason:?} lacks the planner's {words:?}"
    );
    assert!(refused.planned_pose.is_none());
    // The campaign went on: the Stinger still carried was placed at the next site.
    assert!(
        matches!(
            report.sites[1].outcome,
            SiteOutcome::Succeeded | SiteOutcome::Halted { .. }
        ),
        "{}",
        report.table()
    );
    assert!(
        report.succeeded(),
        "a reasoned skip is a success: {}",
        report.table()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stinger_killed_mid_drill_fails_its_site_and_the_campaign_finishes_the_rest() {
    // s2 drills the long hole of c; s1 the two others.
    let (c, mine, dir) = campaign(
        "killed-stinger",
        "sites = [\"a\", \"b\", \"c\"]\n[robots]\nstingers = [\"s1\", \"s2\"]\n\
         deployers = [\"d1\"]\n[rules]\nassign = { s1 = [\"a\", \"b\"], s2 = [\"c\"] }\n\
         [drill]\ndepth_mm = 40\n",
    );
    let mut local = launch(&c).await;
    let s2 = local.fleet.robot("s2").unwrap();
    let mut events = s2.events().await.unwrap();
    let pid = local
        .procs
        .get_mut("stinger/s2")
        .map(|p| p.pid())
        .expect("s2's process");
    let killer = tokio::spawn(async move {
        while let Ok(e) = events.next().await {
            if e.phase == Phase::Drilling {
                // Dead at once: no clean stop, no `stopping` event.
                let _ = std::process::Command::new("kill")
                    .args(["-KILL", &pid.to_string()])
                    .status();
                return true;
            }
        }
        false
    });
    let report = run_campaign(
        &local.fleet,
        &c,
        mine.depot_station_m,
        RunOptions {
            verbose: true,
            lost_after: std::time::Duration::from_secs(2),
            ..RunOptions::default()
        },
    )
    .await
    .unwrap();
    local.procs.stop_all(Duration::from_secs(5));
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{}", report.table());
    assert!(killer.await.unwrap(), "s2 never drilled");
    let c = report.sites.iter().find(|s| s.site == "c").unwrap();
    let SiteOutcome::Failed { reason } = &c.outcome else {
        panic!("c not failed: {}", report.table());
    };
    assert!(reason.contains("s2") && reason.contains("lost"), "{reason}");
    assert_eq!(drilled(&report), ["a", "b"], "{}", report.table());
    assert!(!report.succeeded());
}

/// The first of `ids` seen in `phase` (status polled every 20 ms), within `within`.
async fn first_in_phase(fleet: &Fleet, ids: &[&str], phase: Phase, within: Duration) -> String {
    let deadline = Instant::now() + within;
    while Instant::now() < deadline {
        for id in ids {
            let r = fleet
                .robot(id)
                .unwrap()
                .with_timeout(Duration::from_secs(2));
            if r.status().await.is_ok_and(|s| s.phase == phase) {
                return id.to_string();
            }
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    panic!("none of {ids:?} reached {phase} within {within:?}");
}

/// Issue 23: a zone stop over the stretch where a Stinger drills stops every robot in it
/// before each answers (the drilling Stinger keeps its brace), nothing it holds moves until the
/// clear; then the campaign resets the robots the zone stopped, drills the hole again and ends
/// with every site drilled, the site's report naming the zone, who stopped it and whom it held.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_zone_stop_mid_campaign_holds_its_robots_and_the_campaign_resumes_after_the_clear() {
    use stinger_fleet::campaign::ActivityKind;
    use stinger_fleet::deployer::DeployerStatus;
    use stinger_proto::zone::{ZoneAction, ZoneOrder};

    let (c, mine, dir) = campaign(
        "zone-stop",
        "sites = [\"a\", \"b\", \"c\"]\n[robots]\nstingers = [\"s1\", \"s2\"]\n\
         deployers = [\"d1\"]\nsupport = [\"u1\"]\n[drill]\ndepth_mm = 40\n",
    );
    let mut local = launch(&c).await;
    let fleet = local.fleet.clone();
    let ask = Duration::from_secs(2);
    let runner = run_campaign(
        &local.fleet,
        &c,
        mine.depot_station_m,
        RunOptions {
            verbose: true,
            lost_after: Duration::from_secs(2),
            ..RunOptions::default()
        },
    );
    let operator = async {
        let id = first_in_phase(
            &fleet,
            &["s1", "s2"],
            Phase::Drilling,
            Duration::from_secs(120),
        )
        .await;
        let stinger = fleet.robot(&id).unwrap().with_timeout(ask);
        let before = stinger.status().await.unwrap();
        let station = before
            .station_m
            .expect("a placed Stinger knows its station");
        let order = ZoneOrder {
            by: "zone-test".into(),
            from_m: station - 0.5,
            to_m: station + 0.5,
            margin_m: 0.5,
        };
        let stop = fleet
            .zone("zone-t", ZoneAction::Stop, &order, ask)
            .await
            .unwrap();
        assert!(
            stop.silent.is_empty() && stop.refusals.is_empty(),
            "{stop:?}"
        );
        // Every robot that says the zone stops it is stopped already (it answers after).
        for a in &stop.answers {
            let (role, rid) = a.robot.split_once('/').unwrap();
            let stopped = match role {
                "stinger" => {
                    fleet.robot(rid).unwrap().status().await.unwrap().phase == Phase::EStop
                }
                "deployer" => {
                    let s: DeployerStatus = fleet.deployer(rid).unwrap().status().await.unwrap();
                    s.state == "e_stop"
                }
                _ => continue,
            };
            assert_eq!(a.stopped, stopped, "{a:?}");
        }
        // Nothing it holds moves while the zone is stopped (80 s of robot time), then the clear.
        let held = stinger_tests::zone::held_still_then_cleared(
            &fleet,
            &stinger,
            "zone-t",
            &order,
            Duration::from_secs(2),
        )
        .await;
        (id, held.drill_depth_m)
    };
    let (report, (id, depth_at_stop)) = tokio::join!(runner, operator);
    let report = report.unwrap();
    eprintln!("{}", report.table());
    local.procs.stop_all(Duration::from_secs(5));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(report.succeeded(), "{}", report.table());
    assert_eq!(drilled(&report), ["a", "b", "c"], "{}", report.table());
    // The drilling Stinger's site waited with it; any other wait (a deployer driving into the
    // fence, a Stinger that does not know its station) was this zone's too.
    let waits: Vec<_> = report.sites.iter().flat_map(|s| &s.zone_waits).collect();
    assert!(
        waits.iter().all(
            |w| (w.zone.as_str(), w.by.as_str()) == ("zone-t", "zone-test") && w.end_s > w.start_s
        ),
        "{waits:?}"
    );
    let site = report
        .sites
        .iter()
        .find(|s| {
            s.stinger.as_deref() == Some(id.as_str())
                && s.zone_waits.iter().any(|w| w.robots.contains(&id))
        })
        .unwrap_or_else(|| panic!("no site of {id} waited with it: {waits:?}"));
    assert!(
        site.depth_m >= 0.039,
        "drilled to depth after the stop at {depth_at_stop} m: {}",
        site.depth_m
    );
    assert!(
        report
            .timeline
            .iter()
            .any(|a| a.robot == id && a.kind == ActivityKind::ZoneStop),
        "the wait is on the timeline"
    );
}
