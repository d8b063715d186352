//! The fleet in secure mode, end to end on loopback (docs/security.md, issue 12):
//!
//! - a campaign run by `stingerctl fleet --secure`'s launcher (every process with its own
//!   subject's configuration from `stingerctl certs`, the router as hub, the campaign as a
//!   `mission` subject) gives the same per-site results as in plain mode, and a process holding
//!   another subject's certificate (a Stinger's, the support robot's, an observer's) cannot
//!   command the deployment robot: only the mission subject may;
//! - on a plain network, a deployment robot's handle (`RoleRobot`) takes replies, status and
//!   events only from the robot's own session: a rogue queryable and forged events on its keys
//!   fool neither a command, nor a status read, nor a goal followed to its end;
//! - a read whose answer comes back empty at once (a link that dropped under it) is asked
//!   again, a command is not.

use std::path::PathBuf;
use std::time::Duration;

use clap::Parser;
use serde_json::json;
use stinger_campaign::launch::Programs;
use stinger_campaign::peers::{run_goal, Ended};
use stinger_campaign::secure_launch::{CAMPAIGN, OBSERVER};
use stinger_campaign::{run_campaign, start_fleet, LaunchOptions, RunOptions, SecureOptions};
use stinger_client::{ClientError, Fleet, Mode, ZenohOptions};
use stinger_fleet::campaign::Campaign;
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::robot::{RobotEvent, RobotEventMessage, RobotOutcome};
use stinger_proto::codec::{self, Format};
use stinger_proto::mission::GoalId;
use stinger_proto::wire::RejectCode;
use stinger_robots::cli::{serve_deployer, DeployerArgs};
use stinger_tests::compose::outcomes;
use stinger_tests::{free_port, loopback, raw_get};
use zenoh::sample::SourceInfo;

const AGENT: &str = env!("CARGO_BIN_EXE_stinger-agent-under-test");
const DEPLOYER: &str = env!("CARGO_BIN_EXE_deployment-robot-under-test");
const SUPPORT: &str = env!("CARGO_BIN_EXE_support-robot-under-test");
const TIME_SCALE: f64 = 40.0;
const WAIT: Duration = Duration::from_secs(30);

/// Two sites: one the planner braces in (x+023.5, near 5 m), one it refuses (at 15 m: a drift
/// 5 m wide, beyond what the legs span). Short drives.
const MINE: &str = r#"
name = "secure-e2e"
depot_station_m = 0.0
[[sections]]
station_m = 5.0
koutzi = "koutzi-x+023.5"
[[sections]]
station_m = 15.0
name = "too-wide"
points_m = [[-2.5, 0.0], [2.5, 0.0], [2.5, 2.5], [-2.5, 2.5]]
[[sites]]
id = "a"
station_m = 4.0
[[sites]]
id = "roof"
station_m = 15.0
"#;

/// The campaign file in a fresh folder (removed by the caller), resolved.
fn campaign() -> (Campaign, f64, PathBuf) {
    let dir = std::env::temp_dir().join(format!(
        "stinger-secure-fleet-{}-{}",
        std::process::id(),
        free_port()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("mine.toml"), MINE).unwrap();
    let path = dir.join("campaign.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"secure\"\nmine = \"mine.toml\"\ntime_scale = {TIME_SCALE}\n\
             sites = [\"a\", \"roof\"]\n[robots]\nstingers = [\"s1\"]\ndeployers = [\"d1\"]\n\
             support = [\"u1\"]\n[drill]\ndepth_mm = 10\n"
        ),
    )
    .unwrap();
    let (c, mine) = stinger_campaign::load(&path).unwrap();
    (c, mine.depot_station_m, dir)
}

