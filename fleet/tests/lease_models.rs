//! Zone leases in the fleet robots' models (`docs/fleet.md`, "Zone leases"): a deployer that
//! reserves zones does not move before its whole way is granted, lets go the zones behind it,
//! keeps the one it stands in, fails a drive whose way is refused with the holder's words, and
//! lets go a grant that comes after it gave the drive up. The support robot drives by the same
//! rule.

use stinger_fleet::deployer::{Deployer, DeployerCommand, DeployerConfig, GotoArgs};
use stinger_fleet::mine::koutzi_sample;
use stinger_fleet::robot::RobotOutcome;
use stinger_fleet::support::{StingerNeeds, Support, SupportConfig};
use stinger_proto::fleet::{Need, Supply};
use stinger_proto::mission::GoalId;
use stinger_proto::wire::GoalState;
use stinger_proto::zone::lease::{LeaseAnswer, LeaseRequest};

const DT: f64 = 0.1;

/// The sample mine: depot 0-5 m, zone-0 5-12 m, bay-15 12-18 m, zone-1 18-39 m, bay-42
/// 39-45 m, zone-2 45-70 m.
fn deployer() -> Deployer {
    Deployer::new("d1", DeployerConfig::default(), koutzi_sample().unwrap()).reserving_zones(60.0)
}

fn goto(d: &mut Deployer, station_m: f64) -> GoalId {
    d.command(DeployerCommand::Goto(GotoArgs { station_m }), None, None)
        .unwrap()
        .unwrap()
}

fn claim_of(requests: &[LeaseRequest]) -> (u64, Vec<String>) {
    match requests {
        [LeaseRequest::Claim { token, zones, .. }] => (*token, zones.clone()),
        other => panic!("one claim expected, got {other:?}"),
    }
}

fn outcome(d: &Deployer, g: GoalId) -> Option<RobotOutcome> {
    d.status()
        .goal
        .filter(|x| x.goal_id == g && x.state != GoalState::Active)
        .and_then(|x| x.outcome)
}

#[test]
fn a_deployer_waits_for_its_whole_way_then_lets_go_what_it_leaves_behind() {
    let mut d = deployer();
    let g = goto(&mut d, 30.0);
    let (token, zones) = claim_of(&d.take_lease_requests());
    assert_eq!(zones, ["zone-0", "zone-1"]);
    for _ in 0..50 {
        d.step(DT);
    }
    let s = d.status();
    assert_eq!(s.station_m, 0.0, "it moved before its way was granted");
    assert!(s.waiting_for_way && s.zones_held.is_empty(), "{s:?}");
    d.lease_answer(&LeaseAnswer {
        token,
        result: Ok(()),
    });
    let mut released = Vec::new();
    for _ in 0..2000 {
        d.step(DT);
        for r in d.take_lease_requests() {
            match r {
                LeaseRequest::Release { zones } => released.extend(zones),
                claim => panic!("no claim on the way: {claim:?}"),
            }
        }
        if outcome(&d, g).is_some() {
            break;
        }
    }
    assert!(matches!(
        outcome(&d, g),
        Some(RobotOutcome::Succeeded { .. })
    ));
    let s = d.status();
    assert_eq!(s.station_m, 30.0);
    assert_eq!(released, ["zone-0"], "left behind in the bay at 12-18 m");
    assert_eq!(s.zones_held, ["zone-1"], "it stands in zone-1");
    assert!(!s.waiting_for_way);

    // Within its zone no claim; back to the depot it lets zone-1 go on the way.
    let g = goto(&mut d, 2.0);
    let (token, zones) = claim_of(&d.take_lease_requests());
    assert_eq!(zones, ["zone-0"], "zone-1 is held already");
    d.lease_answer(&LeaseAnswer {
        token,
        result: Ok(()),
    });
    for _ in 0..2000 {
        d.step(DT);
        if outcome(&d, g).is_some() {
            break;
        }
    }
    assert!(matches!(
        outcome(&d, g),
        Some(RobotOutcome::Succeeded { .. })
    ));
    assert!(
        d.status().zones_held.is_empty(),
        "at the depot it holds none"
    );
}

