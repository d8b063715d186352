//! Zone stops (`docs/fleet.md`, "Zone stop"): an order that stops every robot in one stretch
//! of the drift at once, as a mine's interlock does, and the fences a robot keeps until the
//! zone is cleared.
//!
//! The order travels as a Zenoh query on `{ns}/zone/{zone}/stop` (or `.../clear`) that every
//! robot answers (each declares a queryable on `{ns}/zone/*/*`), so the sender learns who
//! heard it. It carries the zone's extent: a robot needs no mine file to know whether it is in
//! the zone, only its own station. A robot that does not know its station takes every stop as
//! its own: stopping a robot that was elsewhere costs time, missing one in the zone costs a
//! collision.

use serde::{Deserialize, Serialize};

pub mod gate;
mod guard;
pub mod lease;
pub use guard::ZoneGuard;

use crate::keys::{validate_id, validate_namespace};
use crate::reject::{RejectCode, Rejected};

/// The most fences a robot keeps at once (one per zone of a long drift); more are refused.
pub const MAX_FENCES: usize = 256;
/// The widest margin an order may put around its zone, metres.
pub const MAX_MARGIN_M: f64 = 100.0;

/// What an order does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ZoneAction {
    /// Stop every robot in the zone and keep it stopped.
    Stop,
    /// Lift the zone's stop (each robot still needs its own `reset`).
    Clear,
}

impl ZoneAction {
    /// The key's last chunk.
    pub const fn name(self) -> &'static str {
        match self {
            ZoneAction::Stop => "stop",
            ZoneAction::Clear => "clear",
        }
    }
}

/// The key of `action` on `zone` under `ns`.
pub fn zone_key(ns: &str, zone: &str, action: ZoneAction) -> String {
    format!("{ns}/zone/{zone}/{}", action.name())
}

/// The key every robot's zone queryable is declared on.
pub fn zone_queryable_key(ns: &str) -> String {
    format!("{ns}/zone/*/*")
}

/// The key every robot answers its fences on: a robot starting asks it, so a stop sent
/// before it started holds it too (`{ns}/zone/fences`: one chunk, not an order's key).
pub fn fences_key(ns: &str) -> String {
    format!("{ns}/zone/fences")
}

/// Reads `{ns}/zone/{zone}/{action}`: the zone's name and the action, or why not.
pub fn parse_zone_key<'k>(ns: &str, key: &'k str) -> Result<(&'k str, ZoneAction), Rejected> {
    let bad = |why: String| Rejected {
        code: RejectCode::UnknownVerb,
        reason: format!("zone key {key:?}: {why}; allowed {ns}/zone/{{zone}}/stop or .../clear"),
    };
    let rest = key
        .strip_prefix(ns)
        .and_then(|r| r.strip_prefix("/zone/"))
        .ok_or_else(|| bad("not under the namespace's zone keys".into()))?;
    let (zone, action) = rest
        .split_once('/')
        .ok_or_else(|| bad("no action".into()))?;
    validate_id(zone).map_err(|e| Rejected {
        code: RejectCode::OutOfRange,
        reason: format!("zone: {e}"),
    })?;
    let action = match action {
        "stop" => ZoneAction::Stop,
        "clear" => ZoneAction::Clear,
        other => return Err(bad(format!("unknown action {other:?}"))),
    };
    Ok((zone, action))
}

/// A stop or clear order's payload.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ZoneOrder {
    /// Who sends it (a person or program, for every robot's event).
    pub by: String,
    /// Where the zone begins along the drift, metres (stop only).
    #[serde(default)]
    pub from_m: f64,
    /// Where it ends, metres (stop only; at least `from_m`).
    #[serde(default)]
    pub to_m: f64,
    /// How far outside the zone a robot still counts as in it, metres (its own length, a
    /// braced Stinger's legs): 0 to [`MAX_MARGIN_M`].
    #[serde(default)]
    pub margin_m: f64,
}

/// Checks who an order (or a gate's trip) says sent it: 1 to 64 printable characters.
pub fn check_sender(by: &str) -> Result<(), Rejected> {
    if by.is_empty() || by.len() > 64 || by.chars().any(char::is_control) {
        return Err(Rejected {
            code: RejectCode::OutOfRange,
            reason: format!("by {by:?} is out of range: allowed 1 to 64 printable characters"),
        });
    }
    Ok(())
}

