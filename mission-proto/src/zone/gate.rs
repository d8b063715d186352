//! A gate on the fleet's network (`docs/fleet.md`, "Gates"): a light curtain or interlocked
//! door that, tripped, sends a zone stop for each zone it guards. In the simulated fleet its
//! beam is broken by a query on `{ns}/gate/{gate}/trip` (`stingerctl gate trip`); the gate
//! answers what its stop did. The stop latches: clearing it is a person's `zone clear`.

use serde::{Deserialize, Serialize};

use crate::keys::validate_id;
use crate::reject::{RejectCode, Rejected};

/// The longest gate name: the stop it sends says `gate/{name}`, and an order's `by` is at most
/// 64 characters.
pub const MAX_GATE_NAME: usize = 48;

/// The key a gate's beam is broken on.
pub fn gate_trip_key(ns: &str, gate: &str) -> String {
    format!("{ns}/gate/{gate}/trip")
}

/// Who the stops of gate `gate` are sent by (every robot's `zone` event names it).
pub fn gate_sender(gate: &str) -> String {
    format!("gate/{gate}")
}

/// Checks a gate's name: a key chunk of at most [`MAX_GATE_NAME`] characters.
pub fn check_gate_name(gate: &str) -> Result<(), Rejected> {
    let bad = |why: String| Rejected {
        code: RejectCode::OutOfRange,
        reason: format!("gate: {why}"),
    };
    validate_id(gate).map_err(|e| bad(e.to_string()))?;
    if gate.len() > MAX_GATE_NAME {
        return Err(bad(format!(
            "{gate:?} has {} characters; allowed 1 to {MAX_GATE_NAME}",
            gate.len()
        )));
    }
    Ok(())
}

/// One zone a gate stops, with its extent along the drift.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GateZone {
    /// The zone's name.
    pub zone: String,
    /// Where it begins, metres.
    pub from_m: f64,
    /// Where it ends, metres.
    pub to_m: f64,
}

/// A gate as its device runs it: its name, where it is, the zones it stops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GateSpec {
    /// Its name.
    pub name: String,
    /// Where it watches the drift, metres.
    pub station_m: f64,
    /// The zones it stops.
    pub zones: Vec<GateZone>,
    /// The margin its stops put round each zone, metres.
    pub margin_m: f64,
}

/// A trip's payload: what broke the beam (a simulated input says who sent it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct GateTrip {
    /// Who or what broke the beam, 1 to 64 printable characters.
    pub by: String,
}

impl GateTrip {
    /// Checks the trip's fields, naming a bad one and its range.
    pub fn check(&self) -> Result<(), Rejected> {
        super::check_sender(&self.by)
    }
}

/// What one zone's stop did, as the gate heard it back.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GateZoneResult {
    /// The zone.
    pub zone: String,
    /// Robots that answered and that a stop holds now (`stinger/s1`).
    pub stopped: Vec<String>,
    /// Robots that answered and are outside it (they keep the fence).
    pub outside: Vec<String>,
    /// Robots present that did not answer.
    pub silent: Vec<String>,
    /// Robots that refused the stop, each in words.
    pub refused: Vec<String>,
    /// Answers not counted (from a session that does not speak for its robot), in words.
    pub not_counted: Vec<String>,
    /// Why the stop could not be sent at all, if it could not.
    pub error: Option<String>,
}

/// A gate's answer to its trip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct GateAnswer {
    /// The gate.
    pub gate: String,
    /// Who broke the beam (the trip's `by`).
    pub tripped_by: String,
    /// When the gate sent its stops, by its wall clock (ms since the Unix epoch).
    pub at_unix_ms: Option<u64>,
    /// Per zone, what its stop did.
    pub zones: Vec<GateZoneResult>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gate_name_that_would_not_fit_its_stop_s_sender_is_refused() {
        assert!(check_gate_name("curtain-30").is_ok());
        let long = "g".repeat(MAX_GATE_NAME + 1);
        let e = check_gate_name(&long).unwrap_err();
        assert!(e.reason.contains("allowed 1 to 48"), "{e:?}");
        assert!(check_gate_name("a/b").is_err());
        assert!(gate_sender(&"g".repeat(MAX_GATE_NAME)).len() <= 64);
    }

    #[test]
    fn a_trip_without_a_sender_is_refused_naming_the_field() {
        assert!(GateTrip { by: "ana".into() }.check().is_ok());
        for bad in ["", "a\nb"] {
            let e = GateTrip { by: bad.into() }.check().unwrap_err();
            assert!(e.reason.starts_with("by "), "{e:?}");
        }
        let e = GateTrip { by: "x".repeat(65) }.check().unwrap_err();
        assert_eq!(e.code, RejectCode::OutOfRange);
    }
}
