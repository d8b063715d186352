//! The traffic simulation of a campaign: far sites first, nobody in another's lane or past a
//! braced Stinger, waits with their reasons, an order that shuts a site off reported, not hung.

use std::collections::BTreeMap;

use stinger_fleet::campaign::of_mine::sites_of;
use stinger_fleet::campaign::Assignment;
use stinger_fleet::mine::koutzi_sample;
use stinger_fleet::mine_gen::generate;
use stinger_fleet::traffic::check::{passed_braced, shared_lanes};
use stinger_fleet::traffic::sim::{
    simulate, BlockSpan, Mode, SimError, SimFleet, SimReport, SimSpec, SimTimes, SiteEnd,
    TrackPoint,
};

fn ids(prefix: &str, n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("{prefix}{i}")).collect()
}

fn sample_fleet(stingers: usize, deployers: usize, support: usize) -> SimFleet {
    let mine = koutzi_sample().unwrap();
    SimFleet {
        stingers: ids("s", stingers),
        deployers: ids("d", deployers),
        support: ids("u", support),
        sites: sites_of(&mine),
        assignment: Assignment::Auto,
    }
}

fn run(fleet: &SimFleet, mode: Mode) -> SimReport {
    let mine = koutzi_sample().unwrap();
    let spec = SimSpec {
        mode,
        ..SimSpec::default()
    };
    simulate(&mine, fleet, &spec).unwrap()
}

#[test]
fn the_sample_campaign_drills_far_sites_first_and_keeps_the_rules() {
    let mine = koutzi_sample().unwrap();
    let drift = mine.drift();
    let r = run(&sample_fleet(2, 1, 1), Mode::Traffic);
    assert!(r.deadlock.is_empty(), "{:?}", r.deadlock);
    assert!(
        r.sites.iter().all(|s| s.outcome == SiteEnd::Drilled),
        "{:?}",
        r.sites
    );
    // Set down farthest first: 61, 50.5, 23.5, 8.5, 5.5 m.
    let mut placed: Vec<(f64, f64)> = r
        .sites
        .iter()
        .map(|s| (s.placed_s.unwrap(), s.station_m))
        .collect();
    placed.sort_by(|a, b| a.0.total_cmp(&b.0));
    let order: Vec<f64> = placed.iter().map(|p| p.1).collect();
    assert_eq!(order, [61.0, 50.5, 23.5, 8.5, 5.5]);
    assert_eq!(shared_lanes(&r, &drift), Vec::<String>::new());
    assert_eq!(passed_braced(&r), Vec::<String>::new());
    // Needs were raised (every second site of a Stinger) and the reachable ones served.
    assert!(!r.needs.is_empty());
    for n in &r.needs {
        assert!(n.served.is_some() || n.unserved.is_some(), "{n:?}");
    }
    // The two Stingers end braced at their last sites.
    assert_eq!(r.blocks.iter().filter(|b| b.to_s.is_none()).count(), 2);
    // Reservations are in the output: every zone the deployer drove through, held.
    assert!(r
        .holds
        .iter()
        .any(|h| h.robot == "d1" && h.resource == "zone-0"));
    // The report says it all: checked again from its JSON, the same answers.
    let json = serde_json::to_string(&r).unwrap();
    let back: SimReport = serde_json::from_str(&json).unwrap();
    assert_eq!(back, r);
    assert!(shared_lanes(&back, &drift).is_empty() && passed_braced(&back).is_empty());
    let free = run(&sample_fleet(2, 1, 1), Mode::Free);
    assert!(
        free.end_s <= r.end_s + 1e-9,
        "free {} traffic {}",
        free.end_s,
        r.end_s
    );
}

