//! What the simulation records as it goes (reservations held, waits with their reasons) and
//! the report it yields at the end.

use super::world::{SiteState, World};
use super::{HoldSpan, NeedRun, SimReport, SiteEnd, WaitSpan};
use crate::traffic::table::WaitReason;

impl World {
    pub(super) fn release_zone(&mut self, robot: &str, z: usize) {
        if self.table.release_zone(robot, z) {
            let name = self.drift.zones[z].name.clone();
            self.close_hold(robot, &name);
        }
    }

    pub(super) fn release_slot(&mut self, robot: &str, r: usize) {
        if self.table.release_slot(robot, r) {
            let name = format!("{} place", self.drift.refuges[r].name);
            self.close_hold(robot, &name);
        }
    }

    pub(super) fn close_hold(&mut self, robot: &str, resource: &str) {
        if let Some(from_s) = self
            .open_holds
            .remove(&(robot.to_string(), resource.to_string()))
        {
            self.holds.push(HoldSpan {
                robot: robot.to_string(),
                resource: resource.to_string(),
                from_s,
                to_s: self.now,
            });
        }
    }

    pub(super) fn open_hold(&mut self, robot: &str, resource: String) {
        self.open_holds
            .entry((robot.to_string(), resource))
            .or_insert(self.now);
    }

    /// Robot `m` waits, at a refuge, for `why`.
    pub(super) fn wait(&mut self, m: usize, zones: Vec<usize>, why: &WaitReason) {
        let id = self.movers[m].id.clone();
        let for_place = matches!(why, WaitReason::RefugeFull { .. });
        self.queue.wait(&id, self.now, zones, for_place);
        let text = why.to_string();
        match &self.movers[m].waiting {
            Some((_, r)) if *r == text => {}
            Some(_) => {
                self.end_wait(m);
                self.movers[m].waiting = Some((self.now, text));
            }
            None => self.movers[m].waiting = Some((self.now, text)),
        }
    }

    /// Robot `m`'s wait, if any, is over.
    pub(super) fn end_wait(&mut self, m: usize) {
        let id = self.movers[m].id.clone();
        self.queue.done(&id);
        if let Some((from_s, reason)) = self.movers[m].waiting.take() {
            if self.now > from_s {
                self.waits.push(WaitSpan {
                    robot: id,
                    station_m: self.movers[m].pos,
                    from_s,
                    to_s: self.now,
                    reason,
                });
            }
        }
    }

    pub(super) fn into_report(mut self) -> SimReport {
        let end = self.now;
        let open: Vec<((String, String), f64)> =
            std::mem::take(&mut self.open_holds).into_iter().collect();
        for ((robot, resource), from_s) in open {
            self.holds.push(HoldSpan {
                robot,
                resource,
                from_s,
                to_s: end,
            });
        }
        let deadlock: Vec<String> = self
            .movers
            .iter()
            .filter_map(|m| match (&m.waiting, &m.job) {
                (Some((since, why)), _) => {
                    Some(format!("{} waits since {since:.1} s: {why}", m.id))
                }
                (None, Some(job)) => {
                    Some(format!("{} stopped in its work ({:?})", m.id, job.stage))
                }
                (None, None) => None,
            })
            .collect();
        let needs = self
            .needs
            .iter()
            .map(|n| NeedRun {
                stinger: self.stingers[n.stinger].id.clone(),
                raised_s: n.raised_s,
                served: n.served.clone(),
                unserved: n.served.is_none().then(|| self.why_unserved(n.stinger)),
            })
            .collect();
        let sites = self
            .sites
            .iter()
            .enumerate()
            .map(|(y, (_, state, run))| {
                let mut run = run.clone();
                if *state != SiteState::Done {
                    run.outcome = SiteEnd::NotReached {
                        reason: self.why_not_reached(y),
                    };
                }
                run
            })
            .collect();
        SimReport {
            mode: self.spec.mode,
            end_s: end,
            tracks: self
                .movers
                .iter()
                .map(|m| (m.id.clone(), m.track.clone()))
                .collect(),
            holds: self.holds,
            waits: self.waits,
            blocks: self.blocks,
            sites,
            needs,
            deadlock,
            events: self.events,
        }
    }
}
