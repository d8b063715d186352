//! Where a deployer set free stands aside when the robots reserve zones (`docs/fleet.md`,
//! "Zone leases"): in the nearest refuge on the depot's side, unless a Stinger stands on the
//! way there. Pure.

use stinger_fleet::traffic::zones::{Drift, Place};
use stinger_proto::zone::braced::{Block, AT_STINGER_M};

/// Where a deployer set free at `station_m` stands aside: the centre of the nearest refuge on
/// the depot's side that is on the depot's side of every site still to be placed (`clear_of`,
/// their stations: a Stinger braced there later would shut it in); `None` when it stands in
/// such a refuge already, or a Stinger of `blocks` (id, station) stands on the way there (the
/// one it just set down, at its own station, aside).
pub(super) fn stand_aside_at(
    drift: &Drift,
    blocks: &[(String, f64)],
    station_m: f64,
    clear_of: &[f64],
) -> Option<f64> {
    let clear = |at: f64| {
        clear_of
            .iter()
            .all(|y| !drift.at_or_beyond(*y, at) || (at - y).abs() <= AT_STINGER_M)
    };
    if matches!(drift.place_of(station_m), Place::Refuge(_)) && clear(station_m) {
        return None;
    }
    let to = drift
        .refuges_towards_depot(station_m)
        .into_iter()
        .filter_map(|r| drift.refuges.get(r).map(|b| b.station_m))
        .find(|at| clear(*at))?;
    if (to - station_m).abs() <= AT_STINGER_M {
        return None;
    }
    let in_the_way = blocks.iter().any(|(stinger, at)| {
        Block {
            stinger: stinger.clone(),
            station_m: *at,
            unconfirmed: false,
        }
        .passed_by(station_m, to)
    });
    (!in_the_way).then_some(to)
}

/// The first of `others` (id, station) standing beyond `site_m` as seen from the depot: a
/// Stinger braced at the site would shut it in.
pub(super) fn beyond<'a>(
    drift: &Drift,
    site_m: f64,
    others: &'a [(String, f64)],
) -> Option<&'a (String, f64)> {
    others
        .iter()
        .find(|(_, at)| drift.at_or_beyond(site_m, *at) && (at - site_m).abs() > AT_STINGER_M)
}

#[cfg(test)]
mod tests {
    use super::*;
    use stinger_fleet::mine::koutzi_sample;

    #[test]
    fn a_deployer_stands_aside_in_the_nearest_refuge_towards_the_depot_unless_blocked() {
        // The sample drift: depot 0-5 m, zone-0, bay-15 12-18 m, zone-1, bay-42 39-45 m, zone-2.
        let drift = koutzi_sample().unwrap().drift();
        let s1 = ("s1".to_string(), 61.0);
        // At 61 m beside s1, which it just set down: to bay-42.
        assert_eq!(
            stand_aside_at(&drift, std::slice::from_ref(&s1), 61.0, &[]),
            Some(42.0)
        );
        // At 23.5 m: to bay-15; in a bay or the depot already: stays.
        assert_eq!(stand_aside_at(&drift, &[], 23.5, &[]), Some(15.0));
        assert_eq!(stand_aside_at(&drift, &[], 41.0, &[]), None);
        assert_eq!(stand_aside_at(&drift, &[], 2.0, &[]), None);
        // s2 braced at 50.5 m between 61 m and bay-42: it stays where it is.
        let s2 = ("s2".to_string(), 50.5);
        assert_eq!(stand_aside_at(&drift, &[s1.clone(), s2], 61.0, &[]), None);
        // A site still to be placed at 23.5 m: past it, to bay-15 (from bay-42 too), else the
        // depot.
        let s1 = std::slice::from_ref(&s1);
        assert_eq!(stand_aside_at(&drift, s1, 61.0, &[23.5, 50.0]), Some(15.0));
        assert_eq!(stand_aside_at(&drift, &[], 41.0, &[23.5]), Some(15.0));
        let depot = drift.refuges[drift.depot].station_m;
        assert_eq!(stand_aside_at(&drift, &[], 41.0, &[13.0]), Some(depot));
    }

    #[test]
    fn a_deployer_beyond_a_site_is_found_and_one_at_it_or_nearer_the_depot_is_not() {
        let drift = koutzi_sample().unwrap().drift();
        let others = |at: &[f64]| -> Vec<(String, f64)> {
            at.iter().map(|a| ("d2".to_string(), *a)).collect()
        };
        assert_eq!(
            beyond(&drift, 23.5, &others(&[42.0])).map(|b| b.1),
            Some(42.0)
        );
        assert_eq!(beyond(&drift, 23.5, &others(&[15.0, 23.5, 0.0])), None);
    }
}
