//! A zone stop mid-campaign on the compose fleet (issue 23, docs/fleet.md "Zone stop"): the
//! project of `deploy/compose.yml` on real containers, the campaign in its own container, the
//! zone order from the host through the router.
//!
//! - every robot the zone stops is stopped within 100 ms of the order, measured from its own
//!   `zone` event: the wall-clock time the robot stamped on it when it stopped (the containers
//!   share the host's clock), against the time the order left the host; the time the event
//!   reached the host is printed beside it;
//! - the drilling Stinger keeps its brace, nothing it holds moves while the zone is stopped;
//! - after the clear the campaign resets the robots the zone stopped (the drilling Stinger, the
//!   support robot) and ends with every site drilled or skipped with a reason, the wait in its
//!   report.
//!
//! Without the Docker engine or the image (`deploy/build-images`) it skips, saying why; in CI it
//! fails instead.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use stinger_client::{ClientError, Fleet};
use stinger_fleet::campaign::SiteOutcome;
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::robot::{RobotEvent, RobotEventMessage};
use stinger_proto::mission::Phase;
use stinger_proto::wire::{AgentEvent, EventBody};
use stinger_proto::zone::{ZoneAction, ZoneEvent, ZoneOrder};
use stinger_tests::compose::{can_run, first_drilling, fleet_with_campaign, FleetSpec};
use stinger_tests::zone::held_still_then_cleared;
use tokio::sync::mpsc;

/// The stop's bound, from the issue.
const WITHIN: Duration = Duration::from_millis(100);

/// Every robot's zone events as they reach the host: (robot, arrival, event).
type Heard = mpsc::UnboundedReceiver<(String, Instant, ZoneEvent)>;

/// Follows the zone events of the Stingers `stingers` and of the fleet robots `others`
/// (`role/id`), each stamped with its arrival.
async fn follow_zone_events(fleet: &Fleet, stingers: &[&str], others: &[&str]) -> Heard {
    let (tx, rx) = mpsc::unbounded_channel();
    for id in stingers {
        let mut events = fleet.robot(id).unwrap().events().await.unwrap();
        let (tx, who) = (tx.clone(), format!("stinger/{id}"));
        tokio::spawn(async move {
            loop {
                match events.next().await {
                    Ok(e) => {
                        if let EventBody::Agent(AgentEvent::Zone(z)) = e.event {
                            let _ = tx.send((who.clone(), Instant::now(), z));
                        }
                    }
                    Err(ClientError::EventsMissed { .. }) => {}
                    Err(_) => break,
                }
            }
        });
    }
    for robot in others {
        let (role, id) = robot.split_once('/').unwrap();
        let peer = match role {
            "deployer" => fleet.deployer(id),
            _ => fleet.support(id),
        }
        .unwrap();
        let mut events = peer.events::<RobotEventMessage>().await.unwrap();
        let (tx, who) = (tx.clone(), robot.to_string());
        tokio::spawn(async move {
            loop {
                match events.next().await {
                    Ok(m) => {
                        if let RobotEvent::Zone(z) = m.event {
                            let _ = tx.send((who.clone(), Instant::now(), z));
                        }
                    }
                    Err(ClientError::EventsMissed { .. }) => {}
                    Err(_) => break,
                }
            }
        });
    }
    rx
}

/// Whether robot `role/id` is stopped now, by its status.
async fn is_stopped(fleet: &Fleet, robot: &str) -> bool {
    let (role, id) = robot.split_once('/').unwrap();
    match role {
        "stinger" => fleet.robot(id).unwrap().status().await.unwrap().phase == Phase::EStop,
        "deployer" => {
            let s: DeployerStatus = fleet.deployer(id).unwrap().status().await.unwrap();
            s.state == "e_stop"
        }
        _ => {
            let s: stinger_fleet::support::SupportStatus =
                fleet.support(id).unwrap().status().await.unwrap();
            s.state == "e_stop"
        }
    }
}

