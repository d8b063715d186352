//! [`Layout`]: the drift's layout in the mine file's `[layout]` table (`docs/fleet.md`,
//! "Traffic"): the passing bays (stretches where a robot can stand aside while another passes),
//! the depot's extent, and which ends of the drift are dead ends. The drift itself is one lane
//! wide everywhere else. [`crate::traffic`] cuts it into zones between the bays.
//!
//! A mine file without `[layout]` gets [`Layout::default_for`]: no bay but the depot (which
//! holds every robot), both ends dead ends; so every mine written before the layout keeps
//! loading, with the same digest.

use serde::{Deserialize, Serialize};
use stinger_proto::zone::gate::check_gate_name;

/// The most bays a mine may have.
pub const MAX_BAYS: usize = 1024;
/// A bay's length when the file gives none, metres.
pub const DEFAULT_BAY_LENGTH_M: f64 = 6.0;
/// The depot's extent along the drift when the file gives none, metres (centred on the
/// depot's station, cut at the drift's ends).
pub const DEFAULT_DEPOT_LENGTH_M: f64 = 10.0;
/// Shortest and longest bay (and depot), metres.
pub const BAY_LENGTH_RANGE_M: (f64, f64) = (1.0, 500.0);
/// Most robots one bay holds off the lane.
pub const MAX_BAY_CAPACITY: u32 = 64;

/// An end of the drift.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum DriftEnd {
    /// Station 0.
    Portal,
    /// Station `length_m`.
    Face,
}

fn both_ends() -> Vec<DriftEnd> {
    vec![DriftEnd::Portal, DriftEnd::Face]
}
fn default_bay_length() -> f64 {
    DEFAULT_BAY_LENGTH_M
}
fn default_depot_length() -> f64 {
    DEFAULT_DEPOT_LENGTH_M
}
fn default_capacity() -> u32 {
    1
}

/// A passing bay as the file writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct BayFile {
    /// The bay's centre, metres from the portal.
    pub station_m: f64,
    /// Its length along the drift, metres (default 6), [1, 500].
    #[serde(default = "default_bay_length")]
    pub length_m: f64,
    /// Robots that can stand aside in it at once, the lane staying free (default 1), [1, 64].
    #[serde(default = "default_capacity")]
    pub capacity: u32,
    /// A name for reports (default `bay-{station_m}`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

/// The `[layout]` table as the file writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct LayoutFile {
    /// The depot's extent along the drift, centred on `depot_station_m`, metres (default 10).
    #[serde(default = "default_depot_length")]
    pub depot_length_m: f64,
    /// The ends that are dead ends (default both): `"portal"`, `"face"`. An open end is where
    /// the drift goes on beyond the mine file (a ramp, another level): room for any robot.
    #[serde(default = "both_ends")]
    pub dead_ends: Vec<DriftEnd>,
    /// The passing bays.
    #[serde(default)]
    pub bays: Vec<BayFile>,
    /// The gates (light curtains, interlocked doors) and the zones each stops
    /// ([`crate::gate`]); none by default.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gates: Vec<GateFile>,
}

/// A stretch of drift where robots stand aside while another passes (a bay, the depot, an open
/// end).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Bay {
    /// Its name.
    pub name: String,
    /// Its centre, metres.
    pub station_m: f64,
    /// Where it begins, metres (within the drift).
    pub from_m: f64,
    /// Where it ends, metres (within the drift).
    pub to_m: f64,
    /// Robots it holds off the lane; `None`: any number (the depot, an open end).
    pub capacity: Option<u32>,
}

impl Bay {
    /// True when `station_m` lies in the bay.
    pub fn contains(&self, station_m: f64) -> bool {
        station_m >= self.from_m && station_m <= self.to_m
    }
}

/// A validated layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Layout {
    /// The depot as a bay (capacity: any number), named `depot`.
    pub depot: Bay,
    /// The passing bays by increasing station, not overlapping each other or the depot.
    pub bays: Vec<Bay>,
    /// The dead ends, sorted.
    pub dead_ends: Vec<DriftEnd>,
    /// The depot's length as the file gave it (for writing the file back).
    pub depot_length_m: f64,
    /// The gates as the file gave them, their own fields checked (their zones are resolved
    /// against the drift by [`crate::gate::resolve`], on the mine's load).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gates: Vec<GateFile>,
}

