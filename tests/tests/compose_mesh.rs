//! A mesh of routers (issue 21; `deploy/compose.mesh.yml` over `deploy/compose.yml`,
//! docs/fleet.md "A mesh of routers"), on real containers: three routers, one per gallery,
//! linked over their own backbone network; s1, d1 and the campaign on gallery 1's router, u1 on
//! gallery 2's, s2 on gallery 3's; every robot a client of all three. Without the Docker engine
//! or the image (`deploy/build-images`) these skip, saying why; in CI they fail instead.
//!
//! - gallery 3's router killed while s2 drills: s2 answers again through another router within
//!   [`FAILOVER_WITHIN`], and the campaign ends with every site drilled or skipped with a
//!   reason, no event of s2 lost or doubled;
//! - gallery 3's router cut off the backbone while s2 drills, and joined again: s2 keeps
//!   drilling on its side (read through its own router), s1 goes on on the other, the campaign
//!   sees s2 go, waits, and takes every event s2 published meanwhile, none twice.

use std::time::{Duration, Instant};

use stinger_client::{Fleet, Robot};
use stinger_fleet::campaign::{CampaignReport, SiteOutcome, StingerLink};
use stinger_proto::mission::Phase;
use stinger_proto::wire::StatusReport;
use stinger_tests::compose::{
    can_run, docker, fleet_with_campaign, CampaignInFleet, ComposeFleet, FleetSpec,
};

/// How soon a robot whose router died answers again through another. Its client sees the link
/// close at once when the router's process dies (within the 3 s lease when a link just goes
/// silent), then tries every router it knows at once (gallery-N.json5, retries 0.2-1 s): the
/// lease, one retry period and the declarations' propagation, rounded up.
const FAILOVER_WITHIN: Duration = Duration::from_secs(5);

/// The Stinger on gallery 3's router (deploy/zenoh/mesh/stinger-s2.json5).
const FAR: &str = "s2";
/// The Stinger on gallery 1's router, with the deployer and the campaign.
const NEAR: &str = "s1";

/// A mesh fleet up at `time_scale`, a host session on gallery 1's router, and a campaign
/// (`stingerctl campaign` with `args`) running in its container on gallery 1's router.
fn mesh_with_campaign(name: &str, time_scale: f64, args: &[&str]) -> CampaignInFleet {
    let spec = FleetSpec {
        time_scale,
        mesh: true,
        ..FleetSpec::default()
    };
    fleet_with_campaign(name, &spec, args)
}

/// Robot `id` as seen from the host (gallery 1's router), with a short time-out per query.
fn robot(rt: &tokio::runtime::Runtime, session: &Fleet, id: &str) -> Robot {
    rt.block_on(session.wait_for_robot(id, Duration::from_secs(20)))
        .unwrap_or_else(|e| panic!("{id} is not there: {e}"))
        .with_timeout(Duration::from_millis(800))
}

