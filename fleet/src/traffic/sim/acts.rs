//! What a robot does when an act ends, and how an idle robot goes on (the dispatch): its work's
//! next drive asked for now; refused while it stands in a lane, it drives back to its refuge
//! with what it already holds, so no robot ever waits in a lane.

use super::world::{Act, Job, Kind, SState, SiteState, Stage, World};
use super::{BlockSpan, Mode};
use crate::traffic::rules::{Refusal, Stop};

impl World {
    /// Robot `m`'s drive or act ended now.
    pub(super) fn act_ended(&mut self, m: usize) {
        let now = self.now;
        let t = self.spec.times;
        if let Act::Moving { to_m, .. } = self.movers[m].act {
            self.movers[m].pos = to_m;
        }
        let was_moving = matches!(self.movers[m].act, Act::Moving { .. });
        self.movers[m].act = Act::Idle;
        if was_moving && self.movers[m].retreating {
            self.movers[m].retreating = false;
            return;
        }
        let Some(job) = self.movers[m].job.clone() else {
            return;
        };
        let busy = |s: f64| Act::Busy { end_s: now + s };
        let stinger = job.stinger;
        let next = match job.stage {
            Stage::ToPickup => Some((Stage::Grip, busy(t.grip_s))),
            Stage::Grip => {
                let braced = stinger
                    .is_some_and(|s| matches!(self.stingers[s].state, SState::Braced { .. }));
                if braced {
                    Some((Stage::Release, busy(t.release_s)))
                } else {
                    Some((Stage::Lift, busy(t.lift_s)))
                }
            }
            Stage::Release => Some((Stage::Lift, busy(t.lift_s))),
            Stage::Lift => {
                if let Some(s) = stinger {
                    self.lifted(s);
                }
                Some((Stage::ToSite, Act::Idle))
            }
            Stage::ToSite => {
                if let (Some(s), Some(y)) = (stinger, job.site) {
                    self.set_down(m, s, y);
                }
                Some((Stage::SetDown, busy(t.set_down_s)))
            }
            Stage::SetDown => Some((Stage::Hold, busy(t.brace_s))),
            Stage::Hold => {
                if let Some(s) = stinger {
                    if let SState::Braced { station_m, .. } = self.stingers[s].state {
                        self.stingers[s].state = SState::Braced {
                            station_m,
                            drilling_until: Some(now + t.drill_s),
                        };
                    }
                    self.stingers[s].reserved_by = None;
                }
                None
            }
            Stage::ToStinger => Some((Stage::Swap, busy(t.swap_s))),
            Stage::Swap => {
                if let Some(n) = job.need {
                    let by = self.movers[m].id.clone();
                    self.needs[n].served = Some((now, by));
                    let s = self.needs[n].stinger;
                    if self.stingers[s].need == Some(n) {
                        self.stingers[s].need = None;
                    }
                }
                None
            }
            Stage::Home => None,
        };
        match next {
            Some((stage, act)) => {
                self.movers[m].act = act;
                if let Some(j) = &mut self.movers[m].job {
                    j.stage = stage;
                }
            }
            None => self.movers[m].job = None,
        }
    }

    /// A Stinger lifted on board: its block ends.
    fn lifted(&mut self, s: usize) {
        if let Some(b) = self.stingers[s].block.take() {
            self.blocks[b].to_s = Some(self.now);
        }
        self.stingers[s].state = SState::Carried;
    }

    /// Robot `m` sets Stinger `s` down at site `y`: braced there from now (the block begins
    /// with the set-down, before the hand-over).
    fn set_down(&mut self, m: usize, s: usize, y: usize) {
        let station_m = self.sites[y].0.station_m;
        self.stingers[s].state = SState::Braced {
            station_m,
            drilling_until: None,
        };
        self.stingers[s].site = Some(y);
        self.stingers[s].block = Some(self.blocks.len());
        self.blocks.push(BlockSpan {
            stinger: self.stingers[s].id.clone(),
            station_m,
            from_s: self.now,
            to_s: None,
        });
        let run = &mut self.sites[y].2;
        run.placed_s = Some(self.now);
        run.stinger = Some(self.stingers[s].id.clone());
        run.deployer = Some(self.movers[m].id.clone());
    }

