//! Issue 19 over the network: a slip while nobody holds a Stinger, in a real campaign. The
//! campaign's robots are processes on loopback (this crate's `*-under-test` programs, scouting
//! off, a free port); Stinger s1's simulated world is armed with the test-only fault
//! `--test-fault-slip s1:right@4` (`stinger_tests::fault_injection`: the test agent program's
//! own, not the shipped agent's): once the hand-over is done (the deployer has let go) and the
//! bit is 4 mm into the hole at site c (koutzi-x+061.0), the rock under the right tip crumbles.
//!
//! What must follow, from the events and the report: the Stinger faults on the slip, the bit
//! stops and the brace stays (the legs keep their force), a `hold` need is raised and the holder
//! asked to grip; the campaign sends deployer d1, which grips; the need is met only then; the
//! Stinger is reset and released into the grip; the site fails with the reason (the slip, and
//! the hold); the campaign goes on to the next site (a), which is drilled. The world's own log
//! shows no fall: the body moved less than 2 cm from where it was when the rock crumbled until
//! it was held.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use stinger_campaign::launch::Programs;
use stinger_campaign::{run_campaign, start_fleet, LaunchOptions, RunOptions};
use stinger_client::{ClientError, Fleet};
use stinger_fleet::campaign::{ActivityKind, Campaign, SiteOutcome};
use stinger_fleet::robot::{RobotEvent, RobotEventMessage};
use stinger_proto::fleet::Supply;
use stinger_proto::mission::{EventKind, FaultReason, Phase, Verb};
use stinger_proto::wire::{EventBody, StatusReport};
use stinger_tests::fault_injection::SlipLog;

const AGENT: &str = env!("CARGO_BIN_EXE_stinger-agent-under-test");
const DEPLOYER: &str = env!("CARGO_BIN_EXE_deployment-robot-under-test");
const SUPPORT: &str = env!("CARGO_BIN_EXE_support-robot-under-test");
/// As the other fleet tests.
const TIME_SCALE: f64 = 40.0;
/// The hole's depth at which the rock crumbles, and the hole's depth.
const SLIP_AT_MM: f64 = 4.0;
const HOLE_MM: f64 = 10.0;

/// Two Koutzi sections the planner braces in: x+061.0 (site c, where the rock crumbles) and
/// x+023.5 (site a, drilled after the recovery).
const MINE: &str = r#"
name = "hold"
depot_station_m = 0.0
[[sections]]
station_m = 5.0
koutzi = "koutzi-x+023.5"
[[sections]]
station_m = 15.0
koutzi = "koutzi-x+061.0"
[[sites]]
id = "a"
station_m = 5.0
[[sites]]
id = "c"
station_m = 15.0
"#;

fn campaign(dir: &std::path::Path) -> Campaign {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("mine.toml"), MINE).unwrap();
    let path = dir.join("campaign.toml");
    let text = format!(
        "name = \"hold\"\nmine = \"mine.toml\"\ntime_scale = {TIME_SCALE}\nsites = [\"c\", \"a\"]\n\
         [robots]\nstingers = [\"s1\"]\ndeployers = [\"d1\"]\n\
         [rules]\nassign = {{ s1 = [\"c\", \"a\"] }}\n[drill]\ndepth_mm = {HOLE_MM}\n"
    );
    std::fs::write(&path, text).unwrap();
    stinger_campaign::load(&path).unwrap().0
}

/// A step the test watches: (who, what).
type Log = Arc<Mutex<Vec<(String, String)>>>;

fn push(log: &Log, who: &str, what: String) {
    log.lock().unwrap().push((who.into(), what));
}