#[test]
fn a_support_robot_waits_for_a_deployers_zone_and_says_why() {
    // A generated drift of 208 m, 7 sites, one Stinger, two deployers, one support robot.
    let mine = generate(4, 7, 208.0).unwrap();
    let drift = mine.drift();
    let fleet = SimFleet {
        stingers: ids("s", 1),
        deployers: ids("d", 2),
        support: ids("u", 1),
        sites: sites_of(&mine),
        assignment: Assignment::Auto,
    };
    let r = simulate(&mine, &fleet, &SimSpec::default()).unwrap();
    assert!(r.deadlock.is_empty(), "{:?}", r.deadlock);
    assert!(r.sites.iter().all(|s| s.outcome == SiteEnd::Drilled));
    assert!(!r.waits.is_empty(), "the support robot waits for the lane");
    for w in &r.waits {
        assert!(w.to_s > w.from_s);
        assert!(w.reason.contains("held by d"), "{w:?}");
    }
    assert!(r.waited_s()["u1"] > 0.0);
    assert_eq!(shared_lanes(&r, &drift), Vec::<String>::new());
    assert_eq!(passed_braced(&r), Vec::<String>::new());
    // Every need raised was served (the Stinger it concerns is the nearest braced one).
    assert!(r.needs.iter().all(|n| n.served.is_some()), "{:?}", r.needs);
}

#[test]
fn without_traffic_robots_share_lanes_and_pass_braced_stingers() {
    // The checks see what the rules prevent: the same campaigns without them break both.
    let (mut lanes, mut passed) = (0, 0);
    for seed in 0..20 {
        let mine = generate(seed, 8, 150.0).unwrap();
        let drift = mine.drift();
        let fleet = SimFleet {
            stingers: ids("s", 3),
            deployers: ids("d", 2),
            support: ids("u", 1),
            sites: sites_of(&mine),
            assignment: Assignment::Auto,
        };
        let free = simulate(
            &mine,
            &fleet,
            &SimSpec {
                mode: Mode::Free,
                ..SimSpec::default()
            },
        )
        .unwrap();
        lanes += shared_lanes(&free, &drift).len();
        passed += passed_braced(&free).len();
        let traffic = simulate(&mine, &fleet, &SimSpec::default()).unwrap();
        assert!(shared_lanes(&traffic, &drift).is_empty() && passed_braced(&traffic).is_empty());
    }
    assert!(
        lanes > 0 && passed > 0,
        "free: {lanes} shared lanes, {passed} passings"
    );
}