/// Waits until `robot` reports `phase`.
fn until_phase(rt: &tokio::runtime::Runtime, robot: &Robot, phase: Phase, timeout: Duration) {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if rt.block_on(robot.status()).is_ok_and(|s| s.phase == phase) {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("{} did not reach {phase} within {timeout:?}", robot.id());
}

/// A Stinger's status read by `stingerctl status` run in `container` (`docker exec`: no new
/// container, so it is quick), joining the mesh with gallery `gallery`'s list (its own
/// gallery's router first).
fn status_from_gallery(container: &str, gallery: u8, id: &str) -> Option<StatusReport> {
    let config = format!("/etc/stinger/mesh/gallery-{gallery}.json5");
    let out = std::process::Command::new("docker")
        .args([
            "exec",
            container,
            "stingerctl",
            "status",
            "--id",
            id,
            "--json",
            "--timeout-s",
            "3",
            "--zenoh-config",
            &config,
        ])
        .output()
        .expect("docker exec starts");
    if !out.status.success() {
        eprintln!(
            "{id} from gallery {gallery}: {} {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
        return None;
    }
    serde_json::from_slice(&out.stdout).ok()
}

/// The campaign's end: its report, after its exit code says every site was drilled or skipped
/// with a reason.
fn campaign_ends_well(fleet: &ComposeFleet, campaign: std::process::Child) -> CampaignReport {
    let out = campaign.wait_with_output().expect("the campaign ends");
    let report = fleet.report_of(&out).expect("a report");
    let (drilled, skipped, failed) = report.counts();
    eprintln!(
        "campaign: {drilled} drilled, {skipped} skipped, {failed} failed in {:.1} s of wall clock",
        report.wall_s
    );
    let bad: Vec<String> = report
        .sites
        .iter()
        .filter(|s| s.outcome.word() == "failed")
        .map(|s| format!("{}: {}", s.site, s.outcome.words()))
        .collect();
    assert!(bad.is_empty(), "sites failed: {bad:#?}");
    assert!(drilled >= 1, "nothing drilled: {:?}", report.sites);
    assert!(
        out.status.success(),
        "campaign exit {}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    report
}

/// `id`'s link in the report: never given up, its agent never restarted, every event once.
fn link_kept<'r>(report: &'r CampaignReport, id: &str) -> &'r StingerLink {
    let link = report
        .links
        .iter()
        .find(|l| l.stinger == id)
        .unwrap_or_else(|| panic!("{id}'s link in the report"));
    eprintln!("{link:?}");
    assert!(!link.lost, "{id} was given up for lost");
    assert_eq!(link.runs, 1, "{id}'s agent never restarted");
    assert_eq!(link.duplicates, 0, "{id}: events received twice");
    assert_eq!(link.gaps, 0, "{id}: events missing below the last");
    assert_eq!(link.missed, 0, "{id}: events lost for good");
    link
}

/// The last event number in `robot`'s own history.
fn last_event(rt: &tokio::runtime::Runtime, robot: &Robot) -> Option<u64> {
    rt.block_on(async {
        let mut events = robot.events().await.expect("events");
        let mut last = None;
        while let Ok(Ok(e)) = tokio::time::timeout(Duration::from_secs(2), events.next()).await {
            last = Some(e.seq);
        }
        last
    })
}

/// The site `id` was on at campaign second `at_s`.
fn site_at<'r>(
    report: &'r CampaignReport,
    id: &str,
    at_s: f64,
) -> &'r stinger_fleet::campaign::SiteResult {
    report
        .sites
        .iter()
        .filter(|s| s.stinger.as_deref() == Some(id))
        .filter(|s| s.start_s <= at_s)
        .max_by(|a, b| a.start_s.total_cmp(&b.start_s))
        .unwrap_or_else(|| panic!("{id}'s site at {at_s} s: {:?}", report.sites))
}

/// Waits until `container` no longer runs.
fn until_dead(container: &str) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        let running = docker(&["inspect", "--format", "{{.State.Running}}", container]);
        if running.is_ok_and(|r| r.trim() == "false") {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("{container} still runs 10 s after it was killed");
}

