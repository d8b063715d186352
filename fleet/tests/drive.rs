//! The kinematic drive: it arrives without overshooting, within its speed limit, and drains
//! its battery by the metre.

use proptest::prelude::*;
use stinger_fleet::drive::{Drive, DriveSpec, DriveStep};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn arrives_without_overshoot_within_the_speed_limit(
        from in 0.0f64..200.0,
        to in 0.0f64..200.0,
        speed in 0.05f64..3.0,
        accel in prop_oneof![Just(0.0), 0.05f64..5.0],
        dt in 0.01f64..0.5,
    ) {
        let spec = DriveSpec { max_speed_mps: speed, accel_mps2: accel, ..DriveSpec::default() };
        let mut d = Drive::new(spec, from);
        d.go_to(to);
        let (lo, hi) = (from.min(to), from.max(to));
        // Time to cover the distance at top speed, plus the ramps, with room for the step.
        let bound = (hi - lo) / speed + if accel > 0.0 { 2.0 * speed / accel } else { 0.0 } + 2.0 * dt + 1.0;
        let mut t = 0.0;
        loop {
            let step = d.step(dt, false);
            t += dt;
            prop_assert!(d.station_m >= lo - 1e-9 && d.station_m <= hi + 1e-9, "overshoot to {}", d.station_m);
            prop_assert!(d.speed_mps.abs() <= speed + 1e-9);
            if step == DriveStep::Arrived {
                break;
            }
            prop_assert!(t <= bound * 1.5 + 10.0, "not there after {} s (bound {})", t, bound);
        }
        prop_assert_eq!(d.station_m, to);
        prop_assert_eq!(d.speed_mps, 0.0);
        let drained = spec.battery_wh - d.battery_wh;
        prop_assert!((drained - spec.drain_wh_per_m * (hi - lo)).abs() < 1e-6 * (1.0 + hi - lo), "{}", drained);
    }
}

#[test]
fn an_empty_battery_stops_the_drive_and_the_depot_charges_it() {
    let spec = DriveSpec {
        battery_wh: 1.0,
        drain_wh_per_m: 0.5,
        ..DriveSpec::default()
    };
    let mut d = Drive::new(spec, 0.0);
    d.go_to(10.0);
    let mut last = DriveStep::Moving;
    for _ in 0..1000 {
        last = d.step(0.1, false);
        if last != DriveStep::Moving {
            break;
        }
    }
    assert_eq!(last, DriveStep::BatteryEmpty);
    assert!((d.station_m - 2.0).abs() < 0.1, "{}", d.station_m);
    assert_eq!(d.target_m, None);
    d.step(3600.0, true);
    assert_eq!(d.battery_wh, 1.0, "a full charge, no more");
}

fn braced(stinger: &str, station_m: f64) -> stinger_proto::zone::braced::Block {
    stinger_proto::zone::braced::Block {
        stinger: stinger.into(),
        station_m,
        unconfirmed: false,
    }
}

/// Steps until the drive ends, at most `max_steps`.
fn run(d: &mut Drive, max_steps: usize) -> DriveStep {
    for _ in 0..max_steps {
        match d.step(0.1, false) {
            DriveStep::Moving => {}
            end => return end,
        }
    }
    DriveStep::Moving
}

#[test]
fn a_drive_past_a_braced_stinger_does_not_start_and_says_which() {
    let mut d = Drive::new(DriveSpec::default(), 23.9);
    d.set_braced(vec![braced("s3", 23.5)]);
    d.go_to(21.9);
    assert_eq!(d.target_m, None, "it does not move");
    match d.step(0.1, false) {
        DriveStep::NoWay(why) => assert!(why.contains("stinger/s3 is braced at 23.50 m"), "{why}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(d.station_m, 23.9);
    // To the Stinger itself (a deployer that grips it) and away on its own side: allowed.
    d.go_to(23.5);
    assert_eq!(run(&mut d, 100), DriveStep::Arrived);
    d.go_to(30.0);
    assert_eq!(run(&mut d, 1000), DriveStep::Arrived);
}

#[test]
fn a_stinger_braced_on_the_way_stops_a_moving_robot_short_of_it() {
    let mut d = Drive::new(DriveSpec::default(), 0.0);
    d.go_to(30.0);
    for _ in 0..50 {
        assert_eq!(d.step(0.1, false), DriveStep::Moving);
    }
    let at = d.station_m;
    assert!(at < 10.0, "{at}");
    d.set_braced(vec![braced("s1", 12.0)]);
    assert!(matches!(d.step(0.1, false), DriveStep::NoWay(w) if w.contains("stinger/s1")));
    assert_eq!((d.station_m, d.speed_mps, d.target_m), (at, 0.0, None));
    // Once its legs are in, the way is free.
    d.set_braced(Vec::new());
    d.go_to(30.0);
    assert_eq!(run(&mut d, 2000), DriveStep::Arrived);
    assert_eq!(d.station_m, 30.0);
}
