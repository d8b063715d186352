//! Property tests of traffic over generated mines and campaigns (several Stingers, deployers
//! and support robots): no two robots in one zone's lane except in a refuge, nobody passing a
//! braced Stinger, every campaign finishing (no deadlock), within a stated factor of the same
//! schedule without traffic.

use std::collections::BTreeMap;

use proptest::prelude::*;
use stinger_fleet::campaign::of_mine::sites_of;
use stinger_fleet::campaign::Assignment;
use stinger_fleet::mine::Mine;
use stinger_fleet::mine_gen::generate;
use stinger_fleet::traffic::check::{passed_braced, shared_lanes};
use stinger_fleet::traffic::sim::{simulate, Mode, SimFleet, SimReport, SimSpec, SiteEnd};
use stinger_fleet::traffic::zones::{Drift, Place};

/// The stated bound: a campaign under traffic takes at most this many times the same
/// schedule's time without it, per Stinger (docs/fleet.md, "Traffic"; measured below): braced
/// Stingers stack up from the face, so a campaign loses at most its Stingers' parallelism, and
/// half as much again for the waits.
const MAX_FACTOR_PER_STINGER: f64 = 1.5;

fn ids(prefix: &str, n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("{prefix}{i}")).collect()
}

fn fleet(mine: &Mine, stingers: usize, deployers: usize, support: usize) -> SimFleet {
    SimFleet {
        stingers: ids("s", stingers),
        deployers: ids("d", deployers),
        support: ids("u", support),
        sites: sites_of(mine),
        assignment: Assignment::Auto,
    }
}

fn both(mine: &Mine, fleet: &SimFleet) -> (SimReport, SimReport) {
    let traffic = simulate(mine, fleet, &SimSpec::default()).unwrap();
    let free = simulate(
        mine,
        fleet,
        &SimSpec {
            mode: Mode::Free,
            ..SimSpec::default()
        },
    )
    .unwrap();
    (traffic, free)
}

fn rules_kept(mine: &Mine, r: &SimReport) -> Result<(), TestCaseError> {
    let drift = Drift::of_mine(mine);
    prop_assert!(r.deadlock.is_empty(), "deadlock: {:?}", r.deadlock);
    let lanes = shared_lanes(r, &drift);
    prop_assert!(lanes.is_empty(), "{:?}", lanes);
    let passed = passed_braced(r);
    prop_assert!(passed.is_empty(), "{:?}", passed);
    // Nobody waits in a lane: every wait is in a refuge.
    for w in &r.waits {
        prop_assert!(
            matches!(drift.place_of(w.station_m), Place::Refuge(_)),
            "{:?}",
            w
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn auto_campaigns_keep_the_rules_drill_every_site_and_stay_within_the_factor(
        seed in any::<u64>(),
        sites in 1usize..14,
        length in 30.0f64..400.0,
        stingers in 1usize..5,
        deployers in 1usize..4,
        support in 0usize..3,
        depot_at in prop_oneof![Just(0.0), 0.0f64..1.0],
    ) {
        let mut mine = generate(seed, sites, length).unwrap();
        // A depot inside the drift too, sites on both sides (kept off the bays).
        if depot_at > 0.0 {
            let mut file = mine.to_file();
            let at = (depot_at * length / 5.0).round() * 5.0 + 2.5;
            file.depot_station_m = at.min(length - 2.5);
            let mut layout = file.layout.take().unwrap();
            let depot = file.depot_station_m;
            layout.bays.retain(|b| (b.station_m - depot).abs() > 8.0);
            file.layout = Some(layout);
            mine = Mine::from_file(file, &|_| unreachable!()).unwrap();
        }
        let f = fleet(&mine, stingers, deployers, support);
        let (traffic, free) = both(&mine, &f);
        rules_kept(&mine, &traffic)?;
        for s in &traffic.sites {
            prop_assert_eq!(&s.outcome, &SiteEnd::Drilled, "{}", s.site);
        }
        prop_assert!(free.sites.iter().all(|s| s.outcome == SiteEnd::Drilled));
        let factor = traffic.end_s / free.end_s.max(1e-9);
        let bound = MAX_FACTOR_PER_STINGER * stingers as f64;
        prop_assert!(factor <= bound, "traffic {} s, free {} s: factor {} > {}", traffic.end_s, free.end_s, factor, bound);
    }

    #[test]
    fn explicit_tables_finish_with_every_site_drilled_or_its_reason(
        seed in any::<u64>(),
        sites in 1usize..10,
        length in 30.0f64..300.0,
        stingers in 1usize..4,
        deployers in 1usize..3,
        support in 0usize..2,
        shares in proptest::collection::vec(0usize..3, 10),
    ) {
        let mine = generate(seed, sites, length).unwrap();
        let mut f = fleet(&mine, stingers, deployers, support);
        let mut table: BTreeMap<String, Vec<String>> = BTreeMap::new();
        for (i, s) in f.sites.iter().enumerate() {
            let owner = format!("s{}", shares[i % shares.len()] % stingers + 1);
            table.entry(owner).or_default().push(s.id.clone());
        }
        f.assignment = Assignment::Explicit(table);
        let r = simulate(&mine, &f, &SimSpec::default()).unwrap();
        rules_kept(&mine, &r)?;
        for s in &r.sites {
            match &s.outcome {
                SiteEnd::Drilled => {}
                SiteEnd::NotReached { reason } => prop_assert!(!reason.is_empty()),
            }
        }
    }
}

/// Measures the factor over many generated campaigns, per number of Stingers, and prints it
/// (docs/fleet.md quotes it: `cargo test -p stinger-fleet --test traffic_props -- --nocapture`).
#[test]
fn the_traffic_factor_over_generated_campaigns() {
    let mut by_k: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    let (mut longest_wait, mut waits) = (0.0f64, 0usize);
    for seed in 0..400u64 {
        let k = 1 + (seed % 4) as usize;
        let sites = 1 + (seed / 4 % 13) as usize;
        let length = 30.0 + (seed * 37 % 370) as f64;
        let mine = generate(seed, sites, length).unwrap();
        let f = fleet(
            &mine,
            k,
            1 + (seed / 7 % 3) as usize,
            (seed / 11 % 3) as usize,
        );
        let (traffic, free) = both(&mine, &f);
        assert!(
            traffic.deadlock.is_empty(),
            "seed {seed}: {:?}",
            traffic.deadlock
        );
        by_k.entry(k).or_default().push(traffic.end_s / free.end_s);
        waits += traffic.waits.len();
        for w in &traffic.waits {
            longest_wait = longest_wait.max(w.to_s - w.from_s);
        }
    }
    eprintln!("{waits} waits for grants in all, the longest {longest_wait:.0} s");
    for (k, mut factors) in by_k {
        factors.sort_by(|a, b| a.total_cmp(b));
        let mean = factors.iter().sum::<f64>() / factors.len() as f64;
        let max = factors[factors.len() - 1];
        eprintln!(
            "{k} Stinger(s), {} campaigns: traffic factor min {:.2}, median {:.2}, mean {mean:.2}, max {max:.2}",
            factors.len(),
            factors[0],
            factors[factors.len() / 2]
        );
        assert!(max <= MAX_FACTOR_PER_STINGER * k as f64, "{k}: max {max}");
    }
}
