//! [`Schedule`]: which Stinger drills which site next. A site is drilled by one Stinger at a
//! time; with an explicit table a Stinger takes the next of its own. With `assign = "auto"` the
//! schedule knows that a braced Stinger spans the drift wall to wall (`docs/fleet.md`, "The
//! schedule knows braced Stingers block"): a free Stinger takes the **farthest** site left
//! from the depot that it can reach, so no Stinger is set down between the depot and a site
//! still to drill; a Stinger behind another braced one (nearer the depot on its side) waits
//! until that one has moved; no site is taken whose way crosses a braced Stinger or that lies
//! within [`SPACING_M`] of one; with several deployers, no site is taken nearer the depot than
//! one still being placed on its side. Pure: the campaign runner asks and reports, the
//! schedule decides.

use std::collections::BTreeMap;

use super::file::{Assignment, Campaign, SiteRef};

/// No Stinger is set down closer than this to a braced one, metres (a site there waits for
/// that Stinger, which drills it itself or moves away first).
pub const SPACING_M: f64 = 1.5;

/// A Stinger this close to the depot's station stands at the depot (it blocks nobody).
const AT_DEPOT_M: f64 = 1e-6;

/// Where a site stands in the schedule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SiteState {
    /// Nobody has taken it.
    Pending,
    /// This Stinger is on it.
    Active(String),
    /// It ended (drilled, skipped or failed: the result says which).
    Done,
}

/// What the schedule tells a free Stinger.
#[derive(Debug, Clone, PartialEq)]
pub enum Take {
    /// This site, now active for it.
    Site(SiteRef),
    /// Sites are left but none it can take now (why, in words): ask again once another
    /// Stinger's site ends.
    Wait(String),
    /// Nothing left for it, ever (why, in words).
    Done(String),
}

#[derive(Debug, Clone)]
struct StingerSlot {
    station_m: f64,
    out: Option<String>,
    /// While it is on a site (busy): that site's station.
    bound_m: Option<f64>,
}

/// The campaign's schedule.
#[derive(Debug, Clone)]
pub struct Schedule {
    sites: Vec<(SiteRef, SiteState)>,
    stingers: BTreeMap<String, StingerSlot>,
    assignment: Assignment,
    depot_m: f64,
    /// More than one deployer: one may still be out placing a Stinger.
    deployers: usize,
}

impl Schedule {
    /// A schedule for `campaign`, every Stinger at `start_station_m` (the depot).
    pub fn new(campaign: &Campaign, start_station_m: f64) -> Self {
        Self {
            sites: campaign
                .sites
                .iter()
                .map(|s| (s.clone(), SiteState::Pending))
                .collect(),
            stingers: campaign
                .robots
                .stingers
                .iter()
                .map(|id| {
                    (
                        id.clone(),
                        StingerSlot {
                            station_m: start_station_m,
                            out: None,
                            bound_m: None,
                        },
                    )
                })
                .collect(),
            assignment: campaign.assignment.clone(),
            depot_m: start_station_m,
            deployers: campaign.robots.deployers.len(),
        }
    }

    /// Puts a Stinger at a station (where it really is, from its status).
    pub fn set_station(&mut self, stinger: &str, station_m: f64) {
        if let Some(s) = self.stingers.get_mut(stinger) {
            s.station_m = station_m;
        }
    }

    /// The next site for `stinger`, now marked active for it, or why not.
    pub fn take(&mut self, stinger: &str) -> Take {
        let Some(slot) = self.stingers.get(stinger) else {
            return Take::Done(format!("{stinger} is not in the campaign"));
        };
        if let Some(why) = &slot.out {
            return Take::Done(format!("out of the campaign: {why}"));
        }
        if slot.bound_m.is_some() {
            return Take::Wait("on a site already".into());
        }
        let pick = match &self.assignment {
            Assignment::Auto => self.farthest_reachable(stinger),
            Assignment::Explicit(table) => match table.get(stinger).and_then(|own| {
                own.iter().find_map(|id| {
                    self.sites
                        .iter()
                        .position(|(s, st)| &s.id == id && *st == SiteState::Pending)
                })
            }) {
                Some(i) => Ok(i),
                None => Err(Take::Done("no site of its own left".into())),
            },
        };
        let index = match pick {
            Ok(i) => i,
            Err(t) => return t,
        };
        let (site, state) = &mut self.sites[index];
        *state = SiteState::Active(stinger.to_string());
        if let Some(s) = self.stingers.get_mut(stinger) {
            s.bound_m = Some(site.station_m);
        }
        Take::Site(site.clone())
    }

