//! Recordings (`stinger-record`, docs/recording.md) read back by an independent reader, the
//! Python `mcap` package from PyPI (`tests/scripts/read_mcap.py`): a recorded mission holds
//! every event the agent published (the same sequence numbers, none missing) and every
//! telemetry sample at the rate published; record, replay, record again gives the same
//! messages, and a replayed robot is seen by `stinger-client` as if live.
//!
//! The interpreter is found as the other Python tests find it (`stinger_tests::python`): in CI
//! a missing interpreter or package fails the test, elsewhere it says why and skips.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde_json::Value;
use stinger_client::{Fleet, Mode, ZenohOptions};
use stinger_proto::mission::{BraceArgs, DrillArgs};
use stinger_proto::wire::GoalState;
use stinger_record::{RecordOptions, Recorder, ReplayOptions};
use stinger_tests::python::{python_or_skip, read_mcap};
use stinger_tests::{agent_args, fleet, free_port, loopback, SpawnedAgent};

const AGENT: &str = env!("CARGO_BIN_EXE_stinger-agent-under-test");

/// The scene's channels keep only their counts (their messages are many and large).
const SCENE: [&str; 3] = ["/scene", "/tf", "/log"];

/// What the Python reader says of `file`: channels by topic, with the messages' data.
fn read_with_python(python: &Path, file: &Path) -> BTreeMap<String, Value> {
    read_mcap(python, file, &SCENE)
        .expect("the Python reader reads the file")
        .into_iter()
        .collect()
}

