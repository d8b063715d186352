//! The fleet in containers (issue 13, docs/fleet.md "The fleet in containers"): the compose
//! project of `deploy/compose.yml` on real containers, one project at a time, each brought down
//! when its test ends. Without the Docker engine or the image (`deploy/build-images`) these
//! skip, saying why; in CI they fail instead.
//!
//! - a campaign over the compose fleet gives the same per-site results as the same campaign
//!   run by `stingerctl fleet`'s launcher on the host, and the fleet's `recorder` service
//!   recorded every robot (read back by PyPI's `mcap`);
//! - a Stinger cut off the network mid-drill (`docker network disconnect`, 10 s) keeps its
//!   brace, ends its hole, is seen to go and come back, and every event it published while cut
//!   off reaches the campaign, none twice;
//! - the router restarted mid-campaign: every robot is back within a stated time and the
//!   campaign finishes;
//! - a Stinger's container killed while braced: its site fails with the reason, the others are
//!   drilled;
//! - the deployment robot's container killed while it holds a Stinger: the Stinger stays held
//!   or braced, nothing lets go.

use std::time::{Duration, Instant};

use stinger_fleet::campaign::SiteOutcome;
use stinger_proto::mission::Phase;
use stinger_tests::compose::{
    can_run, docker, first_drilling, fleet_with_campaign, host_campaign, outcomes, until_phase,
    CampaignInFleet, ComposeFleet, FleetSpec,
};
use stinger_tests::python::{python_or_skip, read_mcap};

/// A compose fleet up at `time_scale`, a host session on it, and a campaign (`stingerctl
/// campaign` with `args`) running in its container.
fn campaign_at(name: &str, time_scale: f64, args: &[&str]) -> CampaignInFleet {
    let spec = FleetSpec {
        time_scale,
        ..FleetSpec::default()
    };
    fleet_with_campaign(name, &spec, args)
}