#[test]
fn an_explicit_order_that_shuts_a_site_off_ends_with_the_reason_not_a_hang() {
    // s1 drills the far site and then a near one; s2 drills the middle one and nothing else,
    // so s1 is shut in behind s2 for good.
    let mut table = BTreeMap::new();
    table.insert(
        "s1".to_string(),
        vec!["x061".to_string(), "x008".to_string()],
    );
    table.insert("s2".to_string(), vec!["x023".to_string()]);
    let mut fleet = sample_fleet(2, 1, 0);
    fleet
        .sites
        .retain(|s| ["x061", "x008", "x023"].contains(&s.id.as_str()));
    fleet.assignment = Assignment::Explicit(table);
    let r = run(&fleet, Mode::Traffic);
    assert!(r.deadlock.is_empty(), "{:?}", r.deadlock);
    let by: BTreeMap<&str, &SiteEnd> = r
        .sites
        .iter()
        .map(|s| (s.site.as_str(), &s.outcome))
        .collect();
    assert_eq!(by["x061"], &SiteEnd::Drilled);
    assert_eq!(by["x023"], &SiteEnd::Drilled);
    match by["x008"] {
        SiteEnd::NotReached { reason } => assert!(reason.contains("behind s2"), "{reason}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(passed_braced(&r), Vec::<String>::new());
}

#[test]
fn the_checks_see_a_shared_lane_and_a_passed_stinger() {
    let mine = koutzi_sample().unwrap();
    let drift = mine.drift();
    let p = |t: f64, s: f64, place: &str| TrackPoint {
        time_s: t,
        station_m: s,
        place: place.into(),
    };
    let mut r = run(&sample_fleet(1, 1, 0), Mode::Traffic);
    r.tracks.clear();
    r.tracks.insert(
        "a".into(),
        vec![
            p(0.0, 0.0, "depot"),
            p(10.0, 5.0, "zone-0"),
            p(30.0, 14.0, "bay-15"),
        ],
    );
    r.tracks.insert("b".into(), vec![p(0.0, 11.0, "zone-0")]);
    r.blocks = vec![BlockSpan {
        stinger: "s9".into(),
        station_m: 8.0,
        from_s: 5.0,
        to_s: Some(100.0),
    }];
    r.end_s = 40.0;
    let lanes = shared_lanes(&r, &drift);
    assert_eq!(lanes.len(), 1, "{lanes:?}");
    assert!(lanes[0].contains("zone-0"), "{lanes:?}");
    let passed = passed_braced(&r);
    assert_eq!(passed.len(), 1, "{passed:?}");
    assert!(passed[0].starts_with("a drove 5.0 to 14.0"), "{passed:?}");
}

#[test]
fn the_shipped_campaign_files_simulate_on_their_mines() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns");
    for name in ["koutzi-sample.toml", "koutzi-two-arms.toml"] {
        let path = dir.join(name);
        let file = stinger_fleet::campaign::CampaignFile::from_file(&path).unwrap();
        let mine = stinger_fleet::mine::Mine::load(&file.mine_path(&path)).unwrap();
        let campaign = file.resolve(&path, &sites_of(&mine)).unwrap();
        let fleet = SimFleet::of_campaign(&campaign);
        let r = simulate(&mine, &fleet, &SimSpec::default()).unwrap();
        assert!(r.deadlock.is_empty(), "{name}: {:?}", r.deadlock);
        assert!(
            r.sites.iter().all(|s| s.outcome == SiteEnd::Drilled),
            "{name}: {:?}",
            r.sites
        );
        let drift = mine.drift();
        assert!(
            shared_lanes(&r, &drift).is_empty() && passed_braced(&r).is_empty(),
            "{name}"
        );
    }
    // The sample's drift as docs/fleet.md draws it.
    let drift = koutzi_sample().unwrap().drift();
    let mut cut: Vec<(String, f64, f64)> = drift
        .refuges
        .iter()
        .map(|r| (r.name.clone(), r.from_m, r.to_m))
        .collect();
    cut.extend(
        drift
            .zones
            .iter()
            .map(|z| (z.name.clone(), z.from_m, z.to_m)),
    );
    cut.sort_by(|a, b| a.1.total_cmp(&b.1));
    let names: Vec<String> = cut
        .iter()
        .map(|c| format!("{} {}-{}", c.0, c.1, c.2))
        .collect();
    assert_eq!(
        names,
        [
            "depot 0-5",
            "zone-0 5-12",
            "bay-15 12-18",
            "zone-1 18-39",
            "bay-42 39-45",
            "zone-2 45-70"
        ]
    );
}

#[test]
fn a_bad_simulation_input_is_refused_naming_the_field() {
    let mine = koutzi_sample().unwrap();
    let fleet = sample_fleet(1, 1, 0);
    let cases: Vec<(SimSpec, &str)> = vec![
        (
            SimSpec {
                standoff_m: 0.0,
                ..SimSpec::default()
            },
            "standoff_m",
        ),
        (
            SimSpec {
                spacing_m: f64::NAN,
                ..SimSpec::default()
            },
            "spacing_m",
        ),
        (
            SimSpec {
                times: SimTimes {
                    drill_s: -1.0,
                    ..SimTimes::default()
                },
                ..SimSpec::default()
            },
            "times.drill_s",
        ),
        (
            SimSpec {
                drive: stinger_fleet::drive::DriveSpec {
                    max_speed_mps: 0.0,
                    ..Default::default()
                },
                ..SimSpec::default()
            },
            "max_speed_mps",
        ),
    ];
    for (spec, field) in cases {
        let e = simulate(&mine, &fleet, &spec).unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
    }
    let mut far = fleet.clone();
    far.sites[0].station_m = 500.0;
    let e = simulate(&mine, &far, &SimSpec::default()).unwrap_err();
    assert!(e.to_string().contains("sites[0].station_m"), "{e}");
    let none = SimFleet {
        deployers: vec![],
        ..fleet
    };
    assert!(simulate(&mine, &none, &SimSpec::default())
        .unwrap_err()
        .to_string()
        .contains("deployer"));
    let spec = SimSpec {
        max_events: 3,
        ..SimSpec::default()
    };
    assert!(matches!(
        simulate(&mine, &sample_fleet(1, 1, 0), &spec),
        Err(SimError::TooLong(3))
    ));
}
