//! Which work a free robot takes. A deployer: a site and a Stinger, the farthest site left on
//! its side of the depot first (with `assign = "auto"`; an explicit table's order otherwise),
//! only where no braced Stinger stands in its way and no other robot would be shut in behind
//! the Stinger it sets down. A support robot: the oldest need it can reach.

use super::world::{Job, Kind, SState, SiteState, Stage, World};
use super::Mode;
use crate::campaign::Assignment;
use crate::traffic::rules::{crossing, Block};

impl World {
    /// Where a deployer takes Stinger `s` from: the depot, or beside its brace.
    fn pickup_at(&self, s: usize) -> Option<f64> {
        match self.stingers[s].state {
            SState::Depot => Some(self.drift.depot_m),
            SState::Braced { station_m, .. } => {
                Some(self.drift.towards_depot(station_m, self.spec.standoff_m))
            }
            SState::Carried => None,
        }
    }

    /// True when Stinger `s` may be moved: at the depot, or braced with its drilling over,
    /// its need served, nobody else's.
    fn movable(&self, s: usize) -> bool {
        let st = &self.stingers[s];
        st.reserved_by.is_none()
            && st.need.is_none()
            && match st.state {
                SState::Depot => true,
                SState::Braced { drilling_until, .. } => {
                    drilling_until.is_none() && st.site.is_none()
                }
                SState::Carried => false,
            }
    }

    /// The pending sites a Stinger may take next: with `auto` the farthest left on each side of
    /// the depot (`auto`, computed once for every Stinger); with a table, its next own site.
    fn sites_for(&self, s: usize, auto: &[usize]) -> Vec<usize> {
        let pending = |y: usize| self.sites[y].1 == SiteState::Pending;
        match &self.assignment {
            Assignment::Auto => auto.to_vec(),
            Assignment::Explicit(table) => {
                let id = &self.stingers[s].id;
                table
                    .get(id)
                    .and_then(|own| {
                        own.iter()
                            .filter_map(|site| {
                                self.sites.iter().position(|(r, _, _)| &r.id == site)
                            })
                            .find(|y| self.sites[*y].1 != SiteState::Done)
                    })
                    .filter(|y| pending(*y))
                    .into_iter()
                    .collect()
            }
        }
    }