/// Why a `[layout]` table was refused: the field (`layout.bays[1].station_m`) and what is
/// allowed. The mine file reports it as its own field error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct LayoutError {
    /// Dotted name of the field.
    pub field: String,
    /// What is wrong and what is allowed.
    pub reason: String,
}

fn field(name: impl Into<String>, reason: impl Into<String>) -> LayoutError {
    LayoutError {
        field: name.into(),
        reason: reason.into(),
    }
}

fn in_range(name: &str, v: f64, lo: f64, hi: f64) -> Result<(), LayoutError> {
    stinger_proto::range::within(v, lo, hi)
        .map_err(|allowed| field(name, format!("{v} is out of range; allowed {allowed}")))
}

fn depot_bay(depot_m: f64, length_m: f64, depot_length_m: f64) -> Bay {
    Bay {
        name: "depot".into(),
        station_m: depot_m,
        from_m: (depot_m - depot_length_m / 2.0).max(0.0),
        to_m: (depot_m + depot_length_m / 2.0).min(length_m),
        capacity: None,
    }
}

impl Layout {
    /// The layout of a mine file without `[layout]`: the depot (10 m, any number of robots)
    /// is the only bay, both ends are dead ends.
    pub fn default_for(depot_m: f64, length_m: f64) -> Layout {
        Layout {
            depot: depot_bay(depot_m, length_m, DEFAULT_DEPOT_LENGTH_M),
            bays: Vec::new(),
            dead_ends: both_ends(),
            depot_length_m: DEFAULT_DEPOT_LENGTH_M,
            gates: Vec::new(),
        }
    }

    /// Checks a `[layout]` table against the drift (its length and depot); errors name the
    /// field (`layout.bays[1].station_m`) and the allowed range.
    pub fn from_file(
        file: &LayoutFile,
        depot_m: f64,
        length_m: f64,
    ) -> Result<Layout, LayoutError> {
        let (lo, hi) = BAY_LENGTH_RANGE_M;
        in_range("layout.depot_length_m", file.depot_length_m, lo, hi)?;
        if file.bays.len() > MAX_BAYS {
            return Err(field(
                "layout.bays",
                format!("has {} entries; the limit is {MAX_BAYS}", file.bays.len()),
            ));
        }
        let mut dead_ends = file.dead_ends.clone();
        dead_ends.sort();
        if dead_ends.windows(2).any(|w| w[0] == w[1]) {
            return Err(field(
                "layout.dead_ends",
                "names an end twice; allowed: \"portal\", \"face\", each at most once",
            ));
        }
        let depot = depot_bay(depot_m, length_m, file.depot_length_m);
        let mut bays: Vec<(usize, Bay)> = Vec::with_capacity(file.bays.len());
        for (i, b) in file.bays.iter().enumerate() {
            let at = |f: &str| format!("layout.bays[{i}].{f}");
            in_range(&at("length_m"), b.length_m, lo, hi.min(length_m.max(lo)))?;
            let half = b.length_m / 2.0;
            // The whole bay lies in the drift: its centre at least half its length from an end.
            in_range(&at("station_m"), b.station_m, half, length_m - half)?;
            if !(1..=MAX_BAY_CAPACITY).contains(&b.capacity) {
                return Err(field(
                    at("capacity"),
                    format!(
                        "{} is out of range; allowed [1, {MAX_BAY_CAPACITY}]",
                        b.capacity
                    ),
                ));
            }
            let name = match &b.name {
                Some(n) if n.trim().is_empty() => {
                    return Err(field(at("name"), "is empty; give a name or leave it out"))
                }
                Some(n) => n.clone(),
                None => format!("bay-{}", b.station_m),
            };
            if name == "depot" || bays.iter().any(|(_, o)| o.name == name) {
                return Err(field(
                    at("name"),
                    format!("{name:?} is used by another bay (or the depot)"),
                ));
            }
            bays.push((
                i,
                Bay {
                    name,
                    station_m: b.station_m,
                    from_m: b.station_m - half,
                    to_m: b.station_m + half,
                    capacity: Some(b.capacity),
                },
            ));
        }
        bays.sort_by(|a, b| a.1.station_m.total_cmp(&b.1.station_m));
        for w in bays.windows(2) {
            if w[1].1.from_m <= w[0].1.to_m {
                return Err(field(
                    format!("layout.bays[{}]", w[1].0),
                    format!(
                        "{} ({} to {} m) overlaps {} ({} to {} m); bays must not touch",
                        w[1].1.name,
                        w[1].1.from_m,
                        w[1].1.to_m,
                        w[0].1.name,
                        w[0].1.from_m,
                        w[0].1.to_m
                    ),
                ));
            }
        }
        if let Some((i, b)) = bays
            .iter()
            .find(|(_, b)| b.from_m <= depot.to_m && b.to_m >= depot.from_m)
        {
            return Err(field(
                format!("layout.bays[{i}]"),
                format!(
                    "{} ({} to {} m) overlaps the depot ({} to {} m); bays must not touch it",
                    b.name, b.from_m, b.to_m, depot.from_m, depot.to_m
                ),
            ));
        }
        check_gates(&file.gates, length_m)?;
        Ok(Layout {
            depot,
            bays: bays.into_iter().map(|(_, b)| b).collect(),
            dead_ends,
            depot_length_m: file.depot_length_m,
            gates: file.gates.clone(),
        })
    }