/// Records s1's fault, hold need, holder requests, goal ends and phase changes, with s1's
/// status just after the fault; and d1's grips and lettings go.
async fn watch(
    fleet: &Fleet,
    log: Log,
    after_fault: Arc<Mutex<Option<StatusReport>>>,
) -> Vec<tokio::task::JoinHandle<()>> {
    let s1 = fleet.robot("s1").unwrap();
    let mut events = s1.events().await.unwrap();
    let l = log.clone();
    let stinger = tokio::spawn(async move {
        loop {
            let e = match events.next().await {
                Ok(e) => e,
                Err(ClientError::EventsMissed { count }) => panic!("s1: {count} events lost"),
                Err(_) => break,
            };
            let EventBody::Controller(kind) = &e.event else {
                continue;
            };
            let step = match kind {
                EventKind::Fault { reason } => {
                    let status = s1.status().await.ok();
                    *after_fault.lock().unwrap() = status;
                    format!("fault {reason:?}")
                }
                EventKind::NeedRaised {
                    supply: Supply::Hold,
                    ..
                } => "need hold".into(),
                EventKind::NeedMet {
                    supply: Supply::Hold,
                } => "hold met".into(),
                EventKind::HolderRequested { load_fraction } => {
                    format!("holder asked {load_fraction}")
                }
                EventKind::BraceVerified => "brace verified".into(),
                EventKind::FaultCleared => "fault cleared".into(),
                EventKind::GoalFinished { verb, outcome, .. } => {
                    format!("{verb} {outcome}")
                }
                _ => continue,
            };
            push(&l, "s1", format!("{step} ({})", e.phase));
        }
    });
    let d1 = fleet.deployer("d1").unwrap();
    let mut events = d1.events::<RobotEventMessage>().await.unwrap();
    let deployer = tokio::spawn(async move {
        while let Ok(m) = events.next().await {
            let step = match m.event {
                RobotEvent::Gripped { stinger, .. } => format!("gripped {stinger}"),
                RobotEvent::LetGo { stinger, .. } => format!("let go {stinger}"),
                RobotEvent::Placed { stinger, plan } => {
                    format!("placed {stinger} at {}", plan.site)
                }
                _ => continue,
            };
            push(&log, "d1", step);
        }
    });
    vec![stinger, deployer]
}

