//! Every kind of bad input, and each command in a wrong phase, gets an error reply naming the
//! problem, and the robot's state does not change.

use std::time::Duration;

use stinger_client::Robot;
use stinger_proto::mission::{BraceArgs, Phase};
use stinger_proto::wire::GoalState;
use stinger_tests::{agent_config, fleet, free_port, raw_get, start_agent, RawReply};

/// Phase and goal: what must not change after a refused command.
async fn state(robot: &Robot) -> (Phase, Option<(u64, GoalState)>) {
    let s = robot.status().await.unwrap();
    (s.phase, s.goal.map(|g| (g.goal_id.0, g.state)))
}

/// (payload, encoding, key, expected code, text the reason must contain).
type Case = (
    Vec<u8>,
    Option<&'static str>,
    String,
    &'static str,
    &'static str,
);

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
