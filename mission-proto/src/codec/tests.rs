//! The codec's contract, case by case: negotiation, named fields, estop, the size limit.
use super::*;
use crate::mission::GoalId;
use crate::wire::CommandReply;

#[test]
fn negotiation_follows_the_contract() {
    assert_eq!(payload_format("application/json", b"[1]"), Format::Json);
    assert_eq!(payload_format("zenoh/bytes", b"  {\"a\":1}"), Format::Json);
    assert_eq!(payload_format("", b"{}"), Format::Json);
    assert_eq!(payload_format("zenoh/bytes", &[0x80]), Format::MsgPack);
    assert_eq!(payload_format("application/msgpack", b"{"), Format::MsgPack);
    assert_eq!(reply_format(Some("json"), None), Ok(Format::Json));
    assert_eq!(reply_format(None, Some(Format::Json)), Ok(Format::Json));
    assert_eq!(reply_format(None, None), Ok(Format::MsgPack));
    assert!(matches!(
        reply_format(Some("xml"), None),
        Err(CodecError::BadFormatParam(_))
    ));
}

#[test]
fn msgpack_has_named_fields_and_round_trips() {
    let reply = CommandReply::Accepted {
        goal_id: Some(GoalId(7)),
        verb: Verb::Drill,
    };
    let bytes = encode(&reply, Format::MsgPack).unwrap();
    // A fixmap of 3 entries whose first key is the string "result".
    assert_eq!(bytes[0], 0x83);
    assert_eq!(&bytes[2..8], b"result");
    let back: CommandReply = decode_as(&bytes, Format::MsgPack).unwrap();
    assert_eq!(back, reply);
    let json = encode(&reply, Format::Json).unwrap();
    assert_eq!(
        String::from_utf8(json).unwrap(),
        r#"{"result":"accepted","goal_id":7,"verb":"drill"}"#
    );
}