    /// Every idle robot goes on where it can, again while one did (a grant may free what
    /// another waits for).
    pub(super) fn dispatch(&mut self) {
        for _ in 0..=4 * self.movers.len() + 4 {
            let mut moved = false;
            for m in 0..self.movers.len() {
                if self.movers[m].act == Act::Idle {
                    moved |= self.go_on(m);
                }
            }
            if !moved {
                break;
            }
        }
    }

    /// Robot `m`, idle: takes work if it has none, then asks for its next drive. True if it
    /// started something.
    fn go_on(&mut self, m: usize) -> bool {
        if self.movers[m].job.is_none() {
            let job = match self.movers[m].kind {
                Kind::Deployer => self.choose_placement(m),
                Kind::Support => self.choose_need(m),
            };
            let job = job.or_else(|| {
                (self.movers[m].pos != self.drift.depot_m).then_some(Job {
                    stage: Stage::Home,
                    stinger: None,
                    site: None,
                    need: None,
                })
            });
            let Some(job) = job else {
                return false;
            };
            self.take_job(m, &job);
            self.movers[m].job = Some(job);
        }
        let Some(stop) = self.next_stop(m) else {
            return false;
        };
        let here = self.movers[m].pos;
        let to = match stop {
            Stop::Rest(r) => self.drift.refuges[r].station_m,
            Stop::Work(q) => q,
        };
        if to == here {
            // Already there: the drive is done at once.
            self.movers[m].act = Act::Moving {
                end_s: self.now,
                to_m: here,
            };
            self.end_wait(m);
            return true;
        }
        match self.start_move(m, stop) {
            Ok(()) => true,
            Err(Refusal::Wait(why)) => {
                if self.spec.mode == Mode::Traffic && self.in_lane(m) {
                    let home = self.movers[m].refuge;
                    if self.start_move(m, Stop::Rest(home)).is_ok() {
                        self.movers[m].retreating = true;
                        return true;
                    }
                }
                let zones = self.drift.zones_between(here, to);
                self.wait(m, zones, &why);
                false
            }
            Err(Refusal::Blocked { .. }) => {
                // The schedule never asks this; drop the work rather than wait for ever.
                self.drop_job(m);
                false
            }
        }
    }

    /// Where robot `m`'s work takes it next, if it drives.
    fn next_stop(&self, m: usize) -> Option<Stop> {
        let job = self.movers[m].job.as_ref()?;
        let off = self.spec.standoff_m;
        let at_stinger = |s: usize| match self.stingers[s].state {
            SState::Depot => Some(Stop::Rest(self.drift.depot)),
            SState::Braced { station_m, .. } => {
                Some(Stop::Work(self.drift.towards_depot(station_m, off)))
            }
            SState::Carried => None,
        };
        match job.stage {
            Stage::ToPickup | Stage::ToStinger => at_stinger(job.stinger?),
            Stage::ToSite => {
                let y = self.sites[job.site?].0.station_m;
                Some(Stop::Work(self.drift.towards_depot(y, off)))
            }
            Stage::Home => Some(Stop::Rest(self.drift.depot)),
            _ => None,
        }
    }

    /// Marks what a chosen job takes: its site, its Stinger, its need.
    fn take_job(&mut self, m: usize, job: &Job) {
        let id = self.movers[m].id.clone();
        if let Some(y) = job.site {
            self.sites[y].1 = SiteState::Active;
        }
        if let (Some(s), Stage::ToPickup) = (job.stinger, job.stage) {
            self.stingers[s].reserved_by = Some(id.clone());
        }
        if let Some(n) = job.need {
            self.needs[n].claimed_by = Some(id);
        }
    }

    /// Gives robot `m`'s work back (before it has lifted anything).
    fn drop_job(&mut self, m: usize) {
        let Some(job) = self.movers[m].job.take() else {
            return;
        };
        if job.stage == Stage::ToSite {
            // A Stinger on board stays with its deployer: keep the job (it cannot happen by the
            // schedule's checks; kept so nothing is lost).
            self.movers[m].job = Some(job);
            return;
        }
        if let Some(y) = job.site {
            self.sites[y].1 = SiteState::Pending;
        }
        if let Some(s) = job.stinger {
            self.stingers[s].reserved_by = None;
        }
        if let Some(n) = job.need {
            self.needs[n].claimed_by = None;
        }
    }
}