#[test]
fn a_zone_stop_mid_campaign_stops_its_robots_within_100_ms_and_the_campaign_resumes() {
    let Some(_one) = can_run("compose zone stop") else {
        return;
    };
    let spec = FleetSpec {
        time_scale: 20.0,
        ..FleetSpec::default()
    };
    let (fleet, rt, session, campaign) = fleet_with_campaign("zone", &spec, &[]);
    let (drilling, _) = first_drilling(&fleet, &rt, &session);
    let ask = Duration::from_secs(3);
    let stopped = rt.block_on(async {
        let mut heard =
            follow_zone_events(&session, &["s1", "s2"], &["deployer/d1", "support/u1"]).await;
        let stinger = session.robot(&drilling).unwrap().with_timeout(ask);
        let before = stinger.status().await.unwrap();
        let station = before
            .station_m
            .expect("a placed Stinger knows its station");
        // The drift from the depot to the drilling Stinger and a margin past its legs: the
        // robots at the depot and on the way are in it too.
        let order = ZoneOrder {
            by: "compose-test".into(),
            from_m: 0.0,
            to_m: station + 1.0,
            margin_m: 1.0,
        };
        let sent = Instant::now();
        let sent_unix_ms = stinger_node::zone::now_unix_ms().expect("a wall clock");
        let stop = session
            .zone("zone-c", ZoneAction::Stop, &order, ask)
            .await
            .unwrap();
        assert!(
            stop.silent.is_empty() && stop.refusals.is_empty() && stop.untrusted.is_empty(),
            "{stop:?}"
        );
        let stopped: Vec<String> = stop.stopped().map(|a| a.robot.clone()).collect();
        assert!(
            stopped.contains(&format!("stinger/{drilling}")),
            "the drilling Stinger is in the zone: {stop:?}"
        );
        // Each stopped robot's own event: when it stopped by its stamp, and when the event
        // reached the host.
        let mut first_heard: BTreeMap<String, (u64, Duration)> = BTreeMap::new();
        let deadline = tokio::time::Instant::now() + Duration::from_secs(2);
        while first_heard.len() < stopped.len() {
            let Ok(Some((who, at, z))) = tokio::time::timeout_at(deadline, heard.recv()).await
            else {
                break;
            };
            if z.zone == "zone-c" && z.action == ZoneAction::Stop && z.stopped {
                assert_eq!(z.by, "compose-test", "{z:?}");
                let stamped = z.at_unix_ms.expect("a stamped zone event");
                first_heard
                    .entry(who)
                    .or_insert((stamped.saturating_sub(sent_unix_ms), at - sent));
            }
        }
        eprintln!(
            "zone stop: per robot, (ms from the order to its stop by its own stamp, its event \
             at the host): {first_heard:?}"
        );
        for r in &stopped {
            let (stopped_ms, _) = first_heard
                .get(r)
                .unwrap_or_else(|| panic!("{r} published no zone event: {first_heard:?}"));
            assert!(
                Duration::from_millis(*stopped_ms) <= WITHIN,
                "{r} stopped {stopped_ms} ms after the order"
            );
            assert!(is_stopped(&session, r).await, "{r} is stopped");
        }
        for a in stop.answers.iter().filter(|a| !a.stopped) {
            assert!(
                !is_stopped(&session, &a.robot).await,
                "{} outside: {a:?}",
                a.robot
            );
        }
        // Nothing in the zone moves (60 s of the robots' time), then the clear.
        held_still_then_cleared(&session, &stinger, "zone-c", &order, Duration::from_secs(3)).await;
        stopped
    });
    let out = campaign.wait_with_output().expect("the campaign ends");
    let report = fleet.report_of(&out).expect("a report");
    eprintln!("{}", report.table());
    for s in &report.sites {
        assert!(
            !matches!(s.outcome, SiteOutcome::Failed { .. }),
            "every site drilled or skipped with a reason: {}",
            report.table()
        );
    }
    let waited = report
        .sites
        .iter()
        .find(|s| {
            s.stinger.as_deref() == Some(drilling.as_str())
                && s.zone_waits.iter().any(|w| w.robots.contains(&drilling))
        })
        .unwrap_or_else(|| panic!("{drilling}'s site shows no zone wait: {:?}", report.sites));
    let w = waited
        .zone_waits
        .iter()
        .find(|w| w.robots.contains(&drilling))
        .unwrap();
    assert_eq!((w.zone.as_str(), w.by.as_str()), ("zone-c", "compose-test"));
    assert!(
        matches!(
            waited.outcome,
            SiteOutcome::Succeeded | SiteOutcome::Halted { .. }
        ),
        "the stopped hole was drilled after the clear: {}",
        report.table()
    );
    assert!(
        out.status.success(),
        "campaign exit {}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    // The campaign reset the robots it waited on and the support robots the zone stopped.
    rt.block_on(async {
        for r in &stopped {
            if r.starts_with("support/") || *r == format!("stinger/{drilling}") {
                assert!(
                    !is_stopped(&session, r).await,
                    "{r} still stopped after the campaign"
                );
            }
        }
    });
}
