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
use stinger_fleet::traffic::zones::Place;

/// The stated bound: a campaign under traffic takes at most this many times the same
/// schedule's time without it, per Stinger (docs/fleet.md, "Traffic"; measured below): braced
/// Stingers stack up from the face, so a campaign loses up to its Stingers' parallelism, and
/// the waits and the lane's one-at-a-time come on top (measured up to about one Stinger's worth).
const MAX_FACTOR_PER_STINGER: f64 = 2.0;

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

/// `mine` with its depot at `at` of its length (between two sections: sites on both sides), the
/// bays it would overlap taken out.
fn with_depot_at(mine: &Mine, at: f64) -> Mine {
    let mut file = mine.to_file();
    let station = (at * mine.length_m / 5.0).round() * 5.0 + 2.5;
    file.depot_station_m = station.min(mine.length_m - 2.5);
    let depot = file.depot_station_m;
    if let Some(layout) = &mut file.layout {
        layout.bays.retain(|b| (b.station_m - depot).abs() > 8.0);
    }
    Mine::from_file(file, &|_| unreachable!()).unwrap()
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
    let drift = mine.drift();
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
        sites in 1usize..30,
        length in 30.0f64..600.0,
        stingers in 1usize..7,
        deployers in 1usize..5,
        support in 0usize..4,
        needs_every in 0u32..4,
        depot_at in prop_oneof![Just(0.0), 0.0f64..1.0],
    ) {
        let mut mine = generate(seed, sites, length).unwrap();
        if depot_at > 0.0 {
            mine = with_depot_at(&mine, depot_at);
        }
        let f = fleet(&mine, stingers, deployers, support);
        let spec = SimSpec { needs_every_sites: needs_every, ..SimSpec::default() };
        let traffic = simulate(&mine, &f, &spec).unwrap();
        let free = simulate(&mine, &f, &SimSpec { mode: Mode::Free, ..spec }).unwrap();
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
        sites in 1usize..20,
        length in 30.0f64..400.0,
        stingers in 1usize..5,
        deployers in 1usize..4,
        support in 0usize..3,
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

/// The same over a wider range (1-40 sites, 1-8 Stingers, 1-5 deployers, 0-4 support robots,
/// 20-620 m, needs every 0-3 sites, the depot inside the drift for a third): about 12 s in a
/// debug build; docs/fleet.md quotes it.
#[test]
fn the_traffic_factor_over_a_wide_range() {
    let mut by_k: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    for seed in 0..1200u64 {
        let k = 1 + (seed % 8) as usize;
        let length = 20.0 + (seed * 53 % 600) as f64;
        let mut mine = generate(seed, 1 + (seed / 8 % 40) as usize, length).unwrap();
        if seed % 3 == 1 {
            mine = with_depot_at(&mine, (seed % 97) as f64 / 97.0);
        }
        let f = fleet(
            &mine,
            k,
            1 + (seed / 3 % 5) as usize,
            (seed / 5 % 5) as usize,
        );
        let spec = SimSpec {
            needs_every_sites: (seed % 4) as u32,
            ..SimSpec::default()
        };
        let traffic = simulate(&mine, &f, &spec).unwrap();
        let free = simulate(
            &mine,
            &f,
            &SimSpec {
                mode: Mode::Free,
                ..spec
            },
        )
        .unwrap();
        rules_kept(&mine, &traffic).unwrap();
        assert!(
            traffic.sites.iter().all(|s| s.outcome == SiteEnd::Drilled),
            "seed {seed}"
        );
        by_k.entry(k).or_default().push(traffic.end_s / free.end_s);
    }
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
