//! The deployment and support robots as programs over loopback (docs/fleet.md): a deployment
//! robot grips, lifts and places a Stinger (an agent with a remote holder) at a site of the
//! sample mine with the planner's plan, the hand-over runs between them by themselves and the
//! brace is verified; it refuses to lift the braced Stinger (`stinger_loaded`); a site the
//! planner refuses fails with its reason; a support robot serves a low-battery need and the
//! need is met; bad commands to both robots get their refusal codes and change nothing.

use std::time::Duration;

use clap::Parser;
use stinger_agent::config::{AgentConfig, HolderMode};
use stinger_client::{ClientError, Fleet, RoleRobot};
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::robot::{RobotEvent, RobotEventMessage, RobotOutcome};
use stinger_fleet::support::SupportStatus;
use stinger_proto::codec::MAX_REQUEST_PAYLOAD_BYTES;
use stinger_proto::mission::{BraceArgs, EventKind, GoalId, Phase};
use stinger_proto::wire::{EventBody, EventMessage, GoalState, NoArgs, RejectCode};
use stinger_robots::cli::{serve_deployer, serve_support, DeployerArgs, SupportArgs};
use stinger_tests::{
    agent_config, fleet, fleet_robot_args, free_port, raw_get, start_agent, RawReply, SpawnedAgent,
};

const DEPLOYER: &str = env!("CARGO_BIN_EXE_deployment-robot-under-test");
const SUPPORT: &str = env!("CARGO_BIN_EXE_support-robot-under-test");
/// The Stinger starts stowed in a Koutzi section; the deployer puts it where the mine says.
const DEPOT_SCENARIO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../sim-backend/scenarios/koutzi-plan.toml"
);
const TIME_SCALE: f64 = 50.0;
const WAIT: Duration = Duration::from_secs(60);

fn remote_stinger(port: u16) -> AgentConfig {
    AgentConfig {
        scenario: Some(DEPOT_SCENARIO.into()),
        holder: HolderMode::Remote,
        time_scale: TIME_SCALE,
        ..agent_config("s1", port, &[])
    }
}

