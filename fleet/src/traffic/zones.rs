//! [`Drift`]: the drift cut into zones between its refuges (bays, the depot, open ends). A
//! zone is a stretch of single lane: one robot at a time. A refuge is where robots stand aside
//! (its `capacity`); its lane is for passing.

use serde::{Deserialize, Serialize};

use crate::layout::{Bay, Layout};

/// A stretch of single lane between two refuges (or a refuge and a dead end).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Zone {
    /// Its name: `zone-{index}`.
    pub name: String,
    /// Where it begins, metres (the refuge's end before it, or 0).
    pub from_m: f64,
    /// Where it ends, metres (the next refuge's start, or the drift's length).
    pub to_m: f64,
}

/// Where a station lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Place {
    /// In refuge `i` (index into [`Drift::refuges`]).
    Refuge(usize),
    /// In zone `i` (index into [`Drift::zones`]).
    Zone(usize),
}

/// The drift as traffic sees it: refuges and the zones between them, by station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Drift {
    /// The drift's length, metres.
    pub length_m: f64,
    /// The depot's station.
    pub depot_m: f64,
    /// The refuges by increasing station.
    pub refuges: Vec<Bay>,
    /// The zones by increasing station.
    pub zones: Vec<Zone>,
    /// Index of the depot in `refuges`.
    pub depot: usize,
}

impl Drift {
    /// The drift of a mine's layout (`Mine::drift`): its refuges and the lanes between, along
    /// a drift `length_m` long with the depot at `depot_m`.
    pub fn new(layout: &Layout, length_m: f64, depot_m: f64) -> Drift {
        let refuges = layout.refuges(length_m);
        let mut zones = Vec::new();
        let mut at = 0.0;
        let push = |from: f64, to: f64, zones: &mut Vec<Zone>| {
            if to > from {
                zones.push(Zone {
                    name: format!("zone-{}", zones.len()),
                    from_m: from,
                    to_m: to,
                });
            }
        };
        for r in &refuges {
            push(at, r.from_m, &mut zones);
            at = r.to_m;
        }
        push(at, length_m, &mut zones);
        let depot = refuges
            .iter()
            .position(|r| r.name == layout.depot.name)
            .unwrap_or(0);
        Drift {
            length_m,
            depot_m,
            refuges,
            zones,
            depot,
        }
    }

    /// Where `station_m` lies (a refuge's ends belong to it; the drift's ends to their zone).
    pub fn place_of(&self, station_m: f64) -> Place {
        if let Some(i) = self.refuges.iter().position(|r| r.contains(station_m)) {
            return Place::Refuge(i);
        }
        let i = self
            .zones
            .iter()
            .position(|z| station_m >= z.from_m && station_m <= z.to_m)
            .unwrap_or(self.zones.len().saturating_sub(1));
        Place::Zone(i)
    }

    /// The name of a place (a zone's or a refuge's).
    pub fn name_of(&self, place: Place) -> &str {
        match place {
            Place::Refuge(i) => self.refuges.get(i).map(|r| r.name.as_str()),
            Place::Zone(i) => self.zones.get(i).map(|z| z.name.as_str()),
        }
        .unwrap_or("?")
    }

    /// The zones a move from `a` to `b` drives through (its lane: those whose stretch meets
    /// the path, including where it starts and ends), by increasing station.
    pub fn zones_between(&self, a: f64, b: f64) -> Vec<usize> {
        let (lo, hi) = (a.min(b), a.max(b));
        self.zones
            .iter()
            .enumerate()
            .filter(|(_, z)| {
                if lo == hi {
                    // Standing still: the zone it stands in, if it stands in a lane.
                    matches!(self.place_of(lo), Place::Zone(_)) && lo >= z.from_m && lo <= z.to_m
                } else {
                    z.from_m < hi && lo < z.to_m
                }
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// The refuges between `station_m` and the depot (the depot included), nearest first:
    /// where a robot working at `station_m` may stand aside afterwards, in the order it tries.
    pub fn refuges_towards_depot(&self, station_m: f64) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.refuges.len()).collect();
        let towards = |r: &Bay| {
            if station_m >= self.depot_m {
                r.station_m <= station_m && r.station_m >= self.depot_m
            } else {
                r.station_m >= station_m && r.station_m <= self.depot_m
            }
        };
        order.retain(|i| towards(&self.refuges[*i]));
        order.sort_by(|a, b| {
            let da = (self.refuges[*a].station_m - station_m).abs();
            let db = (self.refuges[*b].station_m - station_m).abs();
            da.total_cmp(&db)
        });
        order
    }

    /// True when `station_m` is at or beyond `y` as seen from the depot (on `y`'s side of
    /// the depot; a station at the depot counts as on the face's side).
    pub fn at_or_beyond(&self, y: f64, station_m: f64) -> bool {
        if y >= self.depot_m {
            station_m >= y
        } else {
            station_m <= y
        }
    }

    /// `station_m` moved `by` metres towards the depot (kept in the drift; where a robot
    /// stands to work at something at `station_m`).
    pub fn towards_depot(&self, station_m: f64, by: f64) -> f64 {
        let dir = if station_m > self.depot_m {
            -1.0
        } else if station_m < self.depot_m {
            1.0
        } else if station_m - by >= 0.0 {
            -1.0
        } else {
            1.0
        };
        (station_m + dir * by).clamp(0.0, self.length_m)
    }
}