#[test]
fn a_router_killed_mid_campaign_its_stinger_answers_through_another_and_every_site_ends_well() {
    let Some(_one) = can_run("compose mesh router killed") else {
        return;
    };
    let started = Instant::now();
    let (fleet, rt, session, campaign) = mesh_with_campaign("meshkill", 20.0, &[]);
    let far = robot(&rt, &session, FAR);
    until_phase(&rt, &far, Phase::Drilling, Duration::from_secs(240));
    let router = fleet.container("router-3", 1).expect("gallery 3's router");
    let killed = Instant::now();
    docker(&["kill", &router]).expect("kill");
    until_dead(&router);
    // Every query from here on goes through gallery 1's router and, for s2, another router
    // than its own: its own is gone.
    let back = loop {
        if rt.block_on(far.status()).is_ok() {
            break killed.elapsed();
        }
        assert!(
            killed.elapsed() < FAILOVER_WITHIN + Duration::from_secs(25),
            "{FAR} never answered again after its router died"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    eprintln!(
        "gallery 3's router killed while {FAR} drilled; {FAR} answered again through another router {:.2} s later",
        back.as_secs_f64()
    );
    assert!(
        back < FAILOVER_WITHIN,
        "{FAR} answered again {back:?} after its router died; stated: within {FAILOVER_WITHIN:?}"
    );
    let report = campaign_ends_well(&fleet, campaign);
    link_kept(&report, FAR);
    link_kept(&report, NEAR);
    eprintln!(
        "compose mesh router killed: {:.0} s in all",
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn a_routers_cable_cut_and_healed_each_side_drills_on_and_the_campaign_reconciles() {
    let Some(_one) = can_run("compose mesh cable cut") else {
        return;
    };
    let started = Instant::now();
    // 10x: slow enough that s2's hole outlasts the time it takes to cut the cable.
    let (fleet, rt, session, campaign) =
        mesh_with_campaign("meshcut", 10.0, &["--lost-after-s", "60"]);
    let far = robot(&rt, &session, FAR);
    let near = robot(&rt, &session, NEAR);
    until_phase(&rt, &far, Phase::Drilling, Duration::from_secs(240));
    let at_cut = rt
        .block_on(far.status())
        .expect("s2 answers before the cut");
    let router = fleet.container("router-3", 1).expect("gallery 3's router");
    let cut = Instant::now();
    docker(&["network", "disconnect", &fleet.backbone(), &router]).expect("cut the cable");

    // Gallery 1's side loses s2 within the routers' lease, and keeps s1.
    let gone = loop {
        if rt.block_on(far.status()).is_err() {
            break cut.elapsed();
        }
        assert!(
            cut.elapsed() < Duration::from_secs(8),
            "{FAR} still answers at gallery 1 8 s after the cable was cut"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    let near_before = rt.block_on(near.status()).expect("s1 answers on its side");
    // Gallery 3's side: s2 through its own router (a session in that router's container),
    // twice, to see it go on.
    let first = status_from_gallery(&router, 3, FAR).expect("s2 answers on its side");
    std::thread::sleep(Duration::from_secs(1));
    let second = status_from_gallery(&router, 3, FAR).expect("s2 answers on its side again");
    let near_after = rt
        .block_on(near.status())
        .expect("s1 still answers on its side");
    assert!(
        rt.block_on(far.status()).is_err(),
        "{FAR} answered at gallery 1 while its router was cut off"
    );
    let wait = Duration::from_secs(10).saturating_sub(cut.elapsed());
    std::thread::sleep(wait);
    docker(&[
        "network",
        "connect",
        "--alias",
        "cable-3",
        &fleet.backbone(),
        &router,
    ])
    .expect("heal the cable");
    let held = cut.elapsed();
    let healed = Instant::now();
    let back = loop {
        if rt.block_on(far.status()).is_ok() {
            break healed.elapsed();
        }
        assert!(
            healed.elapsed() < Duration::from_secs(20),
            "{FAR} not back at gallery 1 20 s after the cable was healed"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    eprintln!(
        "cable of gallery 3 cut for {:.1} s: {FAR} gone at gallery 1 {:.1} s after the cut, back {:.1} s after the heal; \
         {FAR} {} {:.1} mm at {:.1} s when cut, on its side {} {:.1} mm at {:.1} s then {} {:.1} mm at {:.1} s; \
         {NEAR} {} at {:.1} s then {} at {:.1} s",
        held.as_secs_f64(),
        gone.as_secs_f64(),
        back.as_secs_f64(),
        at_cut.phase,
        at_cut.drill_depth_m * 1e3,
        at_cut.time_s,
        first.phase,
        first.drill_depth_m * 1e3,
        first.time_s,
        second.phase,
        second.drill_depth_m * 1e3,
        second.time_s,
        near_before.phase,
        near_before.time_s,
        near_after.phase,
        near_after.time_s,
    );
    // Each side went on: s2's hole deeper on its side than when it was cut off, its clock
    // running; s1's clock on the other side.
    assert!(
        first.drill_depth_m > at_cut.drill_depth_m,
        "{FAR} drilled no deeper while cut off: {:.4} m when cut, {:.4} m on its side",
        at_cut.drill_depth_m,
        first.drill_depth_m
    );
    assert!(
        second.time_s > first.time_s,
        "{FAR}'s clock stood still on its side"
    );
    assert!(
        near_after.time_s > near_before.time_s,
        "{NEAR}'s clock stood still"
    );

    let report = campaign_ends_well(&fleet, campaign);
    let link = link_kept(&report, FAR);
    let outage = link
        .outages
        .iter()
        .find(|o| o.back_s.is_some())
        .unwrap_or_else(|| {
            panic!(
                "the campaign saw {FAR} go and come back: {:?}",
                link.outages
            )
        });
    link_kept(&report, NEAR);
    let site = site_at(&report, FAR, outage.gone_s);
    assert!(
        matches!(
            site.outcome,
            SiteOutcome::Succeeded | SiteOutcome::Halted { .. }
        ),
        "{FAR}'s hole when cut off: {:?}",
        site.outcome
    );
    assert_eq!(
        link.last_seq,
        last_event(&rt, &far),
        "the campaign's last event of {FAR} against the robot's history"
    );
    eprintln!(
        "compose mesh cable cut: {:.0} s in all",
        started.elapsed().as_secs_f64()
    );
}