fn position(log: &[(String, String)], who: &str, starts: &str, from: usize) -> Option<usize> {
    log.iter()
        .enumerate()
        .skip(from)
        .find(|(_, (w, s))| w == who && s.starts_with(starts))
        .map(|(i, _)| i)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slip_while_unheld_is_held_by_a_deployer_before_anything_moves_and_the_campaign_goes_on()
{
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../out/fleet-hold")
        .join(std::process::id().to_string());
    let _ = std::fs::remove_dir_all(&dir);
    let c = campaign(&dir);
    let slip_log = dir.join("slip.json");
    let options = LaunchOptions {
        programs: Programs {
            agent: AGENT.into(),
            deployer: DEPLOYER.into(),
            support: SUPPORT.into(),
        },
        time_scale: c.time_scale,
        robot_logs: std::env::var_os("STINGER_ROBOT_LOGS").is_some(),
        agent_args: vec![
            "--test-fault-slip".into(),
            format!("s1:right@{SLIP_AT_MM}"),
            "--test-fault-log".into(),
            slip_log.display().to_string(),
        ],
        secure: None,
    };
    let mut local = start_fleet(&c, &options).await.unwrap();
    let log: Log = Arc::default();
    let after_fault = Arc::new(Mutex::new(None));
    let watchers = watch(&local.fleet, log.clone(), after_fault.clone()).await;
    let report = run_campaign(
        &local.fleet,
        &c,
        0.0,
        RunOptions {
            verbose: true,
            lost_after: Duration::from_secs(2),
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
    let log = log.lock().unwrap().clone();
    for (who, step) in &log {
        eprintln!("{who}: {step}");
    }
    let world: SlipLog = serde_json::from_str(
        &std::fs::read_to_string(&slip_log).expect("the slip happened: its log is written"),
    )
    .unwrap();
    eprintln!("the world: {world:?}");
    let _ = std::fs::remove_dir_all(&dir);

    // The report: c failed with the slip and the hold as its reason; a drilled after it.
    let site = |id: &str| report.sites.iter().find(|s| s.site == id).unwrap();
    let SiteOutcome::Failed { reason } = &site("c").outcome else {
        panic!("c did not fail: {}", report.table());
    };
    assert!(
        reason.starts_with("drill: ") && reason.contains("right leg"),
        "the slip is the reason: {reason}"
    );
    assert!(
        reason.contains("slipped while nobody held it: d1 gripped it"),
        "the hold is in the reason: {reason}"
    );
    assert!(!reason.contains("not recovered"), "recovered: {reason}");
    assert_eq!(
        site("a").outcome,
        SiteOutcome::Succeeded,
        "{}",
        report.table()
    );
    assert!(site("a").depth_m >= HOLE_MM / 1000.0 - 1e-4);
    let recovered = report
        .timeline
        .iter()
        .any(|a| a.kind == ActivityKind::Recover && a.site.as_deref() == Some("c") && a.ok);
    assert!(
        recovered,
        "a recovery on the timeline: {:?}",
        report.timeline
    );

    // The events, in order (each robot's own stream in its order; between the two, only what
    // one robot's step waits for): after the hand-over (d1 let go), the slip's fault while
    // drilling with the hold asked (the need, the holder asked to grip fully); then d1 grips,
    // which meets the need; only then the fault cleared (reset) and the release into the grip.
    let verified = position(&log, "s1", "brace verified", 0).unwrap();
    let let_go = position(&log, "d1", "let go s1", verified).unwrap();
    let fault = position(&log, "s1", "fault ", let_go).expect("a fault after the hand-over");
    let (_, step) = &log[fault];
    assert!(
        step.contains("ContactLost") || step.contains("LegSlipping"),
        "a slip's fault: {step}"
    );
    let need = position(&log, "s1", "need hold", let_go).expect("a hold need");
    let asked = position(&log, "s1", "holder asked 1", let_go).expect("the holder asked to grip");
    let gripped = position(&log, "d1", "gripped s1", let_go).expect("d1 grips s1");
    let met = position(&log, "s1", "hold met", need).expect("the hold met");
    let cleared = position(&log, "s1", "fault cleared", fault).expect("reset");
    let released = position(&log, "s1", &format!("{} succeeded", Verb::Release), fault)
        .expect("released into the grip");
    assert!(
        asked < met && gripped < cleared && met < cleared && cleared < released,
        "{log:?}"
    );
    let drill_failed = position(&log, "s1", &format!("{} failed", Verb::Drill), let_go)
        .expect("the drill goal failed");
    assert!(drill_failed < met, "{log:?}");
    // Nothing drilled on between the slip and the hold.
    assert!(
        position(&log, "s1", &format!("{} succeeded", Verb::Drill), fault)
            .is_none_or(|d| d > released),
        "{log:?}"
    );

    // The Stinger's own word just after the fault: the bit stopped, the brace kept.
    let status = after_fault
        .lock()
        .unwrap()
        .clone()
        .expect("a status after the fault");
    assert_eq!(status.phase, Phase::Fault);
    assert!(!status.drill_spinning, "the bit stopped");
    assert!(
        status.faults.iter().any(|f| matches!(
            f,
            FaultReason::ContactLost { .. } | FaultReason::LegSlipping { .. }
        )),
        "{:?}",
        status.faults
    );
    assert!(status.needs.iter().any(|n| n.supply == Supply::Hold));
    let forces = status.forces.leg_force_n;
    // Still pressing on the rock (how much each keeps depends on where the planner braced).
    let contact_n = stinger_control::controller::ControllerConfig::default().contact_threshold_n;
    assert!(
        forces[0] > contact_n && forces[1] > contact_n,
        "the central and left legs keep the brace: {forces:?}"
    );

    // The world: the rock crumbled while nobody held the body, the bit stopped within a
    // tenth of a second, the body did not fall before the deployer held it.
    assert!(world.depth_m >= SLIP_AT_MM / 1000.0);
    let stopped = world.bit_stopped_after_s.expect("the bit stopped");
    assert!(stopped < 0.1, "the bit turned {stopped} s on");
    let held = world.held_at_s.expect("held after the slip");
    assert!(held > world.slipped_at_s);
    assert!(
        world.moved_unheld_m < 0.02,
        "the body moved {:.1} mm before it was held",
        world.moved_unheld_m * 1e3
    );
    assert!(
        world.min_leg_force_unheld_n[0] > contact_n && world.min_leg_force_unheld_n[1] > contact_n,
        "the brace kept its force until held: {:?}",
        world.min_leg_force_unheld_n
    );
}