fn refused(result: Result<impl std::fmt::Debug, ClientError>) -> (RejectCode, String) {
    match result {
        Err(ClientError::Rejected(r)) => (r.code, r.reason),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

/// Waits for goal `g` of a deployment robot to end; its outcome.
async fn deployer_goal(d: &RoleRobot, g: GoalId) -> RobotOutcome {
    stinger_tests::deployer_outcome(d, g, WAIT).await
}

fn kind(e: &EventMessage) -> String {
    serde_json::to_value(&e.event).unwrap_or_default()["kind"]
        .as_str()
        .unwrap_or_default()
        .to_string()
}

/// Events from `stream` up to and including the first for which `last` is true (30 s at most).
async fn events_until<T: serde::de::DeserializeOwned + Send + 'static>(
    stream: &mut stinger_client::EventStream<T>,
    mut last: impl FnMut(&T) -> bool,
) -> Vec<T> {
    let mut seen = Vec::new();
    let read = async {
        loop {
            let e = stream.next().await.expect("event");
            let done = last(&e);
            seen.push(e);
            if done {
                return;
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(30), read)
        .await
        .expect("the awaited event in time");
    seen
}

fn robot_kind(e: &RobotEventMessage) -> String {
    serde_json::to_value(&e.event).unwrap_or_default()["kind"]
        .as_str()
        .unwrap_or_default()
        .to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_deployment_robot_places_a_stinger_hands_it_over_and_refuses_to_lift_it_braced() {
    let port = free_port();
    let agent = start_agent(&remote_stinger(port)).await.unwrap();
    let d_port = free_port();
    // The sample mine with a drift 5 m wide at 68 m (site `wide`), which no brace spans.
    let mine = std::env::temp_dir().join(format!("stinger-wide-mine-{}.toml", std::process::id()));
    let sample = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fleet/mines/koutzi-sample.toml"
    );
    let mut text = std::fs::read_to_string(sample).unwrap();
    text.push_str(
        "\n[[sections]]\nstation_m = 68.0\nname = \"wide\"\n\
         points_m = [[-2.5, 0.0], [2.5, 0.0], [2.5, 2.5], [-2.5, 2.5]]\n\
         [[sites]]\nid = \"wide\"\nstation_m = 68.0\n",
    );
    std::fs::write(&mine, text).unwrap();
    let mine_arg = mine.display().to_string();
    let mut deployer = SpawnedAgent::spawn(
        DEPLOYER,
        &fleet_robot_args(
            "d1",
            d_port,
            &[port],
            TIME_SCALE,
            &["--max-speed-mps", "2", "--mine", &mine_arg],
        ),
    )
    .unwrap();
    let fleet: Fleet = fleet(&[port, d_port]).await.unwrap();
    let stinger = fleet.wait_for_robot("s1", WAIT).await.unwrap();
    let d = fleet.deployer("d1").unwrap();
    d.wait_present(&fleet, WAIT).await.unwrap();
    let mut d_events = d.events::<RobotEventMessage>().await.unwrap();
    let mut s_events = stinger.events().await.unwrap();

    // Grip it at the depot, lift it, carry it to site x061 and place it with the plan.
    let g = d
        .goal("grip", &serde_json::json!({"stinger": "s1"}))
        .await
        .unwrap();
    assert!(matches!(
        deployer_goal(&d, g).await,
        RobotOutcome::Succeeded { .. }
    ));
    let g = d.goal("lift", &NoArgs {}).await.unwrap();
    assert!(matches!(
        deployer_goal(&d, g).await,
        RobotOutcome::Succeeded { .. }
    ));
    let g = d
        .goal("place", &serde_json::json!({"site": "x061"}))
        .await
        .unwrap();
    let RobotOutcome::Succeeded { plan: Some(plan) } = deployer_goal(&d, g).await else {
        panic!("x061 is braced by the planner");
    };
    assert_eq!((plan.site.as_str(), plan.station_m), ("x061", 61.0));
    let s = stinger.status().await.unwrap();
    let h = s.holder.expect("the deployer reported its grip");
    assert_eq!((h.holder_id.as_str(), h.load_fraction), ("d1", 1.0));
    assert_eq!(s.station_m, Some(61.0));
    let ds: DeployerStatus = d.status().await.unwrap();
    assert_eq!((ds.state.as_str(), ds.station_m), ("holding", 61.0));
    assert_eq!(ds.plan.as_ref(), Some(&plan));

    // Brace with the plan: the hand-over runs between the Stinger and the deployer.
    let brace = BraceArgs {
        side_angle_target_rad: Some(plan.side_angles_rad),
        thrust_capacity_n: Some(plan.thrust_capacity_n),
    };
    let g = stinger.brace(brace).await.unwrap();
    let r = stinger.wait_goal(g, WAIT).await.unwrap();
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    assert_eq!(stinger.status().await.unwrap().phase, Phase::Braced);
    // The deployer saw brace_verified and let go; wait for it to say so.
    let ds: DeployerStatus = d
        .wait_status("let go", WAIT, |s: &DeployerStatus| s.holding.is_none())
        .await
        .unwrap();
    assert_eq!(ds.state, "idle");
    let seen = events_until(&mut d_events, |e| robot_kind(e) == "let_go").await;
    assert!(matches!(seen[0].event, RobotEvent::Started { .. }) && seen[0].seq == 0);
    assert!(
        seen.windows(2).all(|w| w[1].seq == w[0].seq + 1),
        "numbered without gaps"
    );
    let eased: Vec<f64> = seen
        .iter()
        .filter_map(|e| match e.event {
            RobotEvent::Eased { load_fraction, .. } => Some(load_fraction),
            _ => None,
        })
        .collect();
    assert_eq!(eased, vec![0.75, 0.5, 0.25, 0.0]);
    let at = |what: &str| {
        seen.iter()
            .position(|e| robot_kind(e) == what)
            .unwrap_or_else(|| panic!("no {what}"))
    };
    assert!(at("gripped") < at("lifted") && at("lifted") < at("placed"));
    assert!(at("placed") < at("eased") && at("eased") < at("let_go"));
    // On the Stinger's side: every step asked, then verified.
    let stinger_seen: Vec<String> = events_until(&mut s_events, |e| kind(e) == "brace_verified")
        .await
        .iter()
        .map(kind)
        .collect();
    let asked = stinger_seen
        .iter()
        .filter(|k| *k == "holder_requested")
        .count();
    assert_eq!(asked, 4, "{stinger_seen:?}");

    // Grip it again braced: lifting is refused while it is braced, and nothing changes.
    let g = d
        .goal("grip", &serde_json::json!({"stinger": "s1"}))
        .await
        .unwrap();
    assert!(matches!(
        deployer_goal(&d, g).await,
        RobotOutcome::Succeeded { .. }
    ));
    let before: DeployerStatus = d.status().await.unwrap();
    let (code, reason) = refused(d.command("lift", &NoArgs {}).await);
    assert_eq!(code, RejectCode::StingerLoaded, "{reason}");
    assert!(reason.contains("braced"), "{reason}");
    let after: DeployerStatus = d.status().await.unwrap();
    assert_eq!(
        (after.state, after.goal, after.holding),
        (before.state, before.goal, before.holding)
    );

    // Released while held, stowed: now it lifts; a site the planner refuses (the wide drift)
    // fails with the planner's reason and the Stinger stays on board.
    let g = stinger.release().await.unwrap();
    let r = stinger.wait_goal(g, WAIT).await.unwrap();
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    let g = d.goal("lift", &NoArgs {}).await.unwrap();
    assert!(matches!(
        deployer_goal(&d, g).await,
        RobotOutcome::Succeeded { .. }
    ));
    let g = d
        .goal("place", &serde_json::json!({"site": "wide"}))
        .await
        .unwrap();
    match deployer_goal(&d, g).await {
        RobotOutcome::Failed {
            reason,
            plan_refused: Some(why),
        } => {
            assert!(reason.contains(&why.to_string()), "{reason}");
            assert!(reason.contains("wide"), "{reason}");
        }
        other => panic!("a refused site: {other:?}"),
    }
    let ds: DeployerStatus = d.status().await.unwrap();
    assert!(ds.holding.is_some_and(|h| h.lifted && h.stinger == "s1"));
    assert_eq!(ds.station_m, 68.0);
    let _ = std::fs::remove_file(&mine);
    assert_eq!(stinger.status().await.unwrap().phase, Phase::Stowed);

    // A clean stop: `stopping` is its last event.
    let status = deployer.terminate(Duration::from_secs(10)).unwrap();
    assert!(status.is_some_and(|s| s.success()), "{status:?}");
    let wait_stop = async {
        loop {
            let e = d_events.next().await.unwrap();
            if matches!(e.event, RobotEvent::Stopping { .. }) {
                return e;
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(10), wait_stop)
        .await
        .expect("a stopping event");
    agent.shutdown("test over").await.unwrap();
}

/// A Stinger scenario with a small battery: 500 J at its 5 W idle draw is below the 20 %
/// threshold after 80 s of mission time.
fn low_battery_scenario(dir: &std::path::Path) -> String {
    let file = dir.join("low-battery.toml");
    std::fs::write(
        &file,
        "name = \"low-battery\"\n[tunnel]\nshape = \"koutzi\"\nsection = \"koutzi-x+061.0\"\n\
         [placement]\nmode = \"plan\"\n[power]\nbattery_energy_j = 500.0\n",
    )
    .unwrap();
    file.to_string_lossy().into_owned()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_support_robot_serves_a_low_battery_need_and_the_need_is_met() {
    let dir = std::env::temp_dir().join(format!("stinger-fleet-robots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let port = free_port();
    let config = AgentConfig {
        scenario: Some(low_battery_scenario(&dir)),
        time_scale: TIME_SCALE,
        ..agent_config("s1", port, &[])
    };
    let agent = start_agent(&config).await.unwrap();
    let r_port = free_port();
    let _support = SpawnedAgent::spawn(
        SUPPORT,
        &fleet_robot_args("r1", r_port, &[port], TIME_SCALE, &[]),
    )
    .unwrap();
    let fleet = fleet(&[port, r_port]).await.unwrap();
    let stinger = fleet.wait_for_robot("s1", WAIT).await.unwrap();
    let mut s_events = stinger.events().await.unwrap();
    let r = fleet.support("r1").unwrap();
    r.wait_present(&fleet, WAIT).await.unwrap();
    let mut r_events = r.events::<RobotEventMessage>().await.unwrap();

    // The Stinger raises the need; the support robot serves it; the Stinger says it is met.
    let mut kinds = Vec::new();
    let met = async {
        loop {
            let e = s_events.next().await.unwrap();
            let k = kind(&e);
            kinds.push(k.clone());
            if k == "need_met" {
                return e;
            }
        }
    };
    let met = tokio::time::timeout(Duration::from_secs(90), met)
        .await
        .expect("the need is met in time");
    assert!(matches!(
        met.event,
        EventBody::Controller(EventKind::NeedMet { .. })
    ));
    let raised = kinds
        .iter()
        .position(|k| k == "need_raised")
        .expect("raised");
    let resupplied = kinds
        .iter()
        .position(|k| k == "resupplied")
        .expect("announced");
    assert!(raised < resupplied, "{kinds:?}");
    let st: SupportStatus = r
        .wait_status("served", WAIT, |s: &SupportStatus| s.served >= 1)
        .await
        .unwrap();
    assert_eq!(
        u64::from(st.stock.battery),
        4 - st.served,
        "a battery a serve"
    );
    let seen = events_until(&mut r_events, |e| robot_kind(e) == "goal_finished").await;
    let order: Vec<String> = seen
        .iter()
        .map(robot_kind)
        .filter(|k| {
            [
                "need_received",
                "goal_accepted",
                "resupplied",
                "goal_finished",
            ]
            .contains(&k.as_str())
        })
        .collect();
    assert_eq!(
        &order[..4],
        &[
            "need_received",
            "goal_accepted",
            "resupplied",
            "goal_finished"
        ],
        "{order:?}"
    );
    let battery = stinger
        .status()
        .await
        .unwrap()
        .consumables
        .unwrap()
        .battery_energy_j;
    assert!(battery > 0.5 * 500.0, "refilled: {battery} J");
    agent.shutdown("test over").await.unwrap();
    std::fs::remove_dir_all(&dir).ok();
}

/// (key, payload, encoding, expected code, text the reason must contain).
type Case<'a> = (&'a str, Vec<u8>, Option<&'a str>, &'a str, &'a str);

fn code_of(r: &[RawReply]) -> (bool, String, String) {
    assert_eq!(r.len(), 1, "{r:?}");
    (
        r[0].ok,
        r[0].body["code"].as_str().unwrap_or_default().to_string(),
        r[0].body["reason"].as_str().unwrap_or_default().to_string(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_commands_to_both_robots_get_their_refusal_codes_and_change_nothing() {
    // In-process this time, each listening on its own port; no Stinger at all: the robots'
    // own checks answer.
    let (port, port2) = (free_port(), free_port());
    let flags = |bin: &str, id: &str, port: u16| {
        let listen = stinger_tests::loopback(port);
        let scale = TIME_SCALE.to_string();
        [
            bin,
            "--id",
            id,
            "--listen",
            &listen,
            "--no-scouting",
            "--time-scale",
            &scale,
        ]
        .map(String::from)
        .to_vec()
    };
    let dp = DeployerArgs::try_parse_from(flags("deployment-robot", "d1", port)).unwrap();
    let deployer = serve_deployer(&dp).await.unwrap();
    let sp = SupportArgs::try_parse_from(flags("support-robot", "r1", port2)).unwrap();
    let support = serve_support(&sp).await.unwrap();
    let fleet = fleet(&[port, port2]).await.unwrap();
    let d = fleet.deployer("d1").unwrap();
    let r = fleet.support("r1").unwrap();
    d.wait_present(&fleet, WAIT).await.unwrap();
    r.wait_present(&fleet, WAIT).await.unwrap();
    let session = fleet.session();
    let d_before: DeployerStatus = d.status().await.unwrap();
    let r_before: SupportStatus = r.status().await.unwrap();
    let json = Some("application/json");
    let big = format!(
        r#"{{"station_m": 1, "pad": "{}"}}"#,
        "x".repeat(MAX_REQUEST_PAYLOAD_BYTES)
    );
    let cases: Vec<Case> = vec![
        (
            "fleet/deployer/d1/cmd/goto",
            b"{not json".to_vec(),
            json,
            "malformed_payload",
            "json",
        ),
        (
            "fleet/deployer/d1/cmd/goto",
            b"[3.0]".to_vec(),
            json,
            "malformed_payload",
            "named fields",
        ),
        (
            "fleet/deployer/d1/cmd/goto",
            br#"{"station_m": 1, "speed": 2}"#.to_vec(),
            json,
            "unknown_field",
            "speed",
        ),
        (
            "fleet/deployer/d1/cmd/goto",
            br#"{}"#.to_vec(),
            json,
            "malformed_payload",
            "station_m",
        ),
        (
            "fleet/deployer/d1/cmd/goto",
            br#"{"station_m": 500}"#.to_vec(),
            json,
            "out_of_range",
            "station_m = 500",
        ),
        (
            "fleet/deployer/d1/cmd/goto",
            big.into_bytes(),
            json,
            "payload_too_large",
            "65536",
        ),
        (
            "fleet/deployer/d1/cmd/place",
            br#"{"site": "x061"}"#.to_vec(),
            json,
            "wrong_phase",
            "idle",
        ),
        (
            "fleet/deployer/d1/cmd/place",
            br#"{"site": "mars"}"#.to_vec(),
            json,
            "out_of_range",
            "x061",
        ),
        (
            "fleet/deployer/d1/cmd/lift",
            br#"{}"#.to_vec(),
            json,
            "wrong_phase",
            "arm is empty",
        ),
        (
            "fleet/deployer/d1/cmd/grip",
            br#"{"stinger": "s9"}"#.to_vec(),
            json,
            "unavailable",
            "s9",
        ),
        (
            "fleet/deployer/d1/cmd/reset",
            br#"{}"#.to_vec(),
            json,
            "wrong_phase",
            "e_stop",
        ),
        (
            "fleet/deployer/d1/cmd/cancel",
            br#"{"goal_id": 7}"#.to_vec(),
            json,
            "unknown_goal",
            "goal-7",
        ),
        (
            "fleet/deployer/d1/cmd/dance",
            br#"{}"#.to_vec(),
            json,
            "unknown_verb",
            "goto",
        ),
        (
            "fleet/deployer/d1/cmd/*",
            br#"{}"#.to_vec(),
            json,
            "wildcard_key",
            "wildcard",
        ),
        (
            "fleet/support/r1/cmd/serve",
            br#"{"stinger": "s1", "supplies": []}"#.to_vec(),
            json,
            "out_of_range",
            "supplies",
        ),
        (
            "fleet/support/r1/cmd/serve",
            br#"{"stinger": "s1", "supplies": ["gold"]}"#.to_vec(),
            json,
            "malformed_payload",
            "gold",
        ),
        (
            "fleet/support/r1/cmd/serve",
            br#"{"stinger": "s1", "supplies": ["bit"], "x": 1}"#.to_vec(),
            json,
            "unknown_field",
            "x",
        ),
        (
            "fleet/support/r1/cmd/reset",
            br#"{}"#.to_vec(),
            json,
            "wrong_phase",
            "e_stop",
        ),
        (
            "fleet/support/r1/cmd/cancel",
            br#"{"goal_id": 3}"#.to_vec(),
            json,
            "unknown_goal",
            "goal-3",
        ),
        (
            "fleet/support/r1/cmd/goto",
            br#"{}"#.to_vec(),
            json,
            "unknown_verb",
            "serve",
        ),
        (
            "fleet/support/**",
            br#"{}"#.to_vec(),
            json,
            "wildcard_key",
            "wildcard",
        ),
    ];
    for (key, payload, encoding, code, text) in cases {
        let replies = raw_get(session, key, Some((payload, encoding)))
            .await
            .unwrap();
        // A wildcard reaches the status and events queryables too: only the command's refusal
        // is checked.
        let replies: Vec<RawReply> = replies.into_iter().filter(|x| !x.ok).collect();
        let (ok, got, reason) = code_of(&replies);
        assert!(!ok);
        assert_eq!(got, code, "{key}: {reason}");
        assert!(reason.contains(text), "{key}: {reason}");
    }
    let d_after: DeployerStatus = d.status().await.unwrap();
    let r_after: SupportStatus = r.status().await.unwrap();
    assert_eq!(
        (d_after.state.as_str(), &d_after.goal),
        (d_before.state.as_str(), &d_before.goal)
    );
    assert_eq!(d_after.station_m, d_before.station_m);
    assert_eq!(
        (r_after.state.as_str(), &r_after.goal),
        (r_before.state.as_str(), &r_before.goal)
    );
    // No goal was accepted by any of them.
    let events: Vec<RobotEventMessage> = d.recent_events().await.unwrap();
    assert!(events
        .iter()
        .all(|e| !matches!(e.event, RobotEvent::GoalAccepted { .. })));

    // `estop` is never refused for its payload, and a bad format gets the reply in JSON.
    let replies = raw_get(
        session,
        "fleet/deployer/d1/cmd/estop?format=xml",
        Some((b"junk".to_vec(), None)),
    )
    .await
    .unwrap();
    assert!(replies.len() == 1 && replies[0].ok, "{replies:?}");
    assert_eq!(replies[0].body["result"], "accepted");
    assert!(replies[0].encoding.starts_with("application/json"));
    let s: DeployerStatus = d.status().await.unwrap();
    assert_eq!(s.state, "e_stop");
    let (code, _) = refused(
        d.command("goto", &serde_json::json!({"station_m": 3.0}))
            .await,
    );
    assert_eq!(code, RejectCode::WrongPhase);
    d.command("reset", &NoArgs {}).await.unwrap();
    // Status in JSON on request.
    let replies = raw_get(session, "fleet/support/r1/status?format=json", None)
        .await
        .unwrap();
    assert!(replies[0].encoding.starts_with("application/json"));
    assert_eq!(replies[0].body["robot_id"], "r1");
    deployer.shutdown("test over").await.unwrap();
    support.shutdown("test over").await.unwrap();
}
