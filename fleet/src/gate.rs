//! Gates (`docs/fleet.md`, "Gates"): a mine's light curtains and interlocked doors, in the mine
//! file's `[[layout.gates]]`. A gate watches one place of the drift; when its beam is broken
//! (a person walks in; here a simulated input, `stingerctl gate trip`) it stops the zones it
//! guards, as `stingerctl zone stop` does, and the stop latches: it holds until a person
//! clears each zone and resets each robot, whatever the beam does next.
//!
//! [`GateFile`] is the file's table (in [`crate::layout`], checked with it); [`resolve`] names
//! each gate's zones against the drift's ([`crate::traffic::zones::Drift`]).

use serde::{Deserialize, Serialize};

use stinger_proto::zone::gate::{GateSpec, GateZone};

pub use crate::layout::GateFile;
use crate::layout::LayoutError;
use crate::traffic::zones::{Drift, Place, Zone};

/// A gate with its zones named and their extents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gate {
    /// Its name.
    pub name: String,
    /// Where it watches the drift, metres.
    pub station_m: f64,
    /// The zones it stops, by increasing station.
    pub zones: Vec<Zone>,
}

impl Gate {
    /// The gate as its device runs it, its stops `margin_m` round each zone.
    pub fn spec(&self, margin_m: f64) -> GateSpec {
        GateSpec {
            name: self.name.clone(),
            station_m: self.station_m,
            zones: self
                .zones
                .iter()
                .map(|z| GateZone {
                    zone: z.name.clone(),
                    from_m: z.from_m,
                    to_m: z.to_m,
                })
                .collect(),
            margin_m,
        }
    }
}

fn field(name: impl Into<String>, reason: impl Into<String>) -> LayoutError {
    LayoutError {
        field: name.into(),
        reason: reason.into(),
    }
}

/// Each gate with its zones found in `drift`: an unknown zone, or a gate in a refuge that names
/// none, is refused naming the field.
pub fn resolve(gates: &[GateFile], drift: &Drift) -> Result<Vec<Gate>, LayoutError> {
    let names: Vec<&str> = drift.zones.iter().map(|z| z.name.as_str()).collect();
    gates
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let mut zones: Vec<Zone> = match &g.zones {
                Some(list) => list
                    .iter()
                    .enumerate()
                    .map(|(j, name)| {
                        drift
                            .zones
                            .iter()
                            .find(|z| z.name == *name)
                            .cloned()
                            .ok_or_else(|| {
                                field(
                                    format!("layout.gates[{i}].zones[{j}]"),
                                    format!(
                                        "{name:?} is not a zone of this drift; its zones: {}",
                                        names.join(", ")
                                    ),
                                )
                            })
                    })
                    .collect::<Result<_, _>>()?,
                None => match drift.place_of(g.station_m) {
                    Place::Zone(z) => vec![drift.zones[z].clone()],
                    refuge => {
                        return Err(field(
                            format!("layout.gates[{i}].zones"),
                            format!(
                                "gate {} at {} m is in {}, not in a zone: name the zones it \
                                 stops (its zones: {})",
                                g.name,
                                g.station_m,
                                drift.name_of(refuge),
                                names.join(", ")
                            ),
                        ))
                    }
                },
            };
            zones.sort_by(|a, b| a.from_m.total_cmp(&b.from_m));
            zones.dedup_by(|a, b| a.name == b.name);
            Ok(Gate {
                name: g.name.clone(),
                station_m: g.station_m,
                zones,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mine::{koutzi_sample, Mine, MineError};

    fn with_gates(gates: Vec<GateFile>) -> Result<Mine, MineError> {
        let mut file = koutzi_sample().unwrap().to_file();
        file.layout.as_mut().expect("the sample has a layout").gates = gates;
        Mine::from_file(file, &|f| {
            Err(MineError::Parse(format!("the test reads no file {f}")))
        })
    }

    fn gate(name: &str, station_m: f64, zones: Option<&[&str]>) -> GateFile {
        GateFile {
            name: name.into(),
            station_m,
            zones: zones.map(|z| z.iter().map(|s| s.to_string()).collect()),
        }
    }

    #[test]
    fn a_gate_stops_the_zone_it_watches_or_the_zones_it_names() {
        // The sample: depot 0-5 | zone-0 5-12 | bay-15 | zone-1 18-39 | bay-42 | zone-2 45-70.
        let mine = with_gates(vec![
            gate("curtain-30", 30.0, None),
            gate("door-bay-42", 42.0, Some(&["zone-2", "zone-1", "zone-2"])),
        ])
        .unwrap();
        let gates = mine.gates();
        assert_eq!(gates[0].zones.len(), 1);
        assert_eq!(gates[0].zones[0].name, "zone-1");
        assert_eq!(
            (gates[0].zones[0].from_m, gates[0].zones[0].to_m),
            (18.0, 39.0)
        );
        let names: Vec<_> = gates[1].zones.iter().map(|z| z.name.as_str()).collect();
        assert_eq!(names, ["zone-1", "zone-2"], "by station, each once");
        // Written back and read again: the same gates.
        let again = Mine::from_file(mine.to_file(), &|f| {
            Err(MineError::Parse(format!("no file {f}")))
        })
        .unwrap();
        assert_eq!(again.gates(), gates);
    }

    #[test]
    fn a_bad_gate_is_refused_naming_its_field() {
        let cases = [
            (
                vec![gate("g", 42.0, None)],
                "layout.gates[0].zones",
                "is in bay-42",
            ),
            (
                vec![gate("g", 80.0, None)],
                "layout.gates[0].station_m",
                "allowed [0, 70]",
            ),
            (
                vec![gate("g", f64::NAN, None)],
                "layout.gates[0].station_m",
                "allowed",
            ),
            (
                vec![gate("g h", 30.0, None)],
                "layout.gates[0].name",
                "gate:",
            ),
            (
                vec![gate(&"g".repeat(49), 30.0, None)],
                "layout.gates[0].name",
                "allowed 1 to 48",
            ),
            (
                vec![gate("g", 30.0, None), gate("g", 50.0, None)],
                "layout.gates[1].name",
                "used by another gate",
            ),
            (
                vec![gate("g", 30.0, Some(&["zone-9"]))],
                "layout.gates[0].zones[0]",
                "zone-0, zone-1, zone-2",
            ),
            (
                vec![gate("g", 30.0, Some(&[]))],
                "layout.gates[0].zones",
                "allowed 1 to 64",
            ),
        ];
        for (gates, name, words) in cases {
            let e = with_gates(gates).expect_err(name).to_string();
            assert!(e.contains(name) && e.contains(words), "{name}: {e}");
        }
    }

    #[test]
    fn the_sample_s_curtain_stops_zone_1_and_a_mine_without_gates_writes_none() {
        let sample = koutzi_sample().unwrap();
        let gates = sample.gates();
        assert_eq!(gates.len(), 1);
        assert_eq!(
            (gates[0].name.as_str(), gates[0].zones[0].name.as_str()),
            ("curtain-30", "zone-1")
        );
        let none = with_gates(vec![]).unwrap();
        let text = toml::to_string(&none.to_file()).unwrap();
        assert!(!text.contains("gates"), "{text}");
    }
}