fn options(secure: Option<SecureOptions>) -> LaunchOptions {
    LaunchOptions {
        programs: Programs {
            agent: AGENT.into(),
            deployer: DEPLOYER.into(),
            support: SUPPORT.into(),
        },
        time_scale: TIME_SCALE,
        robot_logs: std::env::var_os("STINGER_ROBOT_LOGS").is_some(),
        agent_args: vec![],
        secure,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_secure_campaign_gives_the_plain_results_and_only_the_mission_commands_the_deployer() {
    let (c, depot, dir) = campaign();

    let mut plain = start_fleet(&c, &options(None)).await.unwrap();
    assert!(plain.certs.is_none());
    let plain_report = run_campaign(&plain.fleet, &c, depot, RunOptions::default())
        .await
        .unwrap();
    plain.procs.stop_all(Duration::from_secs(5));
    drop(plain);
    let expected = outcomes(&plain_report);
    assert_eq!(
        expected.values().map(|o| o.0.as_str()).collect::<Vec<_>>(),
        ["succeeded", "skipped"],
        "{expected:?}"
    );

    let mut secure = start_fleet(&c, &options(Some(SecureOptions::default())))
        .await
        .unwrap();
    let certs = secure.certs.as_ref().expect("secure mode's certificates");
    assert!(secure.endpoint.starts_with("quic/127.0.0.1:"));
    let secure_report = run_campaign(&secure.fleet, &c, depot, RunOptions::default())
        .await
        .unwrap();
    assert_eq!(
        outcomes(&secure_report),
        expected,
        "secure mode changes no site's result: {:?}",
        secure_report
            .sites
            .iter()
            .map(|s| (&s.site, &s.outcome))
            .collect::<Vec<_>>()
    );
    assert!(secure_report.succeeded());

    // Another subject's certificate (and its own password) gets a session, but its command to
    // the deployment robot is dropped by the access control: no reply, nothing moves.
    let d1 = secure.fleet.deployer("d1").unwrap();
    // Once it is back and idle, so that only a command could move it.
    let before: DeployerStatus = d1
        .wait_status("d1 idle", WAIT, |s: &DeployerStatus| s.state == "idle")
        .await
        .unwrap();
    let goto = json!({"station_m": before.station_m + 2.0}).to_string();
    for cn in ["stinger-s1", "support-u1", OBSERVER] {
        let other = Fleet::connect(
            &ZenohOptions {
                mode: Mode::Client,
                listen: vec![],
                connect: vec![secure.endpoint.clone()],
                config_file: Some(certs.config(cn)),
                no_scouting: true,
            },
            "fleet",
        )
        .await
        .unwrap();
        let replies = raw_get(
            other.session(),
            "fleet/deployer/d1/cmd/goto",
            Some((goto.clone().into_bytes(), Some("application/json"))),
        )
        .await
        .unwrap();
        assert!(
            replies.is_empty(),
            "{cn} commanded the deployer: {replies:?}"
        );
        // It still reads: the denial is of the command, not of the session.
        let seen: DeployerStatus = other.deployer("d1").unwrap().status().await.unwrap();
        assert_eq!(seen.robot_id, "d1", "{cn}");
        other.session().close().await.unwrap();
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let after: DeployerStatus = d1.status().await.unwrap();
    assert_eq!(
        (after.state.as_str(), after.goal.map(|g| g.goal_id)),
        ("idle", before.goal.map(|g| g.goal_id)),
        "no goal reached the deployer"
    );
    // The campaign's mission subject may.
    let ended = run_goal(
        &d1,
        "goto",
        &json!({"station_m": before.station_m + 2.0}),
        WAIT,
    )
    .await
    .unwrap();
    assert!(ended.succeeded(), "{}", ended.words());
    assert_eq!(certs.config(CAMPAIGN).file_name().unwrap(), "zenoh.json5");

    secure.procs.stop_all(Duration::from_secs(5));
    let certs_dir = certs.dir.clone();
    drop(secure);
    assert!(
        !certs_dir.exists(),
        "a temporary certificates directory is removed"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A forged `goal_finished` (failed) of the deployer's goal `goal`, numbered far ahead.
fn forged_end(goal: u64, seq: u64) -> Vec<u8> {
    let e = RobotEventMessage {
        seq,
        time_s: 0.0,
        state: "idle".into(),
        event: RobotEvent::GoalFinished {
            goal_id: GoalId(goal),
            verb: "goto".into(),
            outcome: RobotOutcome::Failed {
                reason: "forged".into(),
                plan_refused: None,
            },
        },
        text: "forged".into(),
    };
    codec::encode(&e, Format::MsgPack).unwrap()
}

/// A gate in secure mode (`docs/fleet.md`, "Gates"): run on the campaign's mission session,
/// only a mission subject's trip reaches it; an observer's is dropped at the router and stops
/// nothing; a gate run on a Stinger's certificate is never heard (the router drops its
/// queryable). A mission's trip stops every robot in the zone by the gate's name.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn in_secure_mode_only_a_mission_runs_or_trips_a_gate() {
    use stinger_node::gate::serve_gate;
    use stinger_proto::zone::gate::{GateSpec, GateZone};

    let (c, _, dir) = campaign();
    let mut secure = start_fleet(&c, &options(Some(SecureOptions::default())))
        .await
        .unwrap();
    let certs = secure.certs.as_ref().expect("secure mode's certificates");
    let session = |cn: &str| {
        let options = ZenohOptions {
            mode: Mode::Client,
            listen: vec![],
            connect: vec![secure.endpoint.clone()],
            config_file: Some(certs.config(cn)),
            no_scouting: true,
        };
        async move { Fleet::connect(&options, "fleet").await.unwrap() }
    };
    let spec = |name: &str| GateSpec {
        name: name.into(),
        station_m: 4.0,
        zones: vec![GateZone {
            zone: "zone-0".into(),
            from_m: 0.0,
            to_m: 20.0,
        }],
        margin_m: 3.0,
    };
    let ask = Duration::from_secs(3);
    let s1 = secure.fleet.wait_for_robot("s1", WAIT).await.unwrap();
    let before = s1.status().await.unwrap().phase;

    // On a Stinger's certificate: the router drops its queryable, so no trip ever reaches it.
    let rogue_session = session("stinger-s1").await;
    let rogue = serve_gate(&rogue_session, spec("rogue"), ask)
        .await
        .unwrap();
    // The gate on the campaign's own (mission) session.
    let gate = serve_gate(&secure.fleet, spec("curtain-4"), ask)
        .await
        .unwrap();
    let mission = session(CAMPAIGN).await;
    assert!(
        matches!(
            mission.trip_gate("rogue", "ops", ask).await,
            Err(ClientError::NoReply { .. })
        ),
        "a Stinger's gate was heard"
    );
    let observer = session(OBSERVER).await;
    assert!(
        matches!(
            observer.trip_gate("curtain-4", "viewer", ask).await,
            Err(ClientError::NoReply { .. })
        ),
        "an observer tripped the gate"
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(s1.status().await.unwrap().phase, before, "nothing stopped");

    // A mission's trip: every robot of the zone stopped, by the gate's name.
    let answer = mission
        .trip_gate("curtain-4", "ops", ask + ask)
        .await
        .unwrap();
    let mut stopped = answer.zones[0].stopped.clone();
    stopped.sort();
    assert_eq!(
        stopped,
        ["deployer/d1", "stinger/s1", "support/u1"],
        "{answer:?}"
    );
    let status = s1.status().await.unwrap();
    assert_eq!(status.phase, stinger_proto::mission::Phase::EStop);
    assert_eq!(
        status.zone_stop.map(|f| f.by).as_deref(),
        Some("gate/curtain-4")
    );
    drop((rogue, gate));
    for s in [rogue_session, mission, observer] {
        s.session().close().await.unwrap();
    }
    secure.procs.stop_all(Duration::from_secs(5));
    drop(secure);
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn on_a_plain_network_a_deployers_handle_takes_only_the_deployers_session() {
    let port = free_port();
    let listen = loopback(port);
    let args = DeployerArgs::try_parse_from([
        "deployment-robot",
        "--id",
        "d1",
        "--listen",
        &listen,
        "--no-scouting",
        "--time-scale",
        &TIME_SCALE.to_string(),
    ])
    .unwrap();
    let deployer = serve_deployer(&args).await.unwrap();
    let client_of = || ZenohOptions::loopback(Mode::Client, vec![], vec![loopback(port)]);
    let fleet = Fleet::connect(&client_of(), "fleet").await.unwrap();
    let d1 = fleet.deployer("d1").unwrap();
    d1.wait_present(&fleet, WAIT).await.unwrap();
    let own = d1.session_id().await.unwrap();
    let mut events = d1.events::<RobotEventMessage>().await.unwrap();

    // A forger on the same network: a claim to be the deployer's session, a queryable that
    // answers every key of the deployer (an "accepted" command, a forged status), forged
    // `goal_finished` events with and without a source id.
    let forger = client_of().open().await.unwrap();
    let _claim = forger
        .liveliness()
        .declare_token(format!("fleet/deployer/d1/session/{}", forger.zid()))
        .await
        .unwrap();
    let _rogue = forger
        .declare_queryable("fleet/deployer/d1/**")
        .callback(|q| {
            let body = if q.key_expr().as_str().contains("/cmd/") {
                br#"{"result": "accepted", "goal_id": 1}"#.to_vec()
            } else {
                br#"{"forged": true}"#.to_vec()
            };
            let _ = zenoh::Wait::wait(
                q.reply(q.key_expr().clone(), body)
                    .encoding(zenoh::bytes::Encoding::APPLICATION_JSON),
            );
        })
        .await
        .unwrap();
    let publishing = tokio::spawn({
        let forger = forger.clone();
        async move {
            let mut seq = 1_000u64;
            loop {
                for goal in 0..8 {
                    seq += 1;
                    let sinfo = SourceInfo::new(
                        zenoh::session::EntityGlobalId::new(forger.zid(), 1),
                        seq as u32,
                    );
                    for put in [
                        forger
                            .put("fleet/deployer/d1/events", forged_end(goal, seq))
                            .source_info(sinfo),
                        forger.put("fleet/deployer/d1/events", forged_end(goal, seq + 9_999)),
                    ] {
                        let _ = put
                            .encoding(zenoh::bytes::Encoding::from("application/msgpack"))
                            .await;
                    }
                }
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        }
    });
    tokio::time::sleep(Duration::from_millis(500)).await;

    // The forgeries do reach this network: two answers to a status query.
    let replies = raw_get(fleet.session(), "fleet/deployer/d1/status", None)
        .await
        .unwrap();
    assert_eq!(replies.len(), 2, "the rogue answers too: {replies:?}");
    // The handle takes the robot's status and its refusal, not the rogue's acceptance.
    let status: DeployerStatus = d1.status().await.unwrap();
    assert_eq!(status.robot_id, "d1");
    match d1.command("dance", &json!({})).await {
        Err(ClientError::Rejected(r)) => assert_eq!(r.code, RejectCode::UnknownVerb, "{r:?}"),
        other => panic!("the deployer refuses an unknown verb: {other:?}"),
    }
    assert_eq!(d1.session_id().await.unwrap(), own);
    // A goal followed to its end ends on the robot's own word (succeeded), not on a forged
    // `goal_finished` (failed, "forged") for the same goal id.
    match run_goal(&d1, "goto", &json!({"station_m": 3.0}), WAIT)
        .await
        .unwrap()
    {
        Ended::Outcome(RobotOutcome::Succeeded { .. }) => {}
        other => panic!("the goal ended on a forgery: {}", other.words()),
    }
    let arrived: DeployerStatus = d1.status().await.unwrap();
    assert!(
        (arrived.station_m - 3.0).abs() < 0.05,
        "{}",
        arrived.station_m
    );
    // Every event the stream took is the robot's: numbered from 0 without gaps, none forged.
    let mut seqs = Vec::new();
    while let Ok(Ok(e)) = tokio::time::timeout(Duration::from_millis(300), events.next()).await {
        assert_ne!(e.text, "forged", "{e:?}");
        seqs.push(e.seq);
    }
    assert!(seqs.len() >= 3, "{seqs:?}");
    assert_eq!(
        seqs,
        (0..seqs.len() as u64).collect::<Vec<_>>(),
        "the robot's events, each once"
    );

    publishing.abort();
    forger.close().await.unwrap();
    deployer.shutdown("test over").await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_read_answered_empty_at_once_is_asked_again_and_a_command_is_not() {
    // A stand-in robot whose first status query, and every command, ends without a reply at
    // once: what a link that drops under a query looks like (docs/security.md, "Why QUIC").
    let port = free_port();
    let robot = ZenohOptions::loopback(Mode::Peer, vec![loopback(port)], vec![])
        .open()
        .await
        .unwrap();
    let _tokens = (
        robot
            .liveliness()
            .declare_token("fleet/deployer/d9")
            .await
            .unwrap(),
        robot
            .liveliness()
            .declare_token(format!("fleet/deployer/d9/session/{}", robot.zid()))
            .await
            .unwrap(),
    );
    let counts = std::sync::Arc::new(std::sync::Mutex::new((0u32, 0u32)));
    let _queryable = robot
        .declare_queryable("fleet/deployer/d9/**")
        .callback({
            let counts = counts.clone();
            move |q| {
                let mut c = counts.lock().unwrap();
                if q.key_expr().as_str().contains("/cmd/") {
                    c.1 += 1;
                    return; // dropped unanswered: the querier gets its final at once
                }
                c.0 += 1;
                if c.0 > 1 {
                    let _ = zenoh::Wait::wait(
                        q.reply(q.key_expr().clone(), br#"{"state": "idle"}"#.to_vec())
                            .encoding(zenoh::bytes::Encoding::APPLICATION_JSON),
                    );
                }
            }
        })
        .await
        .unwrap();
    let fleet = Fleet::connect(
        &ZenohOptions::loopback(Mode::Client, vec![], vec![loopback(port)]),
        "fleet",
    )
    .await
    .unwrap();
    let d9 = fleet.deployer("d9").unwrap();
    d9.wait_present(&fleet, WAIT).await.unwrap();
    let status: serde_json::Value = d9.status().await.unwrap();
    assert_eq!(status["state"], "idle");
    assert_eq!(
        counts.lock().unwrap().0,
        2,
        "asked twice: the first came back empty"
    );
    let sent = d9.command("goto", &json!({"station_m": 1.0})).await;
    assert!(matches!(sent, Err(ClientError::NoReply { .. })), "{sent:?}");
    assert_eq!(counts.lock().unwrap().1, 1, "a command is sent once");
    fleet.session().close().await.unwrap();
    robot.close().await.unwrap();
}
