//! Zones between refuges, the reservation table (whole grants or none), the move rule (the way
//! and a way back to a refuge held before moving, never across a braced Stinger), the queue.

use stinger_fleet::mine::{Mine, MineError};
use stinger_fleet::traffic::rules::{crossing, plan_move, Block, Queue, Refusal, Stop};
use stinger_fleet::traffic::table::{Claim, Reservations, WaitReason};
use stinger_fleet::traffic::zones::{Drift, Place};

const SQUARE: &str = "points_m = [[-0.8, 0.0], [0.8, 0.0], [0.8, 1.8], [-0.8, 1.8]]";

/// 100 m, the depot at 0 (0 to 5 m), bays at 30 (27 to 33) and 60 (57 to 63), one place each.
fn drift() -> Drift {
    let text = format!(
        "name = \"m\"\nlength_m = 100\n[[sections]]\nstation_m = 0\n{SQUARE}\n\
         [[layout.bays]]\nstation_m = 30\n[[layout.bays]]\nstation_m = 60\n"
    );
    let mine = Mine::from_toml_str(&text, &|f| {
        Err(MineError::Input(stinger_sim::input::InputFileError::Io {
            path: f.into(),
            reason: "none".into(),
        }))
    })
    .unwrap();
    mine.drift()
}

#[test]
fn the_drift_is_cut_into_zones_between_its_refuges() {
    let d = drift();
    let refuges: Vec<(&str, f64, f64)> = d
        .refuges
        .iter()
        .map(|r| (r.name.as_str(), r.from_m, r.to_m))
        .collect();
    assert_eq!(
        refuges,
        [
            ("depot", 0.0, 5.0),
            ("bay-30", 27.0, 33.0),
            ("bay-60", 57.0, 63.0)
        ]
    );
    let zones: Vec<(&str, f64, f64)> = d
        .zones
        .iter()
        .map(|z| (z.name.as_str(), z.from_m, z.to_m))
        .collect();
    assert_eq!(
        zones,
        [
            ("zone-0", 5.0, 27.0),
            ("zone-1", 33.0, 57.0),
            ("zone-2", 63.0, 100.0)
        ]
    );
    assert_eq!(d.depot, 0);
    assert_eq!(d.place_of(0.0), Place::Refuge(0));
    assert_eq!(d.place_of(10.0), Place::Zone(0));
    assert_eq!(
        d.place_of(27.0),
        Place::Refuge(1),
        "a refuge's ends are its own"
    );
    assert_eq!(d.place_of(100.0), Place::Zone(2));
    assert_eq!(d.zones_between(0.0, 45.0), [0, 1]);
    assert_eq!(d.zones_between(45.0, 0.0), [0, 1]);
    assert_eq!(
        d.zones_between(33.0, 20.0),
        [0],
        "leaving a refuge by its far end"
    );
    assert_eq!(d.zones_between(45.0, 45.0), [1], "standing in a lane");
    assert!(
        d.zones_between(30.0, 30.0).is_empty(),
        "standing in a refuge"
    );
    assert_eq!(d.refuges_towards_depot(50.0), [1, 0]);
    assert_eq!(d.refuges_towards_depot(20.0), [0]);
    assert_eq!(d.towards_depot(50.0, 1.0), 49.0);
    assert!(
        d.at_or_beyond(50.0, 50.0) && d.at_or_beyond(50.0, 70.0) && !d.at_or_beyond(50.0, 49.0)
    );
}

#[test]
fn work_in_a_lane_holds_the_way_there_and_back_to_the_nearest_refuge_towards_the_depot() {
    let d = drift();
    let mut t = Reservations::new(&d);
    let p = plan_move(&d, &t, "d1", 0.0, Stop::Work(45.0), &[]).unwrap();
    assert_eq!(
        p.claim,
        Claim {
            zones: vec![0, 1],
            slot: Some(1)
        }
    );
    assert_eq!(
        p.keep,
        [1],
        "it keeps zone-1 (where it works and its way to bay-30)"
    );
    assert_eq!(p.refuge, 1);
    t.grant("d1", &p.claim).unwrap();
    // Another robot wanting zone-0 waits, naming the holder; the table is unchanged.
    let before = t.clone();
    match plan_move(&d, &t, "u1", 0.0, Stop::Work(20.0), &[]) {
        Err(Refusal::Wait(WaitReason::ZoneHeld { zone, by })) => {
            assert_eq!((zone.as_str(), by.as_str()), ("zone-0", "d1"))
        }
        other => panic!("{other:?}"),
    }
    assert!(t
        .grant(
            "u1",
            &Claim {
                zones: vec![0, 2],
                slot: None
            }
        )
        .is_err());
    assert_eq!(t, before, "a refused claim takes nothing");
    // d1 lets zone-0 go once past it: u1 may go, its refuge the depot (bay-30 is beyond 20 m).
    assert!(t.release_zone("d1", 0));
    assert!(!t.release_zone("u1", 1), "only the holder lets a zone go");
    let p = plan_move(&d, &t, "u1", 0.0, Stop::Work(20.0), &[]).unwrap();
    assert_eq!(
        p.claim,
        Claim {
            zones: vec![0],
            slot: Some(0)
        }
    );
    t.grant("u1", &p.claim).unwrap();
    assert_eq!(t.zone_holder(0), Some("u1"));
    assert_eq!(t.zones_of("d1"), [1]);
    assert_eq!(t.slots_of("d1"), [1]);
}

