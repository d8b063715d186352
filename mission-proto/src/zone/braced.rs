//! Braced Stingers on the fleet's network (`docs/fleet.md`, "A braced Stinger blocks the
//! lane"): a Stinger with its legs out spans the drift wall to wall, so no robot may drive past
//! it. While its legs are out at a known station its agent holds a liveliness token of its own
//! session, `{ns}/stinger/{id}/braced/{mm}` (the station in whole millimetres), and every
//! mobile robot refuses a drive that would take it past one ([`Block::passed_by`]). A token that
//! goes does not free the lane by itself: the body may still be there (its agent died, its link
//! dropped); the robot keeps the block until the Stinger's own status says its legs are in.

use serde::{Deserialize, Serialize};

use crate::mission::Phase;

/// How close to a braced Stinger a drive may start or end and still be work at it (a
/// deployment robot stands at the Stinger it grips or sets down), not a pass, metres.
pub const AT_STINGER_M: f64 = 0.05;

/// Where a Stinger blocks the lane: its station while its legs may be out (every phase but
/// `stowed`; `held` is a restart with a leg out or loaded), `None` when stowed or its station
/// is not known.
pub fn blocking_at(phase: Phase, station_m: Option<f64>) -> Option<f64> {
    match phase {
        Phase::Stowed => None,
        _ => station_m.filter(|s| s.is_finite()),
    }
}

/// A braced Stinger, as a mobile robot knows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Block {
    /// The Stinger's id.
    pub stinger: String,
    /// Its station, metres from the portal.
    pub station_m: f64,
    /// True when its token went and its status has not said since that its legs are in (its
    /// body may still be there).
    pub unconfirmed: bool,
}

impl Block {
    /// True when a drive from `from_m` to `to_m` passes this Stinger: it lies on the way and
    /// neither end is at it (within [`AT_STINGER_M`]).
    pub fn passed_by(&self, from_m: f64, to_m: f64) -> bool {
        let (lo, hi) = (from_m.min(to_m), from_m.max(to_m));
        let at_it = (from_m - self.station_m).abs() <= AT_STINGER_M
            || (to_m - self.station_m).abs() <= AT_STINGER_M;
        hi > lo && self.station_m >= lo && self.station_m <= hi && !at_it
    }

    /// Why a drive may not pass it, in words.
    pub fn why(&self) -> String {
        if self.unconfirmed {
            format!(
                "stinger/{} was braced at {:.2} m and has not said since that its legs are in",
                self.stinger, self.station_m
            )
        } else {
            format!(
                "stinger/{} is braced at {:.2} m",
                self.stinger, self.station_m
            )
        }
    }
}

/// The braced token of Stinger `id` (whose liveliness token is `{ns}/stinger/{id}`) at
/// `station_m`.
pub fn braced_key(stinger_token: &str, station_m: f64) -> String {
    format!("{stinger_token}/braced/{}", station_mm(station_m))
}

/// A station in whole millimetres (the braced token's last chunk).
pub fn station_mm(station_m: f64) -> i64 {
    // Stations are at most a few kilometres: far inside i64.
    (station_m * 1000.0).round() as i64
}

/// Every braced token in namespace `ns`.
pub fn every_braced(ns: &str) -> String {
    format!("{ns}/stinger/*/braced/*")
}

/// A braced token's Stinger id and station (metres), `None` for a key that is not one of
/// namespace `ns`.
pub fn parse_braced<'a>(ns: &str, key: &'a str) -> Option<(&'a str, f64)> {
    let rest = key.strip_prefix(ns)?.strip_prefix("/stinger/")?;
    let (id, mm) = rest.split_once("/braced/")?;
    let mm: i64 = mm.parse().ok()?;
    (!id.is_empty() && !id.contains('/')).then_some((id, mm as f64 / 1000.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_braced_key_names_its_stinger_and_station_and_nothing_else_parses() {
        let key = braced_key("mine/a/stinger/s1", 23.5);
        assert_eq!(key, "mine/a/stinger/s1/braced/23500");
        assert_eq!(parse_braced("mine/a", &key), Some(("s1", 23.5)));
        assert_eq!(parse_braced("mine/b", &key), None, "another namespace");
        for other in [
            "mine/a/stinger/s1",
            "mine/a/stinger/s1/braced/",
            "mine/a/stinger/s1/braced/x",
            "mine/a/deployer/d1/braced/100",
            "mine/a/stinger/s1/x/braced/100",
        ] {
            assert_eq!(parse_braced("mine/a", other), None, "{other}");
        }
    }

    #[test]
    fn a_drive_passes_a_braced_stinger_only_across_it_and_not_from_or_to_it() {
        let b = Block {
            stinger: "s2".into(),
            station_m: 23.5,
            unconfirmed: false,
        };
        assert!(b.passed_by(23.9, 21.9), "the shut-in deployer driving out");
        assert!(b.passed_by(10.0, 30.0));
        assert!(b.passed_by(30.0, 23.5 - 2.0 * AT_STINGER_M));
        assert!(!b.passed_by(10.0, 23.5), "to the Stinger, to grip it");
        assert!(!b.passed_by(23.5, 10.0), "from it, after the hand-over");
        assert!(!b.passed_by(10.0, 20.0), "short of it");
        assert!(!b.passed_by(25.0, 30.0), "beyond it, deeper");
        assert!(!b.passed_by(23.0, 23.0), "standing");
        assert!(b.why().contains("stinger/s2 is braced at 23.50 m"));
    }

    #[test]
    fn only_a_stowed_stinger_or_one_nowhere_blocks_nothing() {
        for phase in Phase::ALL {
            let at = blocking_at(phase, Some(4.0));
            assert_eq!(at.is_none(), phase == Phase::Stowed, "{phase:?}");
            assert_eq!(blocking_at(phase, None), None);
        }
        assert_eq!(blocking_at(Phase::Braced, Some(f64::NAN)), None);
    }
}