impl ZoneOrder {
    /// Checks the order's fields for `action`, naming a bad field and its range.
    pub fn check(&self, action: ZoneAction) -> Result<(), Rejected> {
        let range = |field: &str, value: f64, allowed: &str| Rejected {
            code: RejectCode::OutOfRange,
            reason: format!("{field} = {value} is out of range: allowed {allowed}"),
        };
        check_sender(&self.by)?;
        if action == ZoneAction::Clear {
            return Ok(());
        }
        if !self.from_m.is_finite() {
            return Err(range("from_m", self.from_m, "a finite number"));
        }
        if !self.to_m.is_finite() || self.to_m < self.from_m {
            return Err(range(
                "to_m",
                self.to_m,
                &format!("finite, >= from_m ({})", self.from_m),
            ));
        }
        if !(0.0..=MAX_MARGIN_M).contains(&self.margin_m) {
            return Err(range(
                "margin_m",
                self.margin_m,
                &format!("0 ..= {MAX_MARGIN_M}"),
            ));
        }
        Ok(())
    }
}

/// A robot's answer to an order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ZoneAnswer {
    /// The robot, `{role}/{id}` (`stinger/s1`).
    pub robot: String,
    /// The zone.
    pub zone: String,
    /// The order.
    pub action: ZoneAction,
    /// Whether this robot is stopped by a zone now (this one or another).
    pub stopped: bool,
    /// The zone that stops it (`None`: none does).
    pub stopped_by_zone: Option<String>,
    /// Its station, metres (`None`: it does not know it).
    pub station_m: Option<f64>,
    /// In words.
    pub note: String,
}

/// A zone order a robot heard, or a stopped zone it came into: every robot's event (its
/// `zone` event), so each robot's log says who stopped or cleared what.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ZoneEvent {
    /// The zone.
    pub zone: String,
    /// The order (a robot that came into a stopped zone logs `stop`).
    pub action: ZoneAction,
    /// Who sent the order.
    pub by: String,
    /// Whether a zone stops this robot now.
    pub stopped: bool,
    /// Whether this event stopped it (it was free before).
    pub stopped_now: bool,
    /// Its station, metres (`None`: unknown).
    pub station_m: Option<f64>,
    /// In words.
    pub note: String,
    /// When the robot applied it (stopped, if it stopped it), by its wall clock: milliseconds
    /// since the Unix epoch (`None`: it has none). What a stop's delay is measured by.
    #[serde(default)]
    pub at_unix_ms: Option<u64>,
}

impl ZoneEvent {
    /// The event of an order's change to a robot, applied at `at_unix_ms` by its wall clock.
    pub fn of(change: &ZoneChange, by: &str, at_unix_ms: Option<u64>) -> Self {
        let a = &change.answer;
        ZoneEvent {
            at_unix_ms,
            zone: a.zone.clone(),
            action: a.action,
            by: by.to_string(),
            stopped: a.stopped,
            stopped_now: change.stop_now,
            station_m: a.station_m,
            note: a.note.clone(),
        }
    }

    /// The event in words.
    pub fn describe(&self) -> String {
        format!(
            "zone {} {} by {}: {}",
            self.zone,
            self.action.name(),
            self.by,
            self.note
        )
    }
}

/// A zone stopped, as a robot keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Fence {
    /// The zone.
    pub zone: String,
    /// Who stopped it.
    pub by: String,
    /// Its extent with the margin, metres.
    pub from_m: f64,
    /// Its extent's end with the margin, metres.
    pub to_m: f64,
}

impl Fence {
    /// The stop order that makes this fence (its margin inside the extent): how a fence
    /// learned from a peer is applied, checked like any order.
    pub fn as_order(&self) -> ZoneOrder {
        ZoneOrder {
            by: self.by.clone(),
            from_m: self.from_m,
            to_m: self.to_m,
            margin_m: 0.0,
        }
    }

    /// Whether a robot at `station_m` is held by it (an unknown station is).
    pub fn holds(&self, station_m: Option<f64>) -> bool {
        match station_m {
            Some(s) if s.is_finite() => self.from_m <= s && s <= self.to_m,
            // A robot that cannot say where it is may be anywhere.
            _ => true,
        }
    }
}

/// Fences heard from several robots, one per zone: where they differ, the widest extent any
/// gave (a fence learned only ever stops more), at most [`MAX_FENCES`].
pub fn merge_fences(heard: impl IntoIterator<Item = Fence>) -> Vec<Fence> {
    let mut out: Vec<Fence> = Vec::new();
    for f in heard {
        if let Some(o) = out.iter_mut().find(|o| o.zone == f.zone) {
            o.from_m = o.from_m.min(f.from_m);
            o.to_m = o.to_m.max(f.to_m);
        } else if out.len() < MAX_FENCES {
            out.push(f);
        }
    }
    out
}

/// What an order changed for a robot.
#[derive(Debug, Clone, PartialEq)]
pub struct ZoneChange {
    /// The robot was free and a fence holds it now: stop it.
    pub stop_now: bool,
    /// The answer to send.
    pub answer: ZoneAnswer,
}