    /// The layout written back as the file's table.
    pub fn to_file(&self) -> LayoutFile {
        LayoutFile {
            depot_length_m: self.depot_length_m,
            dead_ends: self.dead_ends.clone(),
            bays: self
                .bays
                .iter()
                .map(|b| BayFile {
                    station_m: b.station_m,
                    length_m: b.to_m - b.from_m,
                    capacity: b.capacity.unwrap_or(1),
                    name: Some(b.name.clone()),
                })
                .collect(),
            gates: self.gates.clone(),
        }
    }

    /// True when `end` is a dead end.
    pub fn is_dead_end(&self, end: DriftEnd) -> bool {
        self.dead_ends.contains(&end)
    }

    /// Every stretch where robots may stand aside, by increasing station: the bays, the depot,
    /// and each open end (a bay of no length at station 0 or `length_m`, any number of robots)
    /// where the depot does not already reach.
    pub fn refuges(&self, length_m: f64) -> Vec<Bay> {
        let mut all: Vec<Bay> = self.bays.clone();
        all.push(self.depot.clone());
        let ends = [
            (DriftEnd::Portal, 0.0, "portal"),
            (DriftEnd::Face, length_m, "face"),
        ];
        for (end, at, name) in ends {
            if !self.is_dead_end(end) && !all.iter().any(|b| b.contains(at)) {
                all.push(Bay {
                    name: name.into(),
                    station_m: at,
                    from_m: at,
                    to_m: at,
                    capacity: None,
                });
            }
        }
        all.sort_by(|a, b| a.station_m.total_cmp(&b.station_m));
        all
    }
}

/// The most gates a mine may have.
pub const MAX_GATES: usize = 256;
/// The most zones one gate may stop.
pub const MAX_GATE_ZONES: usize = 64;

/// A gate as the mine file writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct GateFile {
    /// Its name, a key chunk (`[A-Za-z0-9_-]`, at most 48 characters), unique in the mine.
    pub name: String,
    /// Where it watches the drift, metres from the portal, within the drift.
    pub station_m: f64,
    /// The zones it stops (`zone-1`, ... as `stingerctl zone list` names them); default: the
    /// zone its station lies in (a gate in a refuge must name them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zones: Option<Vec<String>>,
}

/// Checks the gates' own fields against a drift `length_m` long: names, stations, counts.
fn check_gates(gates: &[GateFile], length_m: f64) -> Result<(), LayoutError> {
    if gates.len() > MAX_GATES {
        return Err(field(
            "layout.gates",
            format!("has {} entries; the limit is {MAX_GATES}", gates.len()),
        ));
    }
    for (i, g) in gates.iter().enumerate() {
        let at = |f: &str| format!("layout.gates[{i}].{f}");
        if let Err(e) = check_gate_name(&g.name) {
            return Err(field(at("name"), e.reason));
        }
        if gates[..i].iter().any(|o| o.name == g.name) {
            return Err(field(
                at("name"),
                format!("{:?} is used by another gate", g.name),
            ));
        }
        if let Err(allowed) = stinger_proto::range::within(g.station_m, 0.0, length_m) {
            return Err(field(
                at("station_m"),
                format!("{} is out of range; allowed {allowed}", g.station_m),
            ));
        }
        if let Some(z) = &g.zones {
            if z.is_empty() || z.len() > MAX_GATE_ZONES {
                return Err(field(
                    at("zones"),
                    format!(
                        "has {} entries; allowed 1 to {MAX_GATE_ZONES} (or leave it out)",
                        z.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}
