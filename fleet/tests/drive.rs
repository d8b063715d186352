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