    /// The farthest pending sites on each side of the depot (what `auto` takes next; ties all).
    fn farthest_pending(&self) -> Vec<usize> {
        if matches!(self.assignment, Assignment::Explicit(_)) {
            return Vec::new();
        }
        let depot = self.drift.depot_m;
        let mut out = Vec::new();
        for side in 0..2 {
            let order = &self.far_order[side][self.far_done[side]..];
            let mut best: Option<f64> = None;
            for &y in order {
                let d = (self.sites[y].0.station_m - depot).abs();
                if best.is_some_and(|b| d < b - 1e-9) {
                    break;
                }
                if self.sites[y].1 == SiteState::Pending {
                    best.get_or_insert(d);
                    out.push(y);
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// Every station a robot other than `me` is at or bound for.
    fn others_at(&self, me: usize) -> Vec<f64> {
        let mut out = Vec::new();
        for (i, r) in self.movers.iter().enumerate() {
            if i == me {
                continue;
            }
            out.push(r.pos);
            if let super::world::Act::Moving { to_m, .. } = r.act {
                out.push(to_m);
            }
            if let Some(j) = &r.job {
                if let Some(s) = j.stinger {
                    out.extend(self.pickup_at(s));
                }
                if let Some(y) = j.site {
                    out.push(self.sites[y].0.station_m);
                }
            }
        }
        out
    }

    /// Why Stinger `s` may not be set down at site `y` by deployer `m` now (traffic only).
    fn placement_refused(&self, m: usize, s: usize, y: usize, blocks: &[Block]) -> Option<String> {
        let id = &self.movers[m].id;
        let at = self.sites[y].0.station_m;
        let from = self.pickup_at(s)?;
        let own = self.stingers[s].id.as_str();
        let others: Vec<Block> = blocks
            .iter()
            .filter(|b| b.stinger != own)
            .cloned()
            .collect();
        if let Some(b) = crossing(blocks, id, self.movers[m].pos, from) {
            return Some(format!(
                "{} is braced at {:.1} m on the way",
                b.stinger, b.station_m
            ));
        }
        let stop = self.drift.towards_depot(at, self.spec.standoff_m);
        if let Some(b) = crossing(&others, id, from, stop) {
            return Some(format!(
                "{} is braced at {:.1} m on the way",
                b.stinger, b.station_m
            ));
        }
        if let Some(b) = others
            .iter()
            .find(|b| (b.station_m - at).abs() < self.spec.spacing_m)
        {
            return Some(format!("{} is braced at {:.1} m", b.stinger, b.station_m));
        }
        if self
            .others_at(m)
            .iter()
            .any(|p| self.drift.at_or_beyond(at, *p))
        {
            return Some("another robot is beyond it".into());
        }
        let depot = self.drift.depot_m;
        for n in self.needs.iter().filter(|n| n.served.is_none()) {
            if let Some(x) = self.pickup_at(n.stinger) {
                let reachable = crossing(blocks, "", depot, x).is_none();
                if reachable && n.stinger != s && self.drift.at_or_beyond(at, x) {
                    return Some(format!(
                        "{} beyond it waits for supplies",
                        self.stingers[n.stinger].id
                    ));
                }
            }
        }
        None
    }

    /// The Stingers deployer `m` may move: the first movable one at the depot (they are all
    /// alike), and each movable braced one (in traffic, only the nearest braced on either side
    /// of the deployer: the others are behind it).
    fn candidates(&self, m: usize) -> Vec<usize> {
        let here = self.movers[m].pos;
        let mut out: Vec<usize> = (0..self.stingers.len())
            .find(|s| self.stingers[*s].state == SState::Depot && self.movable(*s))
            .into_iter()
            .collect();
        let braced = (0..self.stingers.len()).filter_map(|s| match self.stingers[s].state {
            SState::Braced { station_m, .. } => Some((s, station_m)),
            _ => None,
        });
        if self.spec.mode == Mode::Free {
            out.extend(braced.filter(|(s, _)| self.movable(*s)).map(|(s, _)| s));
            return out;
        }
        let mut left: Option<(usize, f64)> = None;
        let mut right = left;
        for (s, at) in braced {
            if at <= here && left.is_none_or(|(_, l)| at > l) {
                left = Some((s, at));
            }
            if at > here && right.is_none_or(|(_, r)| at < r) {
                right = Some((s, at));
            }
        }
        out.extend(
            [left, right]
                .into_iter()
                .flatten()
                .map(|(s, _)| s)
                .filter(|s| self.movable(*s)),
        );
        out
    }

    /// A deployer's next work: the farthest site it may take, with the nearest Stinger that
    /// can go there.
    pub(super) fn choose_placement(&self, m: usize) -> Option<Job> {
        let blocks = self.blocks_now();
        let here = self.movers[m].pos;
        let depot = self.drift.depot_m;
        let mut best: Option<(f64, f64, usize, usize)> = None;
        let candidates = self.candidates(m);
        if candidates.is_empty() {
            return None;
        }
        let auto = self.farthest_pending();
        for s in candidates {
            for y in self.sites_for(s, &auto) {
                if self.spec.mode == Mode::Traffic
                    && self.placement_refused(m, s, y, &blocks).is_some()
                {
                    continue;
                }
                let far = (self.sites[y].0.station_m - depot).abs();
                let near = (self.pickup_at(s).unwrap_or(here) - here).abs();
                let better = match best {
                    None => true,
                    Some((bf, bn, by, bs)) => {
                        (far, -near, std::cmp::Reverse(y), std::cmp::Reverse(s)).partial_cmp(&(
                            bf,
                            -bn,
                            std::cmp::Reverse(by),
                            std::cmp::Reverse(bs),
                        )) == Some(std::cmp::Ordering::Greater)
                    }
                };
                if better {
                    best = Some((far, near, y, s));
                }
            }
        }
        let (_, _, y, s) = best?;
        Some(Job {
            stage: Stage::ToPickup,
            stinger: Some(s),
            site: Some(y),
            need: None,
        })
    }

    /// A support robot's next work: the oldest need nobody serves that it can reach.
    pub(super) fn choose_need(&self, m: usize) -> Option<Job> {
        let blocks = self.blocks_now();
        let id = &self.movers[m].id;
        let here = self.movers[m].pos;
        let n = (0..self.needs.len()).find(|n| {
            let need = &self.needs[*n];
            if need.served.is_some() || need.claimed_by.is_some() {
                return false;
            }
            let Some(x) = self.pickup_at(need.stinger) else {
                return false;
            };
            self.spec.mode == Mode::Free || crossing(&blocks, id, here, x).is_none()
        })?;
        Some(Job {
            stage: Stage::ToStinger,
            stinger: Some(self.needs[n].stinger),
            site: None,
            need: Some(n),
        })
    }

    /// Why a need of Stinger `s` was never served.
    pub(super) fn why_unserved(&self, s: usize) -> String {
        let blocks = self.blocks_now();
        let depot = self.drift.depot_m;
        let x = self.pickup_at(s).unwrap_or(depot);
        match crossing(&blocks, "", depot, x) {
            Some(b) => format!(
                "{} at {:.1} m is behind {} braced at {:.1} m",
                self.stingers[s].id, x, b.stinger, b.station_m
            ),
            None if !self.movers.iter().any(|m| m.kind == Kind::Support) => {
                "no support robot".into()
            }
            None => "still open at the end".into(),
        }
    }

    /// Why site `y` was never drilled.
    pub(super) fn why_not_reached(&self, y: usize) -> String {
        let blocks = self.blocks_now();
        let depot = self.drift.depot_m;
        let stop = self
            .drift
            .towards_depot(self.sites[y].0.station_m, self.spec.standoff_m);
        if let Some(b) = crossing(&blocks, "", depot, stop) {
            return format!(
                "the way from the depot passes {} braced at {:.1} m",
                b.stinger, b.station_m
            );
        }
        if let Assignment::Explicit(table) = &self.assignment {
            let site = &self.sites[y].0.id;
            if let Some((owner, _)) = table.iter().find(|(_, own)| own.contains(site)) {
                if let Some(s) = self.stingers.iter().position(|st| &st.id == owner) {
                    if let Some(x) = self.pickup_at(s) {
                        if let Some(b) = crossing(&blocks, "", depot, x) {
                            return format!(
                                "its Stinger {owner} at {x:.1} m is behind {} braced at {:.1} m",
                                b.stinger, b.station_m
                            );
                        }
                    }
                }
            }
        }
        "no Stinger could be brought to it".into()
    }
}
