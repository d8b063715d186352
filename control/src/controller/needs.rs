//! Needs: a consumable (battery energy, drilling fluid, bit life) below its threshold is a need,
//! raised once as `NeedRaised` and listed in [`super::Controller::needs`] until it is met
//! (`NeedMet`: the level is back above the threshold plus a hysteresis, after a refill or swap).
//! A `hold` is the other kind: raised when a slip starts while nobody holds the body (the robot
//! faults, motors and bit stopped, its gears keeping the brace; the holder is asked to grip),
//! met when a holder reports a full grip; until then `reset` is refused, so nothing moves.
//!
//! Levels are shares of full: battery energy and fluid of the backend's full levels
//! ([`crate::backend::SensorTraits::full_consumables`]: the simulator's `PowerSpec`), the bit of
//! its life left (1 - wear). A backend that reports no consumables (serial protocol v1) or no
//! full levels has no needs.

use serde::{Deserialize, Serialize};
use stinger_proto::fleet::{Need, Supply};
use stinger_proto::mission::{EventKind, FaultReason};
use stinger_proto::Consumables;

use super::config_error::ConfigError;
use super::Controller;

/// A need is met once its level is this much (share of full) above its threshold, so a level
/// that wobbles around the threshold raises it once.
pub const NEED_HYSTERESIS: f64 = 0.02;

/// The share of a full grip that meets a `hold` need.
pub const HOLD_THRESHOLD: f64 = 1.0;

/// The thresholds below which the robot asks for a consumable, as shares of full.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NeedsConfig {
    /// Battery energy below this share of a full battery.
    pub battery_below: f64,
    /// Drilling fluid below this share of a full tank.
    pub fluid_below: f64,
    /// Bit life (1 - wear) below this share: 0.2 asks for a bit worn beyond 0.8.
    pub bit_life_below: f64,
}

impl Default for NeedsConfig {
    fn default() -> Self {
        Self {
            battery_below: 0.2,
            fluid_below: 0.2,
            bit_life_below: 0.2,
        }
    }
}

impl NeedsConfig {
    /// Check every field: each threshold in 0 ..= 0.9 (room for the hysteresis below 1).
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (field, v) in [
            ("needs.battery_below", self.battery_below),
            ("needs.fluid_below", self.fluid_below),
            ("needs.bit_life_below", self.bit_life_below),
        ] {
            if !(0.0..=0.9).contains(&v) {
                return Err(ConfigError::OutOfRange {
                    field,
                    value: v,
                    allowed: "0 ..= 0.9".into(),
                });
            }
        }
        Ok(())
    }

    /// The threshold of `supply`.
    pub fn threshold(&self, supply: Supply) -> f64 {
        match supply {
            Supply::Battery => self.battery_below,
            Supply::Fluid => self.fluid_below,
            Supply::Bit => self.bit_life_below,
            // A hold is met by a full grip, nothing less.
            Supply::Hold => HOLD_THRESHOLD,
        }
    }
}

/// The level of `supply` as a share of full, if it can be told.
pub fn level(supply: Supply, now: &Consumables, full: &Consumables) -> Option<f64> {
    let share = |v: f64, full: f64| (full > 0.0).then(|| (v / full).clamp(0.0, 1.0));
    match supply {
        Supply::Battery => share(now.battery_energy_j, full.battery_energy_j),
        Supply::Fluid => share(now.drilling_fluid_l, full.drilling_fluid_l),
        Supply::Bit => Some((1.0 - now.bit_wear).clamp(0.0, 1.0)),
        // Not a consumable: the holder's report tells it.
        Supply::Hold => None,
    }
}

/// A fault about to be entered: a slip while the body rests on its brace alone (braced or
/// drilling, no holder gripping fully) asks for a hold. The motors stop (the bit too) as for
/// any fault and the gears keep the brace; the brace is no longer verified, so after the grip
/// and a reset it rests `open`, to be braced (handed over) again or released.
pub(super) fn on_fault(c: &mut Controller, reason: &FaultReason) {
    let slip = matches!(
        reason,
        FaultReason::LegSlipping { .. } | FaultReason::ContactLost { .. }
    );
    let unheld = c.holder.reported.is_none_or(|f| f < HOLD_THRESHOLD - 1e-9);
    if slip && unheld && c.phase.is_braced_family() {
        raise_hold(c);
        for leg in c.legs.iter_mut() {
            leg.hard_braced = false;
        }
    }
}

/// A slip started while nobody holds the body: ask for a hold (once).
fn raise_hold(c: &mut Controller) {
    if c.needs.iter().any(|n| n.supply == Supply::Hold) {
        return;
    }
    let level = c.holder.reported.unwrap_or(0.0);
    c.needs.push(Need {
        supply: Supply::Hold,
        level,
        threshold: HOLD_THRESHOLD,
    });
    c.emit(EventKind::NeedRaised {
        supply: Supply::Hold,
        level,
        threshold: HOLD_THRESHOLD,
    });
    // The holder, where one speaks to this robot, is asked to grip fully again.
    super::handover::request(c, 1.0);
}

/// A holder reported: a full grip meets an open `hold` need.
pub(super) fn update_hold(c: &mut Controller) {
    let Some(i) = c.needs.iter().position(|n| n.supply == Supply::Hold) else {
        return;
    };
    let level = c.holder.reported.unwrap_or(0.0);
    if level >= HOLD_THRESHOLD - 1e-9 {
        c.needs.remove(i);
        c.emit(EventKind::NeedMet {
            supply: Supply::Hold,
        });
    } else {
        c.needs[i].level = level;
    }
}

/// Raise and meet needs from a frame's consumables.
pub(super) fn update(c: &mut Controller, now: Option<Consumables>) {
    let (Some(now), Some(full)) = (now, c.full_consumables) else {
        return;
    };
    for supply in Supply::CONSUMABLES {
        let Some(level) = level(supply, &now, &full) else {
            continue;
        };
        if level.is_nan() {
            continue;
        }
        let threshold = c.config.needs.threshold(supply);
        let open = c.needs.iter().position(|n| n.supply == supply);
        match open {
            None if level < threshold => {
                c.needs.push(Need {
                    supply,
                    level,
                    threshold,
                });
                c.emit(EventKind::NeedRaised {
                    supply,
                    level,
                    threshold,
                });
            }
            Some(i) if level >= threshold + NEED_HYSTERESIS => {
                c.needs.remove(i);
                c.emit(EventKind::NeedMet { supply });
            }
            Some(i) => c.needs[i].level = level,
            None => {}
        }
    }
}
