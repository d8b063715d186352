use super::*;

fn order(from_m: f64, to_m: f64, margin_m: f64) -> ZoneOrder {
    ZoneOrder {
        by: "shift-boss".into(),
        from_m,
        to_m,
        margin_m,
    }
}

fn clear() -> ZoneOrder {
    order(0.0, 0.0, 0.0)
}

#[test]
fn keys_round_trip_and_strangers_are_refused() {
    let key = zone_key("mine/a", "zone-2", ZoneAction::Stop);
    assert_eq!(key, "mine/a/zone/zone-2/stop");
    assert_eq!(
        parse_zone_key("mine/a", &key).unwrap(),
        ("zone-2", ZoneAction::Stop)
    );
    assert_eq!(
        parse_zone_key("fleet", "fleet/zone/z/clear").unwrap().1,
        ZoneAction::Clear
    );
    for bad in [
        "fleet/zone/z/open",
        "fleet/zone/z",
        "other/zone/z/stop",
        "fleet/zone/*/stop",
        "fleet/stinger/s1/cmd/estop",
    ] {
        assert!(parse_zone_key("fleet", bad).is_err(), "{bad}");
    }
}

#[test]
fn a_bad_order_is_refused_naming_its_field_and_changes_nothing() {
    let mut fences = ZoneFences::default();
    for (o, field) in [
        (order(f64::NAN, 10.0, 0.0), "from_m"),
        (order(10.0, 5.0, 0.0), "to_m"),
        (order(0.0, f64::INFINITY, 0.0), "to_m"),
        (order(0.0, 10.0, -1.0), "margin_m"),
        (order(0.0, 10.0, 1e3), "margin_m"),
        (
            ZoneOrder {
                by: String::new(),
                ..order(0.0, 1.0, 0.0)
            },
            "by",
        ),
        (
            ZoneOrder {
                by: "x\n".into(),
                ..order(0.0, 1.0, 0.0)
            },
            "by",
        ),
    ] {
        let e = fences
            .apply("stinger/s1", "z", ZoneAction::Stop, &o, Some(5.0))
            .unwrap_err();
        assert_eq!(e.code, RejectCode::OutOfRange);
        assert!(e.reason.starts_with(field), "{field}: {}", e.reason);
    }
    assert!(fences.fences().is_empty());
}

#[test]
fn a_stop_holds_the_robots_in_the_zone_and_its_margin_and_only_them() {
    let o = order(10.0, 20.0, 1.5);
    for (station, held) in [
        (Some(9.0), true),
        (Some(8.4), false),
        (Some(15.0), true),
        (Some(21.5), true),
        (Some(21.6), false),
        (None, true),
        (Some(f64::NAN), true),
    ] {
        let mut fences = ZoneFences::default();
        let change = fences
            .apply("deployer/d1", "zone-1", ZoneAction::Stop, &o, station)
            .unwrap();
        assert_eq!(change.stop_now, held, "{station:?}");
        assert_eq!(change.answer.stopped, held, "{station:?}");
        // Held or not, the robot keeps the fence: it is held when it arrives.
        assert_eq!(fences.fences().len(), 1);
        assert_eq!(
            fences.holding(Some(12.0)).map(|f| f.zone.as_str()),
            Some("zone-1")
        );
    }
}

#[test]
fn reset_is_refused_until_every_zone_holding_the_robot_is_cleared() {
    let mut fences = ZoneFences::default();
    let at = Some(15.0);
    let first = fences
        .apply(
            "stinger/s1",
            "zone-1",
            ZoneAction::Stop,
            &order(10.0, 20.0, 0.0),
            at,
        )
        .unwrap();
    assert!(first.stop_now);
    // A second, overlapping zone: already stopped, so no new stop.
    let second = fences
        .apply(
            "stinger/s1",
            "zone-2",
            ZoneAction::Stop,
            &order(14.0, 30.0, 0.0),
            at,
        )
        .unwrap();
    assert!(!second.stop_now && second.answer.stopped);
    let e = fences.refusal("reset", at).unwrap();
    assert_eq!(e.code, RejectCode::ZoneStopped);
    assert!(
        e.reason.contains("zone-1") && e.reason.contains("shift-boss"),
        "{}",
        e.reason
    );

    let c = fences
        .apply("stinger/s1", "zone-1", ZoneAction::Clear, &clear(), at)
        .unwrap();
    assert!(c.answer.stopped, "zone-2 still holds it");
    assert_eq!(c.answer.stopped_by_zone.as_deref(), Some("zone-2"));
    assert!(fences.refusal("reset", at).is_some());

    let c = fences
        .apply("stinger/s1", "zone-2", ZoneAction::Clear, &clear(), at)
        .unwrap();
    assert!(!c.answer.stopped && !c.stop_now);
    assert!(
        c.answer.note.contains("reset the robot"),
        "{}",
        c.answer.note
    );
    assert!(fences.refusal("reset", at).is_none());
    assert!(fences.fences().is_empty());
    // A clear for a robot no zone was stopping does not ask for a reset.
    let c = fences
        .apply("stinger/s1", "zone-2", ZoneAction::Clear, &clear(), at)
        .unwrap();
    assert!(
        c.answer.note.contains("no zone was stopping"),
        "{}",
        c.answer.note
    );
}

#[test]
fn a_stop_sent_again_replaces_the_fence_and_fences_are_bounded() {
    let mut fences = ZoneFences::default();
    fences
        .apply(
            "s",
            "z",
            ZoneAction::Stop,
            &order(0.0, 10.0, 0.0),
            Some(50.0),
        )
        .unwrap();
    fences
        .apply(
            "s",
            "z",
            ZoneAction::Stop,
            &order(40.0, 60.0, 0.0),
            Some(50.0),
        )
        .unwrap();
    assert_eq!(fences.fences().len(), 1);
    assert!(fences.holding(Some(50.0)).is_some());
    for i in 1..MAX_FENCES {
        fences
            .apply(
                "s",
                &format!("z{i}"),
                ZoneAction::Stop,
                &order(0.0, 1.0, 0.0),
                Some(50.0),
            )
            .unwrap();
    }
    let e = fences
        .apply(
            "s",
            "one-more",
            ZoneAction::Stop,
            &order(0.0, 1.0, 0.0),
            Some(50.0),
        )
        .unwrap_err();
    assert!(e.reason.contains("clear one first"), "{}", e.reason);
    assert_eq!(fences.fences().len(), MAX_FENCES);
}

#[test]
fn fences_heard_from_peers_merge_to_the_widest_per_zone() {
    let f = |zone: &str, from_m: f64, to_m: f64| Fence {
        zone: zone.into(),
        by: "boss".into(),
        from_m,
        to_m,
    };
    let merged = merge_fences([f("z1", 10.0, 20.0), f("z2", 40.0, 50.0), f("z1", 8.0, 18.0)]);
    assert_eq!(merged, vec![f("z1", 8.0, 20.0), f("z2", 40.0, 50.0)]);
    // Applied as an order, a learned fence holds exactly its extent.
    let mut fences = ZoneFences::default();
    let order = merged[0].as_order();
    let change = fences
        .apply("stinger/s2", "z1", ZoneAction::Stop, &order, Some(8.0))
        .unwrap();
    assert!(change.stop_now);
    assert_eq!(fences.fences()[0], merged[0]);
    assert!(fences.holding(Some(7.9)).is_none());
    let many = (0..MAX_FENCES + 5).map(|k| f(&format!("z{k}"), 0.0, 1.0));
    assert_eq!(merge_fences(many).len(), MAX_FENCES);
}
