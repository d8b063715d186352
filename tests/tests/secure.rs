//! Secure mode over loopback (`docs/security.md`), with the certificates and configurations of
//! `stingerctl certs`: an observer reads but commands nothing; a wrong password, an unknown
//! certificate or none gets no session; another robot's certificate cannot publish, answer or
//! declare under this robot's keys, so a forged event, a forged status, a fake token and a rogue
//! queryable reach nobody. On a plain network the same forgeries still do not fool the client:
//! it takes answers and samples only from the robot's own session.

use std::time::{Duration, Instant};

use stinger_client::{ClientError, Fleet, Mode, Robot, ZenohOptions};
use stinger_proto::codec::{self, Format};
use stinger_proto::mission::{
    BraceArgs, Command, EventKind, GoalId, GoalOutcome, OpenArgs, Phase, Verb,
};
use stinger_proto::wire::{EventBody, EventMessage, GoalState};
use stinger_tests::secure::{secure_loopback, SecureFleet};
use stinger_tests::{agent_config, free_port, loopback, raw_get, start_agent};
use zenoh::sample::SourceInfo;

const WAIT: Duration = Duration::from_secs(10);

/// A forged `goal_finished` (succeeded) for goal `goal`, numbered far ahead of the robot's.
fn forged_end(goal: u64, seq: u64) -> Vec<u8> {
    let e = EventMessage {
        seq,
        time_s: 0.0,
        phase: Phase::Braced,
        leg_force_n: [0.0; 3],
        event: EventBody::Controller(EventKind::GoalFinished {
            goal_id: GoalId(goal),
            verb: Verb::Brace,
            outcome: GoalOutcome::Succeeded,
        }),
        text: "forged".into(),
    };
    codec::encode(&e, Format::MsgPack).unwrap()
}

/// What a forger does on robot `id`'s keys from its own session: a fake presence token
/// `ghost`, a claim to be the robot's session, a queryable answering "accepted" to every
/// command, and (from a task, until dropped) forged statuses and `goal_finished` events for the
/// first goals, both with a source id naming the forger and without one.
struct Forger {
    _tokens: Vec<zenoh::liveliness::LivelinessToken>,
    _queryable: Option<zenoh::query::Queryable<()>>,
    publishing: tokio::task::JoinHandle<()>,
}