    /// True when `stinger` stands behind a Stinger out of the campaign (with `auto`: no
    /// deployer reaches it again).
    fn shut_in(&self, stinger: &str) -> bool {
        if !matches!(self.assignment, Assignment::Auto) {
            return false;
        }
        let (dist, side) = self.depot_offset(self.stingers[stinger].station_m);
        self.stingers.iter().any(|(id, s)| {
            let (d, sd) = self.depot_offset(s.station_m);
            id != stinger && s.out.is_some() && side != 0 && sd == side && d < dist
        })
    }

    /// How far from the depot, and on which side (`-1`, `0`, `1`).
    fn depot_offset(&self, station_m: f64) -> (f64, i8) {
        let d = station_m - self.depot_m;
        let side = if d.abs() <= AT_DEPOT_M {
            0
        } else if d > 0.0 {
            1
        } else {
            -1
        };
        (d.abs(), side)
    }

    /// Where the other Stingers stand across the drift (not at the depot): a busy one both
    /// where it is and where it is bound, an idle or retired one where it stands.
    fn braced_others(&self, stinger: &str) -> Vec<(&str, f64)> {
        let mut out = Vec::new();
        for (id, s) in self
            .stingers
            .iter()
            .filter(|(id, _)| id.as_str() != stinger)
        {
            for at in [Some(s.station_m), s.bound_m].into_iter().flatten() {
                if self.depot_offset(at).1 != 0 {
                    out.push((id.as_str(), at));
                }
            }
        }
        out
    }

    /// The farthest pending site on one side of the depot that `stinger` can reach without
    /// crossing a braced Stinger, or what to tell it.
    fn farthest_reachable(&self, stinger: &str) -> Result<usize, Take> {
        if !self.sites.iter().any(|(_, st)| *st == SiteState::Pending) {
            return Err(Take::Done("no site left".into()));
        }
        let here = self.stingers[stinger].station_m;
        let (dist, side) = self.depot_offset(here);
        let others = self.braced_others(stinger);
        // Behind another braced Stinger (nearer the depot on its side): no deployer reaches
        // it until that one has moved; for good if that one is out of the campaign.
        if let Some((id, at)) = others
            .iter()
            .filter(|(_, at)| {
                let (d, s) = self.depot_offset(*at);
                side != 0 && s == side && d < dist
            })
            .min_by(|a, b| {
                self.depot_offset(a.1)
                    .0
                    .total_cmp(&self.depot_offset(b.1).0)
            })
        {
            let words = format!("{stinger} at {here:.1} m is behind {id} braced at {at:.1} m");
            return Err(
                match self.stingers.get(*id).and_then(|s| s.out.as_deref()) {
                    Some(why) => Take::Done(format!("{words}, out of the campaign ({why})")),
                    None => Take::Wait(words),
                },
            );
        }
        // Far first, strictly, on each side: a nearer site taken while a farther one waits
        // would shut that one in.
        let mut farthest: BTreeMap<i8, (usize, f64)> = BTreeMap::new();
        for (i, (site, st)) in self.sites.iter().enumerate() {
            if *st == SiteState::Pending {
                let (d, side) = self.depot_offset(site.station_m);
                let e = farthest.entry(side).or_insert((i, d));
                if d > e.1 {
                    *e = (i, d);
                }
            }
        }
        let mut why_not = None;
        let mut best: Option<(usize, f64)> = None;
        for &(i, _) in farthest.values() {
            let site = &self.sites[i].0;
            let y = site.station_m;
            let (lo, hi) = (here.min(y), here.max(y));
            let blocked = others
                .iter()
                .find(|(_, at)| (*at > lo && *at < hi) || (*at - y).abs() < SPACING_M);
            // With several deployers another may still be out placing a Stinger beyond it.
            let placing = (self.deployers > 1)
                .then(|| {
                    self.stingers.iter().find(|(id, s)| {
                        id.as_str() != stinger
                            && s.bound_m.is_some_and(|b| {
                                let (bd, bs) = self.depot_offset(b);
                                let (yd, ys) = self.depot_offset(y);
                                bs == ys && bd > yd
                            })
                    })
                })
                .flatten();
            match (blocked, placing) {
                (Some((id, at)), _) => {
                    why_not.get_or_insert(format!("site {} is past {id} at {at:.1} m", site.id));
                }
                (None, Some((id, _))) => {
                    why_not.get_or_insert(format!(
                        "site {} waits for {id} to be placed beyond it",
                        site.id
                    ));
                }
                (None, None) => {
                    let d = self.depot_offset(y).0;
                    if best.is_none_or(|(_, bd)| d > bd) {
                        best = Some((i, d));
                    }
                }
            }
        }
        match best {
            Some((i, _)) => Ok(i),
            None => Err(Take::Wait(
                why_not.unwrap_or_else(|| "every site left is taken".into()),
            )),
        }
    }