/// The compose `recorder` service's file (stopped with SIGINT as `down` stops it, then copied
/// out of its volume), read by PyPI's `mcap`: every robot of the fleet recorded, each Stinger's
/// events numbered from 0 with none missing, its telemetry and scene there.
fn recorded_the_fleet(fleet: &ComposeFleet) {
    let Some(python) = python_or_skip("compose recorder") else {
        return;
    };
    let container = fleet
        .container("recorder", 1)
        .expect("the recorder's container");
    fleet
        .run(&["stop", "recorder"])
        .expect("the recorder stops");
    let dir = std::env::temp_dir().join(format!("stinger-compose-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("fleet.mcap");
    docker(&[
        "cp",
        &format!("{container}:/recordings/fleet.mcap"),
        &file.display().to_string(),
    ])
    .expect("the recording is copied out");
    let skip = ["/scene", "/tf", "/log", "/telemetry", "/status"];
    let channels = read_mcap(&python, &file, &skip).expect("PyPI's mcap reads it");
    for id in ["s1", "s2"] {
        let events = &channels[&format!("fleet/stinger/{id}/events")];
        let seqs: Vec<u64> = events["data"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["seq"].as_u64().unwrap())
            .collect();
        assert!(seqs.len() > 5, "{id}: {seqs:?}");
        assert_eq!(
            seqs,
            (0..seqs.len() as u64).collect::<Vec<_>>(),
            "{id}: every event from 0, none missing"
        );
        let telemetry = &channels[&format!("fleet/stinger/{id}/telemetry")];
        assert_eq!(telemetry["schema_name"], "stinger.TelemetrySample");
        assert!(telemetry["count"].as_u64().unwrap() > 100, "{id}");
        assert!(channels[&format!("fleet/stinger/{id}/scene")]["count"].as_u64() > Some(0));
    }
    for (key, schema) in [
        ("fleet/deployer/d1/status", "stinger.DeployerStatus"),
        ("fleet/support/u1/status", "stinger.SupportStatus"),
        ("fleet/deployer/d1/events", "stinger.RobotEventMessage"),
    ] {
        assert_eq!(channels[key]["schema_name"], schema, "{key}");
        assert!(channels[key]["count"].as_u64() > Some(0), "{key}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_campaign_in_containers_gives_the_same_sites_as_on_the_host() {
    let Some(_one) = can_run("compose campaign") else {
        return;
    };
    let mut spec = FleetSpec::default();
    spec.services.push("recorder");
    let fleet = ComposeFleet::up("campaign", &spec).expect("the fleet comes up");
    let t = Instant::now();
    let (report, out) = fleet.campaign(&[]).expect("the campaign runs");
    eprintln!(
        "compose campaign: {:?} in {:.1} s",
        report.counts(),
        t.elapsed().as_secs_f64()
    );
    let failed: Vec<String> = report
        .sites
        .iter()
        .filter(|s| s.outcome.word() == "failed")
        .map(|s| format!("{}: {}", s.site, s.outcome.words()))
        .collect();
    assert!(
        out.status.success(),
        "the campaign container's exit code says it failed: {}\n{failed:#?}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    // The REST plugin answers from the host.
    let url = format!(
        "http://127.0.0.1:{}/fleet/stinger/s1/status?format=json",
        fleet.rest_port
    );
    let body = std::process::Command::new("curl")
        .args(["-sf", "--max-time", "5", &url])
        .output()
        .expect("curl runs");
    let text = String::from_utf8_lossy(&body.stdout);
    assert!(
        body.status.success() && text.contains("\"robot_id\""),
        "REST {url}: {} {text}",
        body.status
    );
    recorded_the_fleet(&fleet);
    drop(fleet);

    // The same campaign file by the host's launcher (the programs beside the test).
    let host = host_campaign(stinger_tests::programs_under_test!());
    assert_eq!(
        outcomes(&report),
        outcomes(&host),
        "containers and host disagree on the sites"
    );
    let (drilled, skipped, failed) = report.counts();
    assert!(
        drilled >= 1 && failed == 0,
        "{drilled} drilled, {skipped} skipped, {failed} failed"
    );
}

#[test]
fn a_stinger_cut_off_mid_drill_keeps_its_brace_and_loses_no_event() {
    let Some(_one) = can_run("compose partition") else {
        return;
    };
    // 10x: slow enough that the hole outlasts the time it takes to cut the network.
    let (fleet, rt, session, campaign) = campaign_at("partition", 10.0, &["--lost-after-s", "60"]);
    let (drilling, container) = first_drilling(&fleet, &rt, &session);
    let cut = Instant::now();
    docker(&["network", "disconnect", &fleet.network(), &container]).expect("cut");
    std::thread::sleep(Duration::from_secs(10));
    docker(&["network", "connect", &fleet.network(), &container]).expect("reconnect");
    eprintln!(
        "{drilling} ({container}) cut off for {:.1} s",
        cut.elapsed().as_secs_f64()
    );
    let out = campaign.wait_with_output().expect("the campaign ends");
    let report = fleet.report_of(&out).expect("a report");
    let link = report
        .links
        .iter()
        .find(|l| l.stinger == drilling)
        .expect("the cut Stinger's link");
    eprintln!("{link:?}");
    assert!(
        link.outages.iter().any(|o| o.back_s.is_some()),
        "the campaign saw {drilling} go and come back: {:?}",
        link.outages
    );
    assert!(!link.lost, "{drilling} was given up for lost");
    assert_eq!(link.duplicates, 0, "events received twice");
    assert_eq!(link.gaps, 0, "events missing below the last");
    assert_eq!(link.missed, 0, "events lost for good");
    assert_eq!(link.runs, 1, "the agent never restarted");
    // The hole it was drilling when cut: ended (drilled or halted), not failed.
    let site = report
        .sites
        .iter()
        .filter(|s| s.stinger.as_deref() == Some(drilling.as_str()))
        .find(|s| s.start_s <= link.outages[0].gone_s)
        .expect("the site it drilled when cut");
    assert!(
        matches!(
            site.outcome,
            SiteOutcome::Succeeded | SiteOutcome::Halted { .. }
        ),
        "{drilling}'s hole when cut: {:?}",
        site.outcome
    );
    // Nothing it published is missing: the campaign's last event is the robot's last.
    let robot = rt
        .block_on(session.wait_for_robot(&drilling, Duration::from_secs(10)))
        .expect("back on the network");
    let last = rt.block_on(async {
        let mut events = robot.events().await.expect("events");
        let mut last = None;
        while let Ok(Ok(e)) = tokio::time::timeout(Duration::from_secs(2), events.next()).await {
            last = Some(e.seq);
        }
        last
    });
    assert_eq!(
        link.last_seq, last,
        "the campaign's last event against the robot's history"
    );
    assert!(
        out.status.success(),
        "campaign exit {}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_router_restarted_mid_campaign_every_robot_comes_back_and_it_finishes() {
    let Some(_one) = can_run("compose router restart") else {
        return;
    };
    let (fleet, rt, session, campaign) = campaign_at("restart", 20.0, &[]);
    rt.block_on(until_phase(
        &session,
        &["s1", "s2"],
        Phase::Braced,
        Duration::from_secs(240),
    ));
    drop(session);
    let t = Instant::now();
    fleet
        .run(&["restart", "-t", "2", "router"])
        .expect("restart");
    let restarted = t.elapsed();
    // Every robot's token back at the router, seen from a new session on the host.
    let back = rt.block_on(async {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            assert!(Instant::now() < deadline, "robots not back within 60 s");
            let Ok(session) = fleet.session("fleet").await else {
                tokio::time::sleep(Duration::from_millis(100)).await;
                continue;
            };
            let stingers = session
                .list(Duration::from_secs(1))
                .await
                .unwrap_or_default();
            let d1 = session.deployer("d1").expect("d1's keys");
            let u1 = session.support("u1").expect("u1's keys");
            let short = Duration::from_millis(500);
            if stingers.len() == 2
                && d1.wait_present(&session, short).await.is_ok()
                && u1.wait_present(&session, short).await.is_ok()
            {
                return t.elapsed();
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    });
    eprintln!(
        "router restarted in {:.1} s; every robot's token back {:.1} s after the restart began",
        restarted.as_secs_f64(),
        back.as_secs_f64()
    );
    assert!(
        back < restarted + Duration::from_secs(10),
        "robots back within 10 s of the router: {back:?} (restart took {restarted:?})"
    );
    let out = campaign.wait_with_output().expect("the campaign ends");
    let report = fleet.report_of(&out).expect("a report");
    let (drilled, skipped, failed) = report.counts();
    eprintln!("after the restart: {drilled} drilled, {skipped} skipped, {failed} failed");
    assert!(
        report.sites.iter().all(|s| s.outcome.word() != "failed"),
        "a site failed: {:?}",
        report.sites
    );
    assert!(
        out.status.success(),
        "campaign exit {}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_stinger_container_killed_while_braced_fails_its_site_and_the_rest_finish() {
    let Some(_one) = can_run("compose killed stinger") else {
        return;
    };
    let (fleet, rt, session, campaign) = campaign_at("killed", 20.0, &["--lost-after-s", "5"]);
    // Drilling: braced, and no deployer holds it (one holding a Stinger that dies keeps
    // holding it, out of the campaign: that is the deployer test's case).
    let (braced, container) = first_drilling(&fleet, &rt, &session);
    docker(&["kill", &container]).expect("kill");
    eprintln!("killed {braced} ({container}) while braced");
    let out = campaign.wait_with_output().expect("the campaign ends");
    let report = fleet.report_of(&out).expect("a report");
    let failed: Vec<_> = report
        .sites
        .iter()
        .filter(|s| s.outcome.word() == "failed")
        .collect();
    assert_eq!(failed.len(), 1, "one site failed: {:?}", report.sites);
    let SiteOutcome::Failed { reason } = &failed[0].outcome else {
        unreachable!()
    };
    assert!(
        reason.contains(&braced) && reason.contains("lost"),
        "the reason names the Stinger and its loss: {reason}"
    );
    let (drilled, _, _) = report.counts();
    assert!(
        drilled >= 1,
        "the other Stinger drilled: {:?}",
        report.sites
    );
    assert_eq!(
        out.status.code(),
        Some(1),
        "a failed site is exit code 1: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_deployers_container_killed_while_holding_lets_nothing_go() {
    let Some(_one) = can_run("compose killed deployer") else {
        return;
    };
    let (fleet, rt, session, mut campaign) = campaign_at("holding", 10.0, &[]);
    // Held: the deployer has placed the Stinger and holds it while it braces.
    let held = rt.block_on(until_phase(
        &session,
        &["s1", "s2"],
        Phase::InitialBracing,
        Duration::from_secs(240),
    ));
    let deployer = fleet
        .container("deployer", 1)
        .expect("the deployer's container");
    docker(&["kill", &deployer]).expect("kill");
    eprintln!("killed the deployer while it held {held}");
    let robot = rt
        .block_on(session.wait_for_robot(&held, Duration::from_secs(5)))
        .expect("the Stinger")
        .with_timeout(Duration::from_secs(2));
    // Well past the Stinger's wait for its holder (30 s of its time, 3 s at 10x).
    let watch_until = Instant::now() + Duration::from_secs(15);
    let mut phases = Vec::new();
    let mut worst_moved_m: f64 = 0.0;
    while Instant::now() < watch_until {
        if let Ok(s) = rt.block_on(robot.status()) {
            if phases.last() != Some(&s.phase) {
                phases.push(s.phase);
            }
            if let Some(h) = &s.holder {
                worst_moved_m = worst_moved_m.max(h.moved_m.abs());
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = campaign.kill();
    let _ = campaign.wait();
    eprintln!("{held}'s phases after the kill: {phases:?}, moved {worst_moved_m:.4} m");
    // The campaign may reset a fault (its recovery), which leaves the legs where they are; it
    // must never get the Stinger to retract or drill on a brace its dead holder never saw
    // verified.
    let unplanned = [
        Phase::Releasing,
        Phase::Stowed,
        Phase::DrillApproaching,
        Phase::Drilling,
    ];
    assert!(
        !phases.iter().any(|p| unplanned.contains(p)),
        "{held} let go or drilled: {phases:?}"
    );
    // It heard its holder go.
    let heard = rt.block_on(async {
        let mut events = robot.events().await.expect("events");
        let mut heard = Vec::new();
        while let Ok(Ok(e)) = tokio::time::timeout(Duration::from_secs(2), events.next()).await {
            if e.text.contains("holder d1 is gone")
                || e.text.contains("holder carrying the body went away")
            {
                heard.push(e.text);
            }
        }
        heard
    });
    assert!(!heard.is_empty(), "{held} never said its holder was gone");
    eprintln!("{held} said: {heard:?}");
    assert!(
        worst_moved_m < 0.01,
        "the body moved {worst_moved_m} m under a dead holder"
    );
}