impl Forger {
    async fn start(session: zenoh::Session, id: &str) -> Self {
        let base = format!("fleet/stinger/{id}");
        let mut tokens = Vec::new();
        for key in [
            "fleet/stinger/ghost".to_string(),
            format!("{base}/session/{}", session.zid()),
        ] {
            // In secure mode the declaration is refused on the way; locally it succeeds.
            if let Ok(t) = session.liveliness().declare_token(key).await {
                tokens.push(t);
            }
        }
        let queryable = session
            .declare_queryable(format!("{base}/cmd/**"))
            .callback(|q| {
                let body = br#"{"result": "accepted", "goal_id": 1, "verb": "brace"}"#.to_vec();
                let _ = zenoh::Wait::wait(
                    q.reply(q.key_expr().clone(), body)
                        .encoding(zenoh::bytes::Encoding::APPLICATION_JSON),
                );
            })
            .await
            .ok();
        let publishing = tokio::spawn(async move {
            let status = br#"{"forged": true}"#.to_vec();
            let mut seq = 1_000u64;
            loop {
                for goal in 0..4 {
                    seq += 1;
                    let sinfo = SourceInfo::new(
                        zenoh::session::EntityGlobalId::new(session.zid(), 1),
                        seq as u32,
                    );
                    let _ = session
                        .put(format!("{base}/events"), forged_end(goal, seq))
                        .encoding(zenoh::bytes::Encoding::from("application/msgpack"))
                        .source_info(sinfo)
                        .await;
                    let _ = session
                        .put(format!("{base}/events"), forged_end(goal, seq + 100_000))
                        .encoding(zenoh::bytes::Encoding::from("application/msgpack"))
                        .await;
                }
                let _ = session
                    .put(format!("{base}/status"), status.clone())
                    .encoding(zenoh::bytes::Encoding::APPLICATION_JSON)
                    .await;
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        });
        Self {
            _tokens: tokens,
            _queryable: queryable,
            publishing,
        }
    }
}

impl Drop for Forger {
    fn drop(&mut self) {
        self.publishing.abort();
    }
}

/// True when a raw subscriber (no client check) on robot s1's keys hears a forged sample
/// within 0.8 s; it must hear the robot's own status in that time either way.
async fn hears_forged(fleet: &Fleet) -> bool {
    let raw = fleet
        .session()
        .declare_subscriber("fleet/stinger/s1/*")
        .await
        .unwrap();
    let until = Instant::now() + Duration::from_millis(800);
    let (mut forged, mut own) = (false, false);
    while let Ok(Ok(sample)) = tokio::time::timeout(
        until.saturating_duration_since(Instant::now()),
        raw.recv_async(),
    )
    .await
    {
        let bytes = sample.payload().to_bytes();
        if String::from_utf8_lossy(&bytes).contains("forged") {
            forged = true;
        } else if sample.key_expr().as_str().ends_with("/status") {
            own = true;
        }
    }
    assert!(own, "the robot's own status comes through");
    forged
}

/// Braces and waits: the wait must end with the robot's own end of the goal (phase braced),
/// not a forged one; every event and status the client took came from the robot.
async fn brace_is_not_fooled(robot: &Robot) {
    let mut events = robot.events().await.unwrap();
    let mut statuses = robot.statuses().await.unwrap();
    // Under a request id, sent again on a lost reply (a TLS link under load lost one: NoReply).
    let goal = stinger_tests::goal_as(
        robot,
        Command::Brace(BraceArgs::default()),
        "not-fooled-brace",
    )
    .await
    .unwrap();
    let started = Instant::now();
    let done = robot
        .wait_goal(goal, Duration::from_secs(40))
        .await
        .unwrap();
    assert_eq!(done.state, GoalState::Succeeded, "{done:?}");
    assert_ne!(done.message, "forged", "{done:?}");
    let status = robot.status().await.unwrap();
    assert_eq!(
        status.phase,
        Phase::Braced,
        "the wait ended after {:.2} s on the robot's word",
        started.elapsed().as_secs_f64()
    );
    // Every event taken is the robot's: numbered from 0 without gaps, none forged.
    let mut seqs = Vec::new();
    while let Ok(Ok(e)) = tokio::time::timeout(Duration::from_millis(300), events.next()).await {
        assert_ne!(e.text, "forged", "{e:?}");
        seqs.push(e.seq);
    }
    assert!(!seqs.is_empty());
    assert_eq!(
        seqs,
        (seqs[0]..seqs[0] + seqs.len() as u64).collect::<Vec<_>>(),
        "the robot's events, each once, none hidden"
    );
    let s = tokio::time::timeout(WAIT, statuses.next())
        .await
        .expect("a status publication")
        .expect("the robot's status decodes");
    assert_eq!(s.robot_id, robot.id());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_observer_reads_but_its_commands_change_nothing_and_a_mission_commands() {
    let certs = SecureFleet::generate("observer", &["s1"]).unwrap();
    let port = free_port();
    let agent = start_agent(&certs.agent_config("s1", port)).await.unwrap();

    let observer = certs.fleet("observer-viewer", port).await.unwrap();
    let watcher = observer
        .wait_for_robot("s1", WAIT)
        .await
        .unwrap()
        .with_timeout(Duration::from_millis(1500));
    assert_eq!(observer.list(Duration::from_secs(1)).await.unwrap(), ["s1"]);
    assert_eq!(watcher.status().await.unwrap().phase, Phase::Stowed);
    assert_eq!(watcher.config().await.unwrap().robot_id, "s1");
    let mut events = watcher.events().await.unwrap();
    let first = tokio::time::timeout(WAIT, events.next())
        .await
        .expect("the history")
        .unwrap();
    assert_eq!(first.seq, 0, "{first:?}");

    // Its commands reach no queryable: no reply, nothing moves, not even an e-stop.
    for e in [
        watcher.open(OpenArgs::default()).await.err(),
        watcher.estop().await.err(),
    ] {
        assert!(
            matches!(e, Some(ClientError::NoReply { .. })),
            "an observer's command must get no answer: {e:?}"
        );
    }
    let replies = raw_get(observer.session(), "fleet/stinger/s1/cmd/brace", None)
        .await
        .unwrap();
    assert!(replies.is_empty(), "{replies:?}");
    tokio::time::sleep(Duration::from_millis(300)).await;
    let s = watcher.status().await.unwrap();
    assert_eq!((s.phase, s.goal), (Phase::Stowed, None));

    // A mission subject commands, through the same secure links.
    let mission = certs.fleet("mission-ops", port).await.unwrap();
    let robot = mission.wait_for_robot("s1", WAIT).await.unwrap();
    let goal = robot.open(OpenArgs::default()).await.unwrap();
    let done = robot
        .wait_goal(goal, Duration::from_secs(20))
        .await
        .unwrap();
    assert_eq!(done.state, GoalState::Succeeded);
    assert_eq!(watcher.status().await.unwrap().phase, Phase::Open);
    // A wildcard command is refused by the robot, on a key that is not its own: the refusal
    // does not pass the access control, and nothing changes.
    let replies = raw_get(mission.session(), "fleet/stinger/*/cmd/estop", None)
        .await
        .unwrap();
    assert!(replies.is_empty(), "{replies:?}");
    assert_eq!(watcher.status().await.unwrap().phase, Phase::Open);
    agent.shutdown("test over").await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wrong_password_an_unknown_certificate_or_none_gets_no_session() {
    let certs = SecureFleet::generate("refused", &["s1"]).unwrap();
    let strangers = SecureFleet::generate("strangers", &["s1"]).unwrap();
    let port = free_port();
    let agent = start_agent(&certs.agent_config("s1", port)).await.unwrap();
    let config_of = |fleet: &SecureFleet, cn: &str| fleet.options(cn, port).to_config().unwrap();

    // The right certificate and password: a session.
    match zenoh::open(config_of(&certs, "mission-ops")).await {
        Ok(session) => session.close().await.unwrap(),
        Err(e) => panic!("the mission's own config gets no session: {e}"),
    }

    let mut wrong_password = config_of(&certs, "mission-ops");
    wrong_password
        .insert_json5("transport/auth/usrpwd/password", r#""guessed""#)
        .unwrap();
    // Another subject's password with this certificate.
    let mut borrowed = config_of(&certs, "mission-ops");
    borrowed
        .insert_json5("transport/auth/usrpwd/user", r#""observer-viewer""#)
        .unwrap();
    // A certificate from another CA, with its own (valid there) password.
    let unknown_ca = config_of(&strangers, "mission-ops");
    // No client certificate at all.
    let mut no_cert = config_of(&certs, "mission-ops");
    no_cert
        .insert_json5("transport/link/tls/connect_certificate", "null")
        .unwrap();
    no_cert
        .insert_json5("transport/link/tls/connect_private_key", "null")
        .unwrap();
    // No encryption: plain TCP to the secure port's number (QUIC is UDP; nothing plain listens).
    let mut plain = zenoh::Config::default();
    plain.insert_json5("mode", r#""client""#).unwrap();
    plain
        .insert_json5("connect/endpoints", &format!("[{:?}]", loopback(port)))
        .unwrap();
    plain
        .insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    for (what, config) in [
        ("a wrong password", wrong_password),
        ("another subject's password", borrowed),
        ("a certificate of another CA", unknown_ca),
        ("no client certificate", no_cert),
        ("plain TCP", plain),
    ] {
        let session = zenoh::open(config).await;
        assert!(session.is_err(), "{what} got a session");
    }
    assert!(agent.is_running());
    agent.shutdown("test over").await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn another_robots_certificate_cannot_speak_for_this_robot() {
    let certs = SecureFleet::generate("forger", &["s1", "s2"]).unwrap();
    let port = free_port();
    let agent = start_agent(&certs.agent_config("s1", port)).await.unwrap();

    // The forger holds robot s2's certificate and password, connected to s1's agent.
    let forger_session = zenoh::open(certs.options("stinger-s2", port).to_config().unwrap())
        .await
        .unwrap();
    let forger = Forger::start(forger_session.clone(), "s1").await;

    let mission = certs.fleet("mission-ops", port).await.unwrap();
    let robot = mission.wait_for_robot("s1", WAIT).await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;

    // The fake token is not seen; the robot's session is the only one claiming it. (The first
    // liveliness query of a new secure session has come back empty, rarely: asked again.)
    let mut listed = Vec::new();
    for _ in 0..3 {
        listed = mission.list(Duration::from_secs(1)).await.unwrap();
        if !listed.is_empty() {
            break;
        }
    }
    assert_eq!(listed, ["s1"]);
    assert_eq!(robot.session_id().await.unwrap(), agent.session().zid());
    // The rogue queryable never gets the query: one answer, the robot's refusal.
    let replies = raw_get(mission.session(), "fleet/stinger/s1/cmd/dance", None)
        .await
        .unwrap();
    assert_eq!(replies.len(), 1, "{replies:?}");
    assert!(!replies[0].ok && replies[0].body["code"] == "unknown_verb");
    // Forged publications are dropped at the forger's first hop: a raw subscriber (no client
    // check) hears none of them.
    assert!(
        !hears_forged(&mission).await,
        "a forged sample reached the mission"
    );

    brace_is_not_fooled(&robot).await;
    drop(forger);
    forger_session.close().await.unwrap();
    agent.shutdown("test over").await.unwrap();
}

/// A plain client session connected to the agent on `port`.
fn plain_client(port: u16) -> ZenohOptions {
    ZenohOptions::loopback(Mode::Client, vec![], vec![loopback(port)])
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn on_a_plain_network_the_client_takes_only_the_robots_session() {
    let port = free_port();
    let agent = start_agent(&agent_config("s1", port, &[])).await.unwrap();
    // The same topology as in secure mode: everyone a client of the agent, which routes.
    let client = Fleet::connect(&plain_client(port), "fleet").await.unwrap();
    let robot = client.wait_for_robot("s1", WAIT).await.unwrap();
    assert_eq!(robot.session_id().await.unwrap(), agent.session().zid());

    // Nothing stops a plain peer from answering and publishing on the robot's keys...
    let forger_session = plain_client(port).open().await.unwrap();
    let forger = Forger::start(forger_session.clone(), "s1").await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let replies = raw_get(client.session(), "fleet/stinger/s1/cmd/dance", None)
        .await
        .unwrap();
    assert_eq!(replies.len(), 2, "the rogue answers too: {replies:?}");
    assert!(
        hears_forged(&client).await,
        "forged samples reach a plain session"
    );

    // ...but the client takes the robot's refusal, not the rogue's acceptance,
    let drill = stinger_proto::mission::DrillArgs {
        depth_m: 0.05,
        thrust_n: 1200.0,
        align_rad: None,
    };
    match robot.drill(drill).await {
        Err(ClientError::Rejected(r)) => assert!(r.reason.contains("phase"), "{r:?}"),
        other => panic!("the robot refuses a drill while stowed: {other:?}"),
    }
    // and a brace followed with --wait is not ended by the forged goal_finished events.
    brace_is_not_fooled(&robot).await;

    // A client that arrives while two sessions claim the robot trusts neither, and says so.
    let late = Fleet::connect(&plain_client(port), "fleet")
        .await
        .unwrap()
        .robot("s1")
        .unwrap();
    match late.status().await {
        Err(ClientError::Untrusted { detail, .. }) => {
            assert!(detail.contains("2 sessions claim"), "{detail}")
        }
        other => panic!("two claims must trust neither: {other:?}"),
    }
    drop(forger);
    forger_session.close().await.unwrap();
    // Once the forger is gone, the robot's session is trusted again.
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(late.status().await.unwrap().robot_id, "s1");
    agent.shutdown("test over").await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_certs_command_refuses_bad_subjects_and_keeps_an_existing_ca() {
    let certs = SecureFleet::generate("again", &["s1"]).unwrap();
    let mut args = stinger_secure::certs::CertsArgs {
        out: certs.dir.clone(),
        namespace: "fleet".into(),
        stingers: vec!["s1".into()],
        stinger_count: None,
        deployers: vec![],
        supports: vec![],
        observers: vec![],
        missions: vec![],
        router: None,
        listen: secure_loopback(7447),
        connect: secure_loopback(7447),
        sans: vec![],
        days: 2,
        force: false,
        reuse: false,
        discard_ca_key: false,
    };
    let e = stinger_secure::certs::generate(&args).unwrap_err();
    assert!(e.to_string().contains("--force"), "{e}");
    let ca = std::fs::read_to_string(certs.dir.join("ca.pem")).unwrap();
    args.stingers = vec!["s*".into()];
    args.force = true;
    let e = stinger_secure::certs::generate(&args).unwrap_err();
    assert!(format!("{e:#}").contains("robot id"), "{e:#}");
    args.stingers = vec!["s1".into(), "s1".into()];
    let e = stinger_secure::certs::generate(&args).unwrap_err();
    assert!(e.to_string().contains("twice"), "{e}");
    args.stingers = vec![];
    args.observers = vec!["viewer".into()];
    let e = stinger_secure::certs::generate(&args).unwrap_err();
    assert!(e.to_string().contains("no robot"), "{e}");
    // Nothing was written by the refused runs.
    assert_eq!(
        std::fs::read_to_string(certs.dir.join("ca.pem")).unwrap(),
        ca
    );
}
