//! Where a deployer set free stands aside when the robots reserve zones (`docs/fleet.md`,
//! "Zone leases"): in the nearest refuge on the depot's side, unless a Stinger stands on the
//! way there. Pure.

use stinger_fleet::campaign::AT_STINGER_M;
use stinger_fleet::traffic::zones::{Drift, Place};

/// Where a deployer set free at `station_m` stands aside: the centre of the nearest refuge on
/// the depot's side; `None` when it is in a refuge already, or a Stinger of `blocks` (id,
/// station) stands on the way there (the one it just set down, at its own station, aside).
pub(super) fn stand_aside_at(
    drift: &Drift,
    blocks: &[(String, f64)],
    station_m: f64,
) -> Option<f64> {
    if matches!(drift.place_of(station_m), Place::Refuge(_)) {
        return None;
    }
    let r = *drift.refuges_towards_depot(station_m).first()?;
    let to = drift.refuges.get(r)?.station_m;
    let (lo, hi) = (station_m.min(to), station_m.max(to));
    let in_the_way = blocks
        .iter()
        .any(|(_, at)| (*at - station_m).abs() > AT_STINGER_M && *at >= lo && *at <= hi);
    (!in_the_way).then_some(to)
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
            stand_aside_at(&drift, std::slice::from_ref(&s1), 61.0),
            Some(42.0)
        );
        // At 23.5 m: to bay-15; in a bay or the depot already: stays.
        assert_eq!(stand_aside_at(&drift, &[], 23.5), Some(15.0));
        assert_eq!(stand_aside_at(&drift, &[], 41.0), None);
        assert_eq!(stand_aside_at(&drift, &[], 2.0), None);
        // s2 braced at 50.5 m between 61 m and bay-42: it stays where it is.
        let s2 = ("s2".to_string(), 50.5);
        assert_eq!(stand_aside_at(&drift, &[s1, s2], 61.0), None);
    }
}