#[test]
fn a_refused_way_fails_the_drive_with_the_holders_words_and_nothing_moves() {
    let mut d = deployer();
    let g = goto(&mut d, 30.0);
    let (token, _) = claim_of(&d.take_lease_requests());
    d.lease_answer(&LeaseAnswer {
        token,
        result: Err("zone-1 held by support/u1 (waited 60 s)".into()),
    });
    d.step(DT);
    match outcome(&d, g) {
        Some(RobotOutcome::Failed { reason, .. }) => {
            assert_eq!(reason, "no way: zone-1 held by support/u1 (waited 60 s)")
        }
        other => panic!("{other:?}"),
    }
    let s = d.status();
    assert_eq!(s.station_m, 0.0);
    assert!(s.zones_held.is_empty() && !s.waiting_for_way, "{s:?}");
}

#[test]
fn a_grant_after_an_estop_is_let_go_and_the_robot_stays() {
    let mut d = deployer();
    let _ = goto(&mut d, 30.0);
    let (token, _) = claim_of(&d.take_lease_requests());
    d.command(DeployerCommand::Estop, None, None).unwrap();
    d.step(DT);
    d.lease_answer(&LeaseAnswer {
        token,
        result: Ok(()),
    });
    let released: Vec<String> = d
        .take_lease_requests()
        .into_iter()
        .flat_map(|r| match r {
            LeaseRequest::Release { zones } => zones,
            claim => panic!("{claim:?}"),
        })
        .collect();
    assert_eq!(released, ["zone-0", "zone-1"]);
    for _ in 0..50 {
        d.step(DT);
    }
    let s = d.status();
    assert_eq!(s.station_m, 0.0);
    assert!(s.zones_held.is_empty(), "{s:?}");
}

#[test]
fn a_support_robot_claims_its_way_as_the_deployer_does() {
    let mut u = Support::new("u1", SupportConfig::default(), koutzi_sample().unwrap())
        .reserving_zones(60.0);
    u.observe(StingerNeeds {
        stinger: "s1".into(),
        station_m: Some(50.0),
        needs: vec![Need {
            supply: Supply::Fluid,
            level: 0.1,
            threshold: 0.2,
        }],
    });
    let mut claim = None;
    for _ in 0..600 {
        u.step(DT);
        let requests = u.take_lease_requests();
        if !requests.is_empty() {
            claim = Some(claim_of(&requests));
            break;
        }
    }
    let (_, zones) = claim.expect("it asks for its way to s1");
    assert!(zones.ends_with(&["zone-2".to_string()]), "{zones:?}");
    let at = u.status().station_m;
    for _ in 0..50 {
        u.step(DT);
    }
    assert_eq!(
        u.status().station_m,
        at,
        "it moved before its way was granted"
    );
    assert!(u.status().waiting_for_way);
}

#[test]
fn the_report_check_finds_a_robot_in_a_lane_without_its_lease() {
    use stinger_fleet::traffic::check::{unleased_of, Tracks};
    use stinger_fleet::traffic::sim::{HoldSpan, TrackPoint};
    let drift = koutzi_sample().unwrap().drift();
    let point = |time_s: f64, station_m: f64| TrackPoint {
        time_s,
        station_m,
        place: drift.name_of(drift.place_of(station_m)).to_string(),
    };
    let lease = |robot: &str, zone: &str, from_s: f64, to_s: f64| HoldSpan {
        robot: robot.into(),
        resource: zone.into(),
        from_s,
        to_s,
    };
    let mut tracks = Tracks::new();
    // d1 holds zone-0 and zone-1 from 10 s, lets zone-0 go at 30 s in bay-15, and is back
    // in zone-0 at 50 s without it; u1 reserves nothing and is not judged.
    tracks.insert(
        "d1".into(),
        vec![
            point(0.0, 0.0),
            point(12.0, 8.0),
            point(30.0, 15.0),
            point(40.0, 25.0),
            point(50.0, 8.0),
        ],
    );
    tracks.insert("u1".into(), vec![point(0.0, 0.0), point(20.0, 8.0)]);
    let leases = [
        lease("d1", "zone-0", 10.0, 30.0),
        lease("d1", "zone-1", 10.0, 45.0),
    ];
    let found = unleased_of(&tracks, &leases, &drift);
    assert_eq!(
        found,
        ["d1 at 8.0 m in zone-0 at 50.00 s without its lease"]
    );
    assert!(
        unleased_of(&tracks, &[], &drift).is_empty(),
        "nobody reserves"
    );
}
