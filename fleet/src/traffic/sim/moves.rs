//! A robot's drive: granted by the rules (or, without traffic, at once), its track through each
//! place, and the zones it lets go as it leaves them.

use super::world::{Act, World};
use super::{Mode, TrackPoint};
use crate::traffic::rules::{plan_move, Refusal, Stop};
use crate::traffic::trip::Trip;

impl World {
    /// Starts robot `m`'s drive to `stop`, now, if the rules allow it (grants it); `Err` with
    /// why not. In [`Mode::Free`] every move is allowed.
    pub(super) fn start_move(&mut self, m: usize, stop: Stop) -> Result<(), Refusal> {
        let id = self.movers[m].id.clone();
        let from = self.movers[m].pos;
        if self.spec.mode == Mode::Free {
            let to = match stop {
                Stop::Rest(r) => self.drift.refuges[r].station_m,
                Stop::Work(q) => q,
            };
            let refuge = match stop {
                Stop::Rest(r) => r,
                Stop::Work(_) => self.drift.depot,
            };
            self.movers[m].refuge = refuge;
            self.drive(m, from, to, &[]);
            return Ok(());
        }
        let blocks = self.blocks_now();
        let plan = plan_move(&self.drift, &self.table, &id, from, stop, &blocks)?;
        // The retreat to its own refuge uses what it holds: no queue to respect.
        let own = matches!(stop, Stop::Rest(r) if r == self.movers[m].refuge);
        if !own {
            if let Some(why) = self.queue.ahead(&id, &self.drift, &plan.claim.zones) {
                return Err(Refusal::Wait(why));
            }
        }
        if let Err(why) = self.table.grant(&id, &plan.claim) {
            return Err(Refusal::Wait(why));
        }
        for &z in &plan.claim.zones {
            let name = self.drift.zones[z].name.clone();
            self.open_hold(&id, name);
        }
        if let Some(r) = plan.claim.slot {
            let name = format!("{} place", self.drift.refuges[r].name);
            self.open_hold(&id, name);
        }
        // What it held and needs no more: its old refuge place, zones off its new claim.
        let mut claimed = vec![false; self.drift.zones.len()];
        for &z in &plan.claim.zones {
            claimed[z] = true;
        }
        for z in self.table.zones_of(&id) {
            if !claimed[z] {
                self.release_zone(&id, z);
            }
        }
        for r in self.table.slots_of(&id) {
            if Some(r) != plan.claim.slot {
                self.release_slot(&id, r);
            }
        }
        self.movers[m].refuge = plan.refuge;
        self.end_wait(m);
        let mut kept = vec![false; self.drift.zones.len()];
        for &z in &plan.keep {
            kept[z] = true;
        }
        let passed: Vec<usize> = plan
            .claim
            .zones
            .iter()
            .copied()
            .filter(|z| !kept[*z])
            .collect();
        self.drive(m, plan.from_m, plan.to_m, &passed);
        Ok(())
    }

    /// The drive itself: the track through each place, zones in `passed` let go as it leaves
    /// them.
    pub(super) fn drive(&mut self, m: usize, from: f64, to: f64, passed: &[usize]) {
        let trip = Trip::new(&self.spec.drive, from, to, self.now);
        // Where it stood until now: the drive begins here.
        let start = self.drift.name_of(self.drift.place_of(from)).to_string();
        self.movers[m].track.push(TrackPoint {
            time_s: self.now,
            station_m: from,
            place: start,
        });
        // Every boundary between places on the way, in the order it meets them.
        let mut cuts: Vec<f64> = Vec::new();
        for z in &self.drift.zones {
            cuts.extend([z.from_m, z.to_m]);
        }
        cuts.retain(|c| (*c > from.min(to)) && (*c < from.max(to)));
        cuts.sort_by(|a, b| a.total_cmp(b));
        cuts.dedup();
        if to < from {
            cuts.reverse();
        }
        for c in &cuts {
            let t = trip.time_at(*c);
            // Just past the boundary: the place it enters.
            let ahead = c + (to - from).signum() * 1e-9;
            let place = self.drift.name_of(self.drift.place_of(ahead)).to_string();
            self.movers[m].track.push(TrackPoint {
                time_s: t,
                station_m: *c,
                place,
            });
        }
        for &z in passed {
            let zone = &self.drift.zones[z];
            let exit = if to >= from { zone.to_m } else { zone.from_m };
            self.releases.push((trip.time_at(exit), m, z));
        }
        let place = self.drift.name_of(self.drift.place_of(to)).to_string();
        self.movers[m].track.push(TrackPoint {
            time_s: trip.end_s(),
            station_m: to,
            place,
        });
        self.movers[m].act = Act::Moving {
            end_s: trip.end_s(),
            to_m: to,
        };
    }
}