/// The fences a robot keeps: every stopped zone, whether it is in it or not, so that it is
/// held as soon as it is in one (an order heard while it was elsewhere still holds it when it
/// arrives).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ZoneFences {
    fences: Vec<Fence>,
}

impl ZoneFences {
    /// The fences, oldest first.
    pub fn fences(&self) -> &[Fence] {
        &self.fences
    }

    /// The fence that holds a robot at `station_m`, if any.
    pub fn holding(&self, station_m: Option<f64>) -> Option<&Fence> {
        self.fences.iter().find(|f| f.holds(station_m))
    }

    /// Applies a checked order on `zone` to a robot (`robot`, at `station_m`).
    pub fn apply(
        &mut self,
        robot: &str,
        zone: &str,
        action: ZoneAction,
        order: &ZoneOrder,
        station_m: Option<f64>,
    ) -> Result<ZoneChange, Rejected> {
        order.check(action)?;
        let was_held = self.holding(station_m).is_some();
        match action {
            ZoneAction::Stop => {
                let fence = Fence {
                    zone: zone.to_string(),
                    by: order.by.clone(),
                    from_m: order.from_m - order.margin_m,
                    to_m: order.to_m + order.margin_m,
                };
                match self.fences.iter().position(|f| f.zone == zone) {
                    Some(i) => self.fences[i] = fence,
                    None if self.fences.len() >= MAX_FENCES => {
                        return Err(Rejected {
                            code: RejectCode::OutOfRange,
                            reason: format!(
                            "zone {zone}: {MAX_FENCES} zones are stopped already; clear one first"
                        ),
                        })
                    }
                    None => self.fences.push(fence),
                }
            }
            ZoneAction::Clear => self.fences.retain(|f| f.zone != zone),
        }
        let holding = self.holding(station_m).cloned();
        let note = match (&holding, action) {
            (Some(f), _) if station_m.is_none() => format!(
                "stopped by {} ({} stopped it): this robot does not know its station, so it \
                 takes every stop as its own",
                f.zone, f.by
            ),
            (Some(f), _) => format!(
                "stopped by {} ({} stopped it; {:.1} to {:.1} m with the margin)",
                f.zone, f.by, f.from_m, f.to_m
            ),
            (None, ZoneAction::Stop) => format!("not in {zone}: it keeps the fence"),
            (None, ZoneAction::Clear) if was_held => {
                format!("{zone} cleared by {}: reset the robot to move it", order.by)
            }
            (None, ZoneAction::Clear) => format!(
                "{zone} cleared by {}: no zone was stopping this robot",
                order.by
            ),
        };
        Ok(ZoneChange {
            stop_now: !was_held && holding.is_some(),
            answer: ZoneAnswer {
                robot: robot.to_string(),
                zone: zone.to_string(),
                action,
                stopped: holding.is_some(),
                stopped_by_zone: holding.map(|f| f.zone),
                station_m,
                note,
            },
        })
    }

    /// The change when a robot at `station_m` came into a stopped zone while free (it moved,
    /// or learnt its station): `None` if no fence holds it or it was held already.
    pub fn entered(
        &self,
        robot: &str,
        was_held: bool,
        station_m: Option<f64>,
    ) -> Option<(ZoneChange, String)> {
        if was_held {
            return None;
        }
        let f = self.holding(station_m)?;
        let note = format!(
            "came into stopped zone {} ({:.1} to {:.1} m with the margin) at {}",
            f.zone,
            f.from_m,
            f.to_m,
            station_m.map_or("an unknown station".into(), |s| format!("{s:.1} m"))
        );
        Some((
            ZoneChange {
                stop_now: true,
                answer: ZoneAnswer {
                    robot: robot.to_string(),
                    zone: f.zone.clone(),
                    action: ZoneAction::Stop,
                    stopped: true,
                    stopped_by_zone: Some(f.zone.clone()),
                    station_m,
                    note,
                },
            },
            f.by.clone(),
        ))
    }

    /// The refusal of a `reset` (or any motion) while a fence holds a robot at `station_m`.
    pub fn refusal(&self, verb: &str, station_m: Option<f64>) -> Option<Rejected> {
        self.holding(station_m).map(|f| Rejected {
            code: RejectCode::ZoneStopped,
            reason: format!(
                "{verb}: zone {} is stopped (by {}); clear it first (stingerctl zone clear {})",
                f.zone, f.by, f.zone
            ),
        })
    }
}

/// Checks a namespace and zone name for a tool that builds a zone key.
pub fn check_zone_name(ns: &str, zone: &str) -> Result<(), Rejected> {
    validate_namespace(ns)
        .and_then(|()| validate_id(zone))
        .map_err(|e| Rejected {
            code: RejectCode::OutOfRange,
            reason: format!("zone: {e}"),
        })
}

#[cfg(test)]
mod tests;