#[test]
fn a_full_bay_sends_the_refuge_further_towards_the_depot() {
    let d = drift();
    let mut t = Reservations::new(&d);
    t.grant(
        "r1",
        &Claim {
            zones: vec![],
            slot: Some(1),
        },
    )
    .unwrap();
    assert_eq!(t.slot_holders(1), ["r1"]);
    assert_eq!(
        t.obstacle(
            "x",
            &Claim {
                zones: vec![],
                slot: Some(1)
            }
        ),
        Some(WaitReason::RefugeFull {
            refuge: "bay-30".into()
        })
    );
    // Working at 45 m: bay-30 is full, so the way back runs to the depot (zones 1 and 0).
    let p = plan_move(&d, &t, "x", 0.0, Stop::Work(45.0), &[]).unwrap();
    assert_eq!((p.refuge, p.claim.slot), (0, Some(0)));
    assert_eq!(p.keep, [0, 1]);
    // Standing aside in a full bay waits for its place.
    match plan_move(&d, &t, "x", 0.0, Stop::Rest(1), &[]) {
        Err(Refusal::Wait(WaitReason::RefugeFull { refuge })) => assert_eq!(refuge, "bay-30"),
        other => panic!("{other:?}"),
    }
    assert!(t.release_slot("r1", 1));
    assert!(plan_move(&d, &t, "x", 0.0, Stop::Rest(1), &[]).is_ok());
    // The depot has room for any number.
    for i in 0..100 {
        t.grant(
            &format!("r{i}"),
            &Claim {
                zones: vec![],
                slot: Some(0),
            },
        )
        .unwrap();
    }
}

#[test]
fn no_route_crosses_a_braced_stinger_but_its_own_deployers_before_the_set_down() {
    let d = drift();
    let t = Reservations::new(&d);
    let braced = [Block {
        stinger: "s1".into(),
        station_m: 40.0,
        owner: None,
    }];
    match plan_move(&d, &t, "d1", 0.0, Stop::Work(50.0), &braced) {
        Err(Refusal::Blocked { stinger, station_m }) => {
            assert_eq!((stinger.as_str(), station_m), ("s1", 40.0))
        }
        other => panic!("{other:?}"),
    }
    // Up to it, beside it, is allowed; onto it (or from it across) is not.
    assert!(plan_move(&d, &t, "d1", 0.0, Stop::Work(39.0), &braced).is_ok());
    assert!(crossing(&braced, "d1", 0.0, 40.0).is_some());
    assert!(crossing(&braced, "d1", 41.0, 60.0).is_none());
    // A placement under way shuts the lane for everyone but the deployer placing it.
    let placing = [Block {
        stinger: "s2".into(),
        station_m: 40.0,
        owner: Some("d1".into()),
    }];
    assert!(plan_move(&d, &t, "d1", 0.0, Stop::Work(50.0), &placing).is_ok());
    assert!(matches!(
        plan_move(&d, &t, "u1", 0.0, Stop::Work(50.0), &placing),
        Err(Refusal::Blocked { .. })
    ));
    // Shut in beyond a braced Stinger (at 35 m): no refuge towards the depot is reachable, so
    // the way back runs to the nearest other, bay-60.
    let between = [Block {
        stinger: "s3".into(),
        station_m: 35.0,
        owner: None,
    }];
    let p = plan_move(&d, &t, "d1", 40.0, Stop::Work(50.0), &between).unwrap();
    assert_eq!((p.refuge, p.keep.as_slice()), (2, &[1][..]));
}

#[test]
fn the_queue_lets_the_oldest_request_for_a_zone_go_first_and_place_waits_hold_nobody() {
    let d = drift();
    let mut q = Queue::default();
    q.wait("a", 1.0, vec![1], false);
    q.wait("b", 2.0, vec![0], false);
    assert_eq!(q.ahead("b", &d, &[0]), None, "nobody older wants zone-0");
    assert_eq!(
        q.ahead("c", &d, &[0, 1]),
        Some(WaitReason::Queued {
            behind: "a".into(),
            zone: "zone-1".into()
        })
    );
    assert_eq!(q.ahead("a", &d, &[1]), None, "its own request");
    q.wait("a", 5.0, vec![1, 2], true);
    assert_eq!(q.robots().collect::<Vec<_>>(), ["a", "b"], "kept its age");
    assert_eq!(
        q.ahead("c", &d, &[1]),
        None,
        "a place wait holds nobody back"
    );
    assert_eq!(q.done("a"), Some(1.0));
    assert_eq!(q.done("a"), None);
}