fn out_file(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stinger-recording-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

async fn recorder(session: &zenoh::Session, ns: &str, path: &Path) -> Recorder {
    let options = RecordOptions {
        namespace: ns.to_string(),
        scene: true,
    };
    Recorder::start(session, path, &options).await.unwrap()
}

/// Records an agent braced and drilled to its stop; returns the file and the event numbers a
/// client heard live.
async fn record_a_mission(id: &str, path: &Path) -> Vec<u64> {
    let port = free_port();
    let mut agent = SpawnedAgent::spawn(AGENT, &agent_args(id, port)).unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let rec = recorder(fleet.session(), "fleet", path).await;
    let robot = fleet
        .wait_for_robot(id, Duration::from_secs(20))
        .await
        .unwrap();
    let mut events = robot.events().await.unwrap();
    let goal = robot.brace(BraceArgs::default()).await.unwrap();
    let brace = robot
        .wait_goal(goal, Duration::from_secs(60))
        .await
        .unwrap();
    assert_eq!(brace.state, GoalState::Succeeded, "{brace:?}");
    let drill = DrillArgs {
        depth_m: 0.01,
        thrust_n: 1200.0,
        align_rad: None,
    };
    let goal = robot.drill(drill).await.unwrap();
    robot
        .wait_goal(goal, Duration::from_secs(60))
        .await
        .unwrap();
    let status = agent.terminate(Duration::from_secs(10)).unwrap();
    assert!(status.is_some_and(|s| s.success()), "{status:?}");
    // The client's own account of the events, up to the agent's last (`stopping`).
    let mut heard = Vec::new();
    loop {
        let e = tokio::time::timeout(Duration::from_secs(5), events.next())
            .await
            .expect("the stopping event comes")
            .unwrap();
        heard.push(e.seq);
        if serde_json::to_string(&e.event)
            .unwrap()
            .contains("\"stopping\"")
        {
            break;
        }
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let summary = rec.stop().await.unwrap();
    assert!(summary.total() > 0);
    heard
}

fn numbers(channel: &Value, field: &str) -> Vec<u64> {
    channel["data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m[field].as_u64().expect("a number"))
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_recorded_mission_holds_every_event_and_telemetry_sample() {
    let Some(python) = python_or_skip("recording") else {
        return;
    };
    let path = out_file("mission.mcap");
    let heard = record_a_mission("rec1", &path).await;
    let channels = read_with_python(&python, &path);

    let events = &channels["fleet/stinger/rec1/events"];
    assert_eq!(events["schema_name"], "stinger.EventMessage");
    assert_eq!(events["schema_encoding"], "jsonschema");
    assert_eq!(events["message_encoding"], "json");
    assert_eq!(events["schema_valid_json"], true);
    assert_eq!(
        events["metadata"]["stinger.relative_key"],
        "stinger/rec1/events"
    );
    let seqs = numbers(events, "seq");
    assert_eq!(
        seqs,
        (0..seqs.len() as u64).collect::<Vec<_>>(),
        "every event from 0, none missing"
    );
    // Every event a live client heard is in the recording (a client's advanced subscriber may
    // miss the first one under load, before it trusts the robot's session: the recorder, which
    // takes every session's samples, does not), and both end at the same last event.
    assert!(
        heard.iter().all(|n| seqs.contains(n)),
        "{heard:?} not all in {seqs:?}"
    );
    assert_eq!(heard.last(), seqs.last(), "the same last event");
    let kinds: Vec<String> = events["data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["event"]["kind"].as_str().unwrap_or_default().to_string())
        .collect();
    assert_eq!(
        kinds.first().map(String::as_str),
        Some("started"),
        "{kinds:?}"
    );
    assert_eq!(
        kinds.last().map(String::as_str),
        Some("stopping"),
        "{kinds:?}"
    );
    assert!(kinds.iter().any(|k| k == "goal_finished"), "{kinds:?}");

    // Telemetry: one sample a control tick (250 Hz of wall time), none lost.
    let telemetry = &channels["fleet/stinger/rec1/telemetry"];
    assert_eq!(telemetry["schema_name"], "stinger.TelemetrySample");
    let steps = numbers(telemetry, "step");
    assert!(steps.len() > 500, "{} samples", steps.len());
    // The agent's shutdown publishes its last frame once more (the same step) after
    // `stopping`: that repeat is the one sample whose step does not advance.
    let mut steps = steps;
    if steps.len() > 1 && steps[steps.len() - 1] == steps[steps.len() - 2] {
        steps.pop();
    }
    let gaps: Vec<u64> = steps.windows(2).map(|w| w[1] - w[0]).collect();
    let tick = gaps[gaps.len() / 2];
    let lost: Vec<(usize, u64)> = gaps
        .iter()
        .enumerate()
        .filter(|(_, g)| **g != tick)
        .map(|(i, g)| (i, *g))
        .collect();
    assert!(
        lost.is_empty(),
        "steps of {tick} a sample, but gaps {lost:?}"
    );
    // By the robot's own clock the samples are a tick apart (its steps of 1 ms each): the rate
    // published, whatever the machine's load did to the wall clock's.
    let robot_s: Vec<f64> = telemetry["data"]
        .as_array()
        .unwrap()
        .iter()
        .take(steps.len())
        .map(|m| m["frame"]["time_s"].as_f64().expect("a frame time"))
        .collect();
    let tick_s = tick as f64 * 1e-3;
    let off: Vec<(usize, f64)> = robot_s
        .windows(2)
        .map(|w| w[1] - w[0])
        .enumerate()
        .filter(|(_, d)| (d - tick_s).abs() > 1e-9)
        .collect();
    assert!(off.is_empty(), "samples {tick_s} s apart, but {off:?}");
    let times: Vec<u64> = telemetry["log_time_ns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_u64().unwrap())
        .collect();
    let span_s = (times[times.len() - 1] - times[0]) as f64 / 1e9;
    let rate = (times.len() - 1) as f64 / span_s;
    // One sample a tick: 250 Hz on a quiet machine. A machine loaded past the loop's catch-up
    // makes it overrun, and it then drops the ticks owed, so fewer are published: the even steps
    // above, from the first to the last, are the proof that none published was lost; the rate
    // is only bounded by the tick's.
    eprintln!(
        "telemetry recorded at {rate:.1} Hz, {} samples",
        steps.len()
    );
    assert!(
        rate > 0.0 && rate <= 260.0,
        "telemetry recorded at {rate:.1} Hz"
    );

    let status = &channels["fleet/stinger/rec1/status"];
    assert_eq!(status["schema_name"], "stinger.StatusReport");
    // The scene: a SceneUpdate and a FrameTransform per status, a Log line per event.
    let count = |t: &str| channels[t]["count"].as_u64().unwrap();
    assert_eq!(
        channels["fleet/stinger/rec1/scene"]["schema_name"],
        "foxglove.SceneUpdate"
    );
    assert_eq!(
        channels["fleet/stinger/rec1/tf"]["schema_name"],
        "foxglove.FrameTransform"
    );
    assert_eq!(
        channels["fleet/stinger/rec1/log"]["schema_name"],
        "foxglove.Log"
    );
    assert_eq!(
        count("fleet/stinger/rec1/scene"),
        count("fleet/stinger/rec1/status")
    );
    assert_eq!(
        count("fleet/stinger/rec1/tf"),
        count("fleet/stinger/rec1/status")
    );
    assert_eq!(count("fleet/stinger/rec1/log"), seqs.len() as u64);
    for (topic, c) in &channels {
        assert_eq!(
            c["count"], c["statistics_count"],
            "{topic}: summary and messages differ"
        );
        if !c["schema_name"].as_str().unwrap_or_default().is_empty() {
            assert_eq!(c["schema_valid_json"], true, "{topic}");
        }
    }
    let _ = std::fs::remove_file(&path);
}

/// A session on a loopback network of its own: listening on `listen`, connected to `connect`.
async fn session(listen: &[u16], connect: &[u16]) -> Fleet {
    let options = ZenohOptions::loopback(
        Mode::Peer,
        listen.iter().map(|p| loopback(*p)).collect(),
        connect.iter().map(|p| loopback(*p)).collect(),
    );
    Fleet::connect(&options, "fleet").await.unwrap()
}

/// The recorded robots' messages, per key relative to the namespace.
fn robot_messages(channels: &BTreeMap<String, Value>) -> BTreeMap<String, Vec<Value>> {
    channels
        .values()
        .filter_map(|c| {
            let key = c["metadata"]["stinger.relative_key"].as_str()?;
            Some((key.to_string(), c["data"].as_array()?.clone()))
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn record_replay_record_gives_the_same_messages() {
    let Some(python) = python_or_skip("recording") else {
        return;
    };
    let first = out_file("first.mcap");
    let again = out_file("again.mcap");
    record_a_mission("rec2", &first).await;

    // Replay under another namespace on a network of its own, with a recorder and a client
    // on it as a person's `stingerctl record` and `stingerctl watch` would be.
    let port = free_port();
    let player = session(&[port], &[]).await;
    let listener = session(&[], &[port]).await;
    let rec = recorder(listener.session(), "replayed", &again).await;
    let watcher = Fleet::from_session(listener.session().clone(), "replayed").unwrap();
    let options = ReplayOptions {
        namespace: Some("replayed".into()),
        speed: 2.0,
        lead_s: 1.0,
        ..ReplayOptions::default()
    };
    let play = {
        let s = player.session().clone();
        let path = first.clone();
        tokio::spawn(async move { stinger_record::replay(&s, &path, &options).await })
    };
    let robot = watcher
        .wait_for_robot("rec2", Duration::from_secs(5))
        .await
        .unwrap();
    let mut statuses = robot.statuses().await.unwrap();
    let status = tokio::time::timeout(Duration::from_secs(5), statuses.next())
        .await
        .expect("a replayed status reaches the client")
        .unwrap();
    assert_eq!(status.robot_id, "rec2");
    let report = play.await.unwrap().unwrap();
    assert_eq!(report.robots, vec!["stinger/rec2".to_string()]);
    let achieved = report.recorded_s / report.wall_s;
    assert!(
        achieved > 1.8 && achieved < 2.2,
        "replayed at {achieved:.2}x, asked 2x"
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    rec.stop().await.unwrap();

    let recorded = robot_messages(&read_with_python(&python, &first));
    let replayed = robot_messages(&read_with_python(&python, &again));
    assert_eq!(
        recorded.keys().collect::<Vec<_>>(),
        replayed.keys().collect::<Vec<_>>()
    );
    for (key, messages) in &recorded {
        let back = &replayed[key];
        assert_eq!(
            messages.len(),
            back.len(),
            "{key}: {} recorded, {} again",
            messages.len(),
            back.len()
        );
        assert!(messages == back, "{key}: the messages differ");
    }
    let _ = std::fs::remove_file(&first);
    let _ = std::fs::remove_file(&again);
}

/// A Foxglove client of the live bridge: the handshake names Foxglove's subprotocol, the
/// server introduces itself, advertises each key's channel and the robot's scene with their
/// schemas, and sends what a subscription asks for as binary `messageData` frames.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_foxglove_client_of_the_live_bridge_gets_channels_and_the_scene() {
    use futures_util::{SinkExt, StreamExt};
    use tokio_tungstenite::tungstenite::client::IntoClientRequest;
    use tokio_tungstenite::tungstenite::Message;

    let port = free_port();
    let _agent = SpawnedAgent::spawn(AGENT, &agent_args("fox1", port)).unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    fleet
        .wait_for_robot("fox1", Duration::from_secs(20))
        .await
        .unwrap();
    let options = stinger_record::BridgeOptions {
        namespace: "fleet".into(),
        listen: "127.0.0.1:0".parse().unwrap(),
    };
    let bridge = stinger_record::Bridge::start(fleet.session(), &options)
        .await
        .unwrap();
    let mut request = format!("ws://{}", bridge.local_addr())
        .into_client_request()
        .unwrap();
    request.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        stinger_record::bridge::SUBPROTOCOL.parse().unwrap(),
    );
    let (mut ws, response) = tokio_tungstenite::connect_async(request).await.unwrap();
    assert_eq!(
        response.headers()["Sec-WebSocket-Protocol"],
        stinger_record::bridge::SUBPROTOCOL
    );
    let next_text = |m: Message| match m {
        Message::Text(t) => Some(serde_json::from_str::<Value>(&t).unwrap()),
        _ => None,
    };
    let first = next_text(ws.next().await.unwrap().unwrap()).expect("serverInfo first");
    assert_eq!(first["op"], "serverInfo");

    // Channels by topic, as advertised, until the robot's status and scene are there.
    let mut channels: BTreeMap<String, Value> = BTreeMap::new();
    let wanted = [
        "fleet/stinger/fox1/status",
        "fleet/stinger/fox1/scene",
        "fleet/stinger/fox1/telemetry",
    ];
    let advertised = async {
        while !wanted.iter().all(|t| channels.contains_key(*t)) {
            let msg = ws.next().await.unwrap().unwrap();
            if let Some(v) = next_text(msg) {
                if v["op"] == "advertise" {
                    for c in v["channels"].as_array().unwrap() {
                        channels.insert(c["topic"].as_str().unwrap().into(), c.clone());
                    }
                }
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(10), advertised)
        .await
        .expect("the robot's channels are advertised");
    let scene = &channels["fleet/stinger/fox1/scene"];
    assert_eq!(scene["schemaName"], "foxglove.SceneUpdate");
    assert_eq!(scene["encoding"], "json");
    assert_eq!(scene["schemaEncoding"], "jsonschema");
    let schema: Value = serde_json::from_str(scene["schema"].as_str().unwrap()).unwrap();
    assert!(schema.to_string().contains("entities"), "{schema}");
    assert_eq!(
        channels["fleet/stinger/fox1/status"]["schemaName"],
        "stinger.StatusReport"
    );

    let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": [
        {"id": 7, "channelId": scene["id"]},
        {"id": 8, "channelId": channels["fleet/stinger/fox1/status"]["id"]},
    ]});
    ws.send(Message::Text(subscribe.to_string().into()))
        .await
        .unwrap();
    let (mut scenes, mut statuses) = (0, 0);
    let received = async {
        while scenes < 3 || statuses < 3 {
            let Message::Binary(frame) = ws.next().await.unwrap().unwrap() else {
                continue;
            };
            assert_eq!(frame[0], 1, "messageData opcode");
            let sub = u32::from_le_bytes(frame[1..5].try_into().unwrap());
            let time_ns = u64::from_le_bytes(frame[5..13].try_into().unwrap());
            assert!(
                time_ns > 1_600_000_000_000_000_000,
                "a receive time: {time_ns}"
            );
            let v: Value = serde_json::from_slice(&frame[13..]).unwrap();
            match sub {
                7 => {
                    let e = &v["entities"][0];
                    assert_eq!(e["id"], "fox1");
                    assert_eq!(e["frame_id"], "fox1/body");
                    // Three legs and the drill.
                    assert!(e["lines"].as_array().unwrap().len() >= 4, "{e}");
                    assert_eq!(e["cubes"].as_array().unwrap().len(), 1, "the body");
                    scenes += 1;
                }
                8 => {
                    assert_eq!(v["robot_id"], "fox1");
                    statuses += 1;
                }
                other => panic!("a frame for subscription {other}, never asked"),
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(10), received)
        .await
        .expect("scene and status frames come");
    let _ = ws.close(None).await;
}