    /// The site `site` ended; its Stinger is free again and stands at the site if `moved`.
    pub fn finish(&mut self, site: &str, moved: bool) {
        let Some((s, state)) = self.sites.iter_mut().find(|(s, _)| s.id == site) else {
            return;
        };
        if let SiteState::Active(stinger) = state {
            if let Some(slot) = self.stingers.get_mut(stinger.as_str()) {
                slot.bound_m = None;
                if moved {
                    slot.station_m = s.station_m;
                }
            }
        }
        *state = SiteState::Done;
    }

    /// Takes `stinger` out of the campaign (lost, or not recovered) for `reason`. With an
    /// explicit table its pending sites can be drilled by nobody: they are returned, marked
    /// done, for the runner to record as failed. With `auto` the others take them.
    pub fn retire(&mut self, stinger: &str, reason: &str) -> Vec<SiteRef> {
        if let Some(s) = self.stingers.get_mut(stinger) {
            s.out = Some(reason.to_string());
            s.bound_m = None;
        }
        let mut orphans = Vec::new();
        // A Stinger behind one out of the campaign is shut in for good: it counts as none.
        let any_left = self
            .stingers
            .keys()
            .any(|id| self.stingers[id].out.is_none() && !self.shut_in(id));
        if let Assignment::Explicit(table) = &self.assignment {
            if let Some(own) = table.get(stinger) {
                for (site, state) in &mut self.sites {
                    if own.contains(&site.id) && *state == SiteState::Pending {
                        *state = SiteState::Done;
                        orphans.push(site.clone());
                    }
                }
            }
        }
        if !any_left {
            for (site, state) in &mut self.sites {
                if *state == SiteState::Pending {
                    *state = SiteState::Done;
                    orphans.push(site.clone());
                }
            }
        }
        orphans
    }

    /// Why `stinger` is out of the campaign, if it is.
    pub fn out_reason(&self, stinger: &str) -> Option<&str> {
        self.stingers.get(stinger).and_then(|s| s.out.as_deref())
    }

    /// Where each site stands, in the campaign's order.
    pub fn sites(&self) -> impl Iterator<Item = (&SiteRef, &SiteState)> {
        self.sites.iter().map(|(s, st)| (s, st))
    }

    /// Where each Stinger out in the drift blocks it: the site it is bound for or on, else
    /// where it stands if not at the depot (a Stinger out of the campaign still stands there).
    pub fn blocking_stations(&self) -> Vec<(String, f64)> {
        self.stingers
            .iter()
            .filter_map(|(id, s)| {
                let at = s.bound_m.or_else(|| {
                    ((s.station_m - self.depot_m).abs() > AT_DEPOT_M).then_some(s.station_m)
                })?;
                Some((id.clone(), at))
            })
            .collect()
    }

    /// True once no site is pending or active.
    pub fn is_finished(&self) -> bool {
        self.sites.iter().all(|(_, st)| *st == SiteState::Done)
    }
}

#[cfg(test)]
mod tests;
