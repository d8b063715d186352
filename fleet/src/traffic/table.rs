//! [`Reservations`]: which robot holds which zone, and who has a place in which refuge. A claim
//! ([`Claim`]: zones and at most one refuge place) is granted whole or not at all.

use serde::{Deserialize, Serialize};

use super::zones::Drift;

/// What a robot asks for before it moves: every zone on its way (and where it will work and
/// stand aside), and a place in the refuge it will stand aside in.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Claim {
    /// Zones, by index.
    pub zones: Vec<usize>,
    /// A place in this refuge, by index.
    pub slot: Option<usize>,
}

/// Why a robot waits.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum WaitReason {
    /// A zone on its way is held by another robot.
    ZoneHeld {
        /// The zone.
        zone: String,
        /// Its holder.
        by: String,
    },
    /// The refuge it must stand aside in is full.
    RefugeFull {
        /// The refuge.
        refuge: String,
    },
    /// An earlier request for the same zones goes first.
    Queued {
        /// The robot whose request is older.
        behind: String,
        /// The zone both want.
        zone: String,
    },
}

impl std::fmt::Display for WaitReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WaitReason::ZoneHeld { zone, by } => write!(f, "{zone} held by {by}"),
            WaitReason::RefugeFull { refuge } => write!(f, "{refuge} is full"),
            WaitReason::Queued { behind, zone } => {
                write!(f, "behind {behind}'s older request for {zone}")
            }
        }
    }
}

/// The reservation table.
#[derive(Debug, Clone, PartialEq)]
pub struct Reservations {
    zone_names: Vec<String>,
    refuge_names: Vec<String>,
    zones: Vec<Option<String>>,
    slots: Vec<Vec<String>>,
    capacity: Vec<Option<u32>>,
}

impl Reservations {
    /// An empty table for `drift`.
    pub fn new(drift: &Drift) -> Self {
        Self {
            zone_names: drift.zones.iter().map(|z| z.name.clone()).collect(),
            refuge_names: drift.refuges.iter().map(|r| r.name.clone()).collect(),
            zones: vec![None; drift.zones.len()],
            slots: vec![Vec::new(); drift.refuges.len()],
            capacity: drift.refuges.iter().map(|r| r.capacity).collect(),
        }
    }

    /// Who holds zone `z`.
    pub fn zone_holder(&self, z: usize) -> Option<&str> {
        self.zones.get(z).and_then(|h| h.as_deref())
    }

    /// Who has a place in refuge `r`.
    pub fn slot_holders(&self, r: usize) -> &[String] {
        self.slots.get(r).map(Vec::as_slice).unwrap_or(&[])
    }

    /// The first thing that stops `robot` being granted `claim` (its own holdings count as
    /// free for it), or `None`.
    pub fn obstacle(&self, robot: &str, claim: &Claim) -> Option<WaitReason> {
        for &z in &claim.zones {
            match self.zones.get(z) {
                Some(Some(by)) if by != robot => {
                    return Some(WaitReason::ZoneHeld {
                        zone: self.zone_names[z].clone(),
                        by: by.clone(),
                    })
                }
                _ => {}
            }
        }
        if let Some(r) = claim.slot {
            let held = self.slots.get(r)?;
            let mine = held.iter().any(|h| h == robot);
            let full = self.capacity[r].is_some_and(|c| held.len() as u32 >= c);
            if !mine && full {
                return Some(WaitReason::RefugeFull {
                    refuge: self.refuge_names[r].clone(),
                });
            }
        }
        None
    }

    /// Grants `claim` to `robot` whole, or nothing and why.
    pub fn grant(&mut self, robot: &str, claim: &Claim) -> Result<(), WaitReason> {
        if let Some(why) = self.obstacle(robot, claim) {
            return Err(why);
        }
        for &z in &claim.zones {
            if let Some(h) = self.zones.get_mut(z) {
                *h = Some(robot.to_string());
            }
        }
        if let Some(r) = claim.slot {
            if let Some(held) = self.slots.get_mut(r) {
                if !held.iter().any(|h| h == robot) {
                    held.push(robot.to_string());
                }
            }
        }
        Ok(())
    }

    /// `robot` lets zone `z` go; false if it did not hold it.
    pub fn release_zone(&mut self, robot: &str, z: usize) -> bool {
        match self.zones.get_mut(z) {
            Some(h) if h.as_deref() == Some(robot) => {
                *h = None;
                true
            }
            _ => false,
        }
    }

    /// `robot` gives its place in refuge `r` up; false if it had none.
    pub fn release_slot(&mut self, robot: &str, r: usize) -> bool {
        let Some(held) = self.slots.get_mut(r) else {
            return false;
        };
        let before = held.len();
        held.retain(|h| h != robot);
        held.len() != before
    }

    /// The zones `robot` holds, by index.
    pub fn zones_of(&self, robot: &str) -> Vec<usize> {
        (0..self.zones.len())
            .filter(|z| self.zones[*z].as_deref() == Some(robot))
            .collect()
    }

    /// The refuges `robot` has a place in, by index.
    pub fn slots_of(&self, robot: &str) -> Vec<usize> {
        (0..self.slots.len())
            .filter(|r| self.slots[*r].iter().any(|h| h == robot))
            .collect()
    }
}