#[test]
fn commands_decode_from_json_msgpack_and_empty() {
    let (r, f) = decode_command(
        Verb::Drill,
        br#"{"depth_m": 0.05, "thrust_n": 200}"#,
        "zenoh/bytes",
    )
    .unwrap();
    let want = Command::Drill(DrillArgs {
        depth_m: 0.05,
        thrust_n: 200.0,
        align_rad: None,
    });
    assert_eq!((r, f), (want, Format::Json));
    let bytes = encode_command(&r, Format::MsgPack).unwrap();
    let (r2, f2) = decode_command(Verb::Drill, &bytes, MSGPACK_ENCODING).unwrap();
    assert_eq!((r2, f2), (r, Format::MsgPack));
    assert_eq!(
        decode_command(Verb::Release, b"", "").unwrap().0,
        Command::Release
    );
    assert_eq!(
        decode_command(Verb::Brace, b"", "").unwrap().0,
        Command::Brace(BraceArgs::default())
    );
    let (c, _) = decode_command(Verb::Cancel, br#"{"goal_id": 3}"#, JSON_ENCODING).unwrap();
    assert_eq!(c, Command::Cancel(CancelArgs { goal_id: GoalId(3) }));
}

#[test]
fn typos_garbage_and_missing_fields_are_refused_by_name() {
    let e = decode_command(
        Verb::Drill,
        br#"{"depht_m": 0.05, "thrust_n": 1}"#,
        JSON_ENCODING,
    )
    .unwrap_err();
    assert_eq!(e.code, RejectCode::UnknownField);
    assert!(e.reason.contains("depht_m"), "{}", e.reason);
    let mp = rmp_serde::to_vec_named(&serde_json::json!({"force": 1})).unwrap();
    let e = decode_command(Verb::Abort, &mp, MSGPACK_ENCODING).unwrap_err();
    assert_eq!(e.code, RejectCode::UnknownField);
    assert!(e.reason.contains("force"), "{}", e.reason);
    let e = decode_command(Verb::Drill, b"{not json", JSON_ENCODING).unwrap_err();
    assert_eq!(e.code, RejectCode::MalformedPayload);
    let e = decode_command(Verb::Cancel, b"{}", JSON_ENCODING).unwrap_err();
    assert!(e.reason.contains("goal_id"), "{}", e.reason);
    let e = decode_command(Verb::Drill, &[0xc1, 0x00], "").unwrap_err();
    assert_eq!(e.code, RejectCode::MalformedPayload);
    let e = decode_command(
        Verb::Drill,
        br#"{"depth_m": "deep", "thrust_n": 1}"#,
        JSON_ENCODING,
    )
    .unwrap_err();
    assert_eq!(e.code, RejectCode::MalformedPayload);
}

#[test]
fn estop_takes_any_payload_and_any_format_param() {
    let junk: [(&[u8], &str); 7] = [
        (br#"{"speed": 3}"#, JSON_ENCODING),
        (b"null", JSON_ENCODING),
        (&[0xc0], MSGPACK_ENCODING),
        (b"", ""),
        (&[0xc1, 0xff, 0x00], ""),
        (b"[1, 2]", JSON_ENCODING),
        (b"{not json", "text/plain"),
    ];
    for (bytes, encoding) in junk {
        let (c, _) = decode_command(Verb::Estop, bytes, encoding).unwrap();
        assert_eq!(c, Command::Estop, "{bytes:?}");
    }
    let big = vec![b'x'; 2 * MAX_REQUEST_PAYLOAD_BYTES];
    assert_eq!(
        decode_command(Verb::Estop, &big, "").unwrap().0,
        Command::Estop
    );
    assert_eq!(
        command_reply_format(Some(Verb::Estop), Some("xml"), Some(Format::MsgPack)),
        Ok(Format::Json)
    );
    assert_eq!(
        command_reply_format(Some(Verb::Estop), Some("msgpack"), Some(Format::Json)),
        Ok(Format::MsgPack)
    );
    // The same junk stays refused on every other verb.
    for verb in [Verb::Abort, Verb::Reset, Verb::Release] {
        let e = decode_command(verb, b"null", JSON_ENCODING).unwrap_err();
        assert_eq!(e.code, RejectCode::MalformedPayload, "{verb:?}");
        let e = decode_command(verb, br#"{"speed": 3}"#, JSON_ENCODING).unwrap_err();
        assert_eq!(e.code, RejectCode::UnknownField, "{verb:?}");
        assert!(
            command_reply_format(Some(verb), Some("xml"), None).is_err(),
            "{verb:?}"
        );
    }
}

#[test]
fn positional_payloads_are_refused_naming_why() {
    // Each of these would decode as a real drill through serde's positional fields.
    let json_array = b"[0.05, 1200]".to_vec();
    let mp_array = rmp_serde::to_vec(&(0.05, 1200.0)).unwrap();
    let mut int_keys = std::collections::BTreeMap::new();
    int_keys.insert(0u8, 0.05);
    int_keys.insert(1u8, 1200.0);
    let mp_int_keys = rmp_serde::to_vec(&int_keys).unwrap();
    assert!(decode_as::<DrillArgs>(&mp_int_keys, Format::MsgPack).is_ok());
    let cases = [
        (json_array, JSON_ENCODING, "sequence"),
        (mp_array.clone(), MSGPACK_ENCODING, "sequence"),
        (mp_int_keys, MSGPACK_ENCODING, "integer"),
    ];
    for (bytes, encoding, what) in cases {
        let e = decode_command(Verb::Drill, &bytes, encoding).unwrap_err();
        assert_eq!(e.code, RejectCode::MalformedPayload, "{}", e.reason);
        assert!(e.reason.contains("named fields"), "{}", e.reason);
        assert!(e.reason.contains(what), "{}", e.reason);
    }
    let e = decode_command(Verb::Cancel, &rmp_serde::to_vec(&(3,)).unwrap(), "").unwrap_err();
    assert!(e.reason.contains("named fields"), "{}", e.reason);
    let e = decode_command(Verb::Brace, &mp_array, "").unwrap_err();
    assert_eq!(e.code, RejectCode::MalformedPayload);
    // Arrays inside a named field are the contract, not positional input.
    let (c, _) = decode_command(
        Verb::Open,
        br#"{"side_angle_target_rad": [1.0, 1.0]}"#,
        JSON_ENCODING,
    )
    .unwrap();
    assert!(matches!(c, Command::Open(_)));
    // A syntax error is still reported as one, not as a shape.
    let e = decode_command(Verb::Drill, b"{not json", JSON_ENCODING).unwrap_err();
    assert!(!e.reason.contains("named fields"), "{}", e.reason);
}

#[test]
fn oversized_requests_are_refused_before_reading() {
    let at_limit = vec![b' '; MAX_REQUEST_PAYLOAD_BYTES];
    assert!(decode_command(Verb::Abort, &at_limit, JSON_ENCODING).is_ok());
    let mut junk = vec![b'{'; MAX_REQUEST_PAYLOAD_BYTES - 1];
    junk[1] = b'!';
    let e = decode_command(Verb::Drill, &junk, JSON_ENCODING).unwrap_err();
    assert_eq!(e.code, RejectCode::MalformedPayload, "{}", e.reason);
    let big = vec![b'{'; MAX_REQUEST_PAYLOAD_BYTES + 1];
    let e = decode_command(Verb::Drill, &big, JSON_ENCODING).unwrap_err();
    assert_eq!(e.code, RejectCode::PayloadTooLarge);
    assert!(e
        .reason
        .contains(&(MAX_REQUEST_PAYLOAD_BYTES + 1).to_string()));
    assert!(e.reason.contains(&MAX_REQUEST_PAYLOAD_BYTES.to_string()));
    assert!(check_request_size(MAX_REQUEST_PAYLOAD_BYTES).is_ok());
    let r = decode_request::<crate::wire::WorkspaceRequest>(&big, "");
    assert!(matches!(r, Err(CodecError::TooLarge { .. })));
}

#[test]
fn the_fleets_reports_decode_by_verb_with_the_same_rules() {
    use crate::fleet::{HolderArgs, ResupplyArgs, SimGrip, Supply};
    let holder = HolderArgs {
        holder_id: "d1".into(),
        load_fraction: 0.75,
        moved_m: 0.001,
        station_m: None,
    };
    let bytes = encode(&holder, Format::MsgPack).unwrap();
    let (r, f) = decode_verb(Verb::Holder, &bytes, MSGPACK_ENCODING).unwrap();
    assert_eq!((r, f), (VerbRequest::Holder(holder), Format::MsgPack));
    let (r, _) = decode_verb(
        Verb::Resupply,
        br#"{"by": "p1", "supplies": ["bit", "fluid"]}"#,
        JSON_ENCODING,
    )
    .unwrap();
    assert_eq!(
        r,
        VerbRequest::Resupply(ResupplyArgs {
            by: "p1".into(),
            supplies: vec![Supply::Bit, Supply::Fluid],
        })
    );
    let e = decode_verb(Verb::Holder, br#"{"holder_id": "d1"}"#, JSON_ENCODING).unwrap_err();
    assert_eq!(e.code, RejectCode::MalformedPayload);
    assert!(e.reason.contains("load_fraction"), "{}", e.reason);
    let e = decode_verb(
        Verb::Holder,
        br#"{"holder_id": "d1", "load_fraction": 1, "grip": 1}"#,
        JSON_ENCODING,
    )
    .unwrap_err();
    assert_eq!(e.code, RejectCode::UnknownField);
    let array = rmp_serde::to_vec(&("p1", ["bit"])).unwrap();
    let e = decode_verb(Verb::Resupply, &array, MSGPACK_ENCODING).unwrap_err();
    assert_eq!(e.code, RejectCode::MalformedPayload);
    // They are not controller commands.
    let e = decode_command(Verb::Holder, &bytes, MSGPACK_ENCODING).unwrap_err();
    assert_eq!(e.code, RejectCode::UnknownVerb);
    // A world grip in MessagePack, and a field its action does not take.
    let ease = SimGrip::Ease { load_fraction: 0.5 };
    let bytes = encode(&ease, Format::MsgPack).unwrap();
    assert_eq!(
        decode_request_as::<SimGrip>(&bytes, Format::MsgPack),
        Ok(ease)
    );
    let e = decode_request_as::<SimGrip>(
        br#"{"action": "release", "load_fraction": 0}"#,
        Format::Json,
    )
    .unwrap_err();
    assert!(matches!(e, CodecError::UnknownField(_)), "{e}");
}
