//! Every kind of bad input, and each command in a wrong phase, gets an error reply naming the
//! problem, and the robot's state does not change.

use std::time::Duration;

use stinger_agent::config::AgentConfig;
use stinger_client::Robot;
use stinger_proto::codec::MAX_REQUEST_PAYLOAD_BYTES;
use stinger_proto::mission::{BraceArgs, Phase};
use stinger_proto::wire::GoalState;
use stinger_tests::{agent_config, fleet, free_port, raw_get, start_agent, RawReply};

/// Phase and goal: what must not change after a refused command.
async fn state(robot: &Robot) -> (Phase, Option<(u64, GoalState)>) {
    let s = robot.status().await.unwrap();
    (s.phase, s.goal.map(|g| (g.goal_id.0, g.state)))
}

/// (payload, encoding, key, expected code, text the reason must contain).
type Case<'a> = (Vec<u8>, Option<&'static str>, String, &'static str, &'a str);

fn only_error(replies: &[RawReply]) -> &RawReply {
    assert_eq!(replies.len(), 1, "{replies:?}");
    assert!(!replies[0].ok, "expected an error reply: {replies:?}");
    &replies[0]
}

fn code_and_reason(r: &RawReply) -> (String, String) {
    (
        r.body["code"].as_str().unwrap_or_default().to_string(),
        r.body["reason"].as_str().unwrap_or_default().to_string(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_is_refused_by_name_and_changes_nothing() {
    let port = free_port();
    let agent = start_agent(&agent_config("s1", port, &[])).await.unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let robot = fleet
        .wait_for_robot("s1", Duration::from_secs(5))
        .await
        .unwrap();
    let session = fleet.session();
    let before = state(&robot).await;
    assert_eq!(before.0, Phase::Stowed);
    let cmd = |verb: &str| format!("fleet/stinger/s1/cmd/{verb}");
    let limit = MAX_REQUEST_PAYLOAD_BYTES.to_string();
    let limit: &str = &limit;

    let cases: Vec<Case> = vec![
        (
            b"{not json".to_vec(),
            Some("application/json"),
            cmd("drill"),
            "malformed_payload",
            "json",
        ),
        (
            vec![0xc1, 0x07],
            Some("application/msgpack"),
            cmd("open"),
            "malformed_payload",
            "msgpack",
        ),
        (b"{}".to_vec(), None, cmd("dance"), "unknown_verb", "dance"),
        (
            b"{}".to_vec(),
            None,
            "fleet/stinger/s1/cmd/*".into(),
            "wildcard_key",
            "wildcard",
        ),
        (
            br#"{"depht_m": 0.05, "thrust_n": 300}"#.to_vec(),
            None,
            cmd("drill"),
            "unknown_field",
            "depht_m",
        ),
        (
            rmp_serde::to_vec_named(&serde_json::json!({"speed": 3})).unwrap(),
            Some("application/msgpack"),
            cmd("abort"),
            "unknown_field",
            "speed",
        ),
        (
            br#"{"side_angle_target_rad": [3.0, 1.0]}"#.to_vec(),
            Some("application/json"),
            cmd("open"),
            "out_of_range",
            "3",
        ),
        (
            br#"{"depth_m": "deep", "thrust_n": 1}"#.to_vec(),
            None,
            cmd("drill"),
            "malformed_payload",
            "deep",
        ),
        (
            br#"{}"#.to_vec(),
            None,
            cmd("cancel"),
            "malformed_payload",
            "goal_id",
        ),
        // Wrong phase, from stowed: nothing to drill on, release, abort or reset.
        (
            br#"{"depth_m": 0.05, "thrust_n": 300}"#.to_vec(),
            None,
            cmd("drill"),
            "wrong_phase",
            "stowed",
        ),
        (
            b"{}".to_vec(),
            None,
            cmd("release"),
            "wrong_phase",
            "stowed",
        ),
        (b"{}".to_vec(), None, cmd("abort"), "wrong_phase", "stowed"),
        (b"{}".to_vec(), None, cmd("reset"), "wrong_phase", "stowed"),
        (
            br#"{"goal_id": 999}"#.to_vec(),
            None,
            cmd("cancel"),
            "unknown_goal",
            "999",
        ),
        // Positional payloads: serde would read each as a real command (an open from stowed
        // would be accepted); named fields are the contract.
        (
            b"[0.05, 1200]".to_vec(),
            Some("application/json"),
            cmd("drill"),
            "malformed_payload",
            "named fields",
        ),
        (
            rmp_serde::to_vec(&([1.0, 1.0],)).unwrap(),
            Some("application/msgpack"),
            cmd("open"),
            "malformed_payload",
            "named fields",
        ),
        (
            rmp_serde::to_vec(&std::collections::BTreeMap::from([(0u8, [1.0, 1.0])])).unwrap(),
            Some("application/msgpack"),
            cmd("open"),
            "malformed_payload",
            "integer",
        ),
        // Size: 1 MB is refused unread, naming size and limit; just under the limit is read
        // (and is junk).
        (
            vec![b' '; 1 << 20],
            Some("application/json"),
            cmd("open"),
            "payload_too_large",
            limit,
        ),
        (
            [b"{".as_slice(), &vec![b'x'; MAX_REQUEST_PAYLOAD_BYTES - 2]].concat(),
            Some("application/json"),
            cmd("open"),
            "malformed_payload",
            "json",
        ),
    ];
    for (payload, encoding, key, code, needle) in cases {
        let replies = raw_get(session, &key, Some((payload, encoding)))
            .await
            .unwrap();
        let (got, reason) = code_and_reason(only_error(&replies));
        assert_eq!(got, code, "{key}: {reason}");
        assert!(
            reason.contains(needle),
            "{key}: {code} reason {reason:?} lacks {needle:?}"
        );
        assert_eq!(
            state(&robot).await,
            before,
            "{key} ({code}) changed the state"
        );
    }

    // A JSON request gets JSON back, a format=json query too, a plain one msgpack.
    let replies = raw_get(session, &cmd("reset"), Some((b"{}".to_vec(), None)))
        .await
        .unwrap();
    assert_eq!(only_error(&replies).encoding, "application/json");
    let replies = raw_get(session, "fleet/stinger/s1/status?format=json", None)
        .await
        .unwrap();
    assert!(replies[0].ok && replies[0].encoding == "application/json");
    assert_eq!(replies[0].body["phase"], "stowed");
    let replies = raw_get(session, "fleet/stinger/s1/status", None)
        .await
        .unwrap();
    assert_eq!(replies[0].encoding, "application/msgpack");
    let replies = raw_get(session, "fleet/stinger/s1/status?format=xml", None)
        .await
        .unwrap();
    assert!(code_and_reason(only_error(&replies)).1.contains("xml"));

    // Wrong phase, from braced: no open, brace or reset.
    let g = robot.brace(BraceArgs::default()).await.unwrap();
    let done = robot.wait_goal(g, Duration::from_secs(30)).await.unwrap();
    assert_eq!(done.state, GoalState::Succeeded, "{done:?}");
    let braced = state(&robot).await;
    assert_eq!(braced.0, Phase::Braced);
    for verb in ["open", "brace", "reset"] {
        let replies = raw_get(session, &cmd(verb), Some((b"{}".to_vec(), None)))
            .await
            .unwrap();
        let (code, reason) = code_and_reason(only_error(&replies));
        assert_eq!(code, "wrong_phase", "{verb}: {reason}");
        assert!(reason.contains("braced"), "{verb}: {reason}");
        assert_eq!(state(&robot).await, braced, "{verb} changed the state");
    }
    agent.shutdown("test over").await.unwrap();
}

/// `estop` stops the robot whatever its payload or format parameter holds: each junk request
/// is accepted (in JSON when the format cannot be read) and the robot is in `e_stop` after it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn estop_with_any_payload_stops_the_robot() {
    let port = free_port();
    // Real time, so the brace is still moving when the first stop arrives.
    let config = AgentConfig {
        time_scale: 1.0,
        ..agent_config("s1", port, &[])
    };
    let agent = start_agent(&config).await.unwrap();
    let fleet = fleet(&[port]).await.unwrap();
    let robot = fleet
        .wait_for_robot("s1", Duration::from_secs(5))
        .await
        .unwrap();
    let session = fleet.session();
    let estop = "fleet/stinger/s1/cmd/estop";
    let cases: Vec<(&str, Vec<u8>, Option<&'static str>)> = vec![
        (estop, br#"{"speed": 3}"#.to_vec(), Some("application/json")),
        (estop, b"null".to_vec(), Some("application/json")),
        (estop, vec![0xc0], Some("application/msgpack")),
        (estop, Vec::new(), None),
        (estop, vec![0xc1, 0xff, 0x00, 0x13], None),
        (estop, b"[0.05, 1200]".to_vec(), None),
        (estop, vec![b'{'; 1 << 20], None),
        (
            "fleet/stinger/s1/cmd/estop?format=xml",
            b"{}".to_vec(),
            None,
        ),
    ];
    // The first one stops a robot that is moving.
    let g = robot.brace(BraceArgs::default()).await.unwrap();
    for (i, (selector, payload, encoding)) in cases.into_iter().enumerate() {
        if i > 0 {
            robot.reset().await.unwrap();
            assert_ne!(
                state(&robot).await.0,
                Phase::EStop,
                "reset did not leave e_stop"
            );
        } else {
            tokio::time::sleep(Duration::from_millis(300)).await;
            let (phase, goal) = state(&robot).await;
            assert_eq!(goal, Some((g.0, GoalState::Active)), "brace is not running");
            assert_ne!(phase, Phase::Stowed, "brace has not started moving");
        }
        let size = payload.len();
        let replies = raw_get(session, selector, Some((payload, encoding)))
            .await
            .unwrap();
        assert_eq!(replies.len(), 1, "{selector} ({size} bytes): {replies:?}");
        let r = &replies[0];
        assert!(r.ok, "{selector} ({size} bytes) refused: {:?}", r.body);
        assert_eq!(r.body["result"], "accepted", "{:?}", r.body);
        assert_eq!(r.body["verb"], "estop", "{:?}", r.body);
        if selector.contains("format=xml") {
            assert_eq!(r.encoding, "application/json");
        }
        assert_eq!(
            state(&robot).await.0,
            Phase::EStop,
            "{selector} ({size} bytes)"
        );
        if i == 0 {
            let done = robot.wait_goal(g, Duration::from_secs(5)).await.unwrap();
            assert_eq!(done.state, GoalState::Cancelled, "{done:?}");
        }
    }
    agent.shutdown("test over").await.unwrap();
}
