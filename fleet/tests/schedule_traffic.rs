//! The campaign's schedule with `assign = "auto"` over generated campaigns (docs/fleet.md,
//! "The campaign file"): driven by a model of the runner (each free Stinger asks for a site,
//! one of the busy ones ends its site, in an order proptest draws), no Stinger is ever fetched
//! from behind another braced one (the deployer comes from the depot's side), carried across
//! one or set down beside one, every site is taken exactly once, and the
//! campaign always ends: whenever no Stinger is busy and sites are left, one of them takes one.

use std::collections::BTreeMap;
use std::path::PathBuf;

use proptest::prelude::*;
use stinger_fleet::campaign::file::{DrillSpec, RobotIds};
use stinger_fleet::campaign::schedule::SPACING_M;
use stinger_fleet::campaign::{Assignment, Campaign, Schedule, SiteRef, Take};

fn campaign(stations: &[f64], stingers: usize, deployers: usize) -> Campaign {
    Campaign {
        name: "prop".into(),
        mine: PathBuf::from("m.toml"),
        namespace: "fleet".into(),
        sites: stations
            .iter()
            .enumerate()
            .map(|(i, st)| SiteRef {
                id: format!("x{i}"),
                station_m: *st,
                depth_m: 0.05,
                thrust_n: 300.0,
                holes_rad: Vec::new(),
            })
            .collect(),
        robots: RobotIds {
            stingers: (1..=stingers).map(|i| format!("s{i}")).collect(),
            deployers: (1..=deployers).map(|i| format!("d{i}")).collect(),
            support: vec![],
            arms: Default::default(),
        },
        assignment: Assignment::Auto,
        drill: DrillSpec::default(),
        time_scale: 10.0,
        site_timeout_s: 100.0,
        mine_digest: None,
        drift: None,
        reserve_zones: false,
    }
}

/// Sites at least `SPACING_M` apart, as a mine's sites are in practice.
fn spaced(raw: Vec<f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for s in raw {
        if out.iter().all(|o| (o - s).abs() >= SPACING_M) {
            out.push(s);
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn auto_never_carries_a_stinger_past_a_braced_one_and_always_ends(
        raw in prop::collection::vec(0.0f64..300.0, 1..16),
        stingers in 1usize..5,
        deployers in 1usize..3,
        depot_m in prop::sample::select(vec![0.0, 0.0, 80.0, 150.0]),
        order in prop::collection::vec(any::<prop::sample::Index>(), 64),
    ) {
        let stations = spaced(raw);
        let c = campaign(&stations, stingers, deployers);
        let mut s = Schedule::new(&c, depot_m);
        let ids: Vec<String> = c.robots.stingers.clone();
        // Where each Stinger stands (braced where it drilled; the depot at first), and the
        // site each busy one is on.
        let mut at: BTreeMap<String, f64> = ids.iter().map(|i| (i.clone(), depot_m)).collect();
        let mut busy: BTreeMap<String, SiteRef> = BTreeMap::new();
        let mut taken = Vec::new();
        let mut turn = 0;
        loop {
            for id in &ids {
                if busy.contains_key(id) {
                    continue;
                }
                if let Take::Site(site) = s.take(id) {
                    let (from, to) = (at[id], site.station_m);
                    let (lo, hi) = (from.min(to), from.max(to));
                    // The deployer comes for it from the depot's side of every braced Stinger.
                    let (reach_lo, reach_hi) = (from.min(depot_m), from.max(depot_m));
                    for (other, pos) in &at {
                        if other == id || (*pos - depot_m).abs() < 1e-9 {
                            continue;
                        }
                        prop_assert!(
                            !(*pos > reach_lo && *pos < reach_hi),
                            "{id} at {from} fetched past {other} braced at {pos}"
                        );
                        prop_assert!(
                            !(*pos > lo && *pos < hi),
                            "{id} carried {from} -> {to} past {other} braced at {pos}"
                        );
                        prop_assert!(
                            (*pos - to).abs() >= SPACING_M,
                            "{id} set down at {to} beside {other} at {pos}"
                        );
                    }
                    at.insert(id.clone(), to);
                    taken.push(site.id.clone());
                    busy.insert(id.clone(), site);
                }
            }
            if busy.is_empty() {
                prop_assert!(
                    s.is_finished(),
                    "deadlock: nobody busy, sites left; {} taken of {}, at {at:?}",
                    taken.len(),
                    stations.len()
                );
                break;
            }
            prop_assert!(turn < 10_000, "the campaign never ends");
            // One busy Stinger ends its site, drawn.
            let keys: Vec<String> = busy.keys().cloned().collect();
            let pick = order[turn % order.len()].index(keys.len());
            let site = busy.remove(&keys[pick]).unwrap();
            s.finish(&site.id, true);
            turn += 1;
        }
        taken.sort();
        let mut all: Vec<String> = (0..stations.len()).map(|i| format!("x{i}")).collect();
        all.sort();
        prop_assert_eq!(taken, all, "every site taken exactly once");
    }
}
