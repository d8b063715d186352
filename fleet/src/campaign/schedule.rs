//! [`Schedule`]: which Stinger drills which site next. A site is drilled by one Stinger at a
//! time; with `assign = "auto"` a free Stinger takes the nearest undrilled site (ties: the
//! campaign's order), with an explicit table it takes the next of its own. Pure: the campaign
//! runner asks and reports, the schedule decides.

use std::collections::BTreeMap;

use super::file::{Assignment, Campaign, SiteRef};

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

#[derive(Debug, Clone)]
struct StingerSlot {
    station_m: f64,
    busy: bool,
    out: Option<String>,
}

/// The campaign's schedule.
#[derive(Debug, Clone)]
pub struct Schedule {
    sites: Vec<(SiteRef, SiteState)>,
    stingers: BTreeMap<String, StingerSlot>,
    assignment: Assignment,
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
                            busy: false,
                            out: None,
                        },
                    )
                })
                .collect(),
            assignment: campaign.assignment.clone(),
        }
    }

    /// Puts a Stinger at a station (where it really is, from its status).
    pub fn set_station(&mut self, stinger: &str, station_m: f64) {
        if let Some(s) = self.stingers.get_mut(stinger) {
            s.station_m = station_m;
        }
    }

    /// The next site for `stinger`, now marked active for it; `None` when it has nothing left
    /// (or is busy, or out of the campaign).
    pub fn take(&mut self, stinger: &str) -> Option<SiteRef> {
        let slot = self.stingers.get(stinger)?;
        if slot.busy || slot.out.is_some() {
            return None;
        }
        let here = slot.station_m;
        let index = match &self.assignment {
            Assignment::Auto => self
                .sites
                .iter()
                .enumerate()
                .filter(|(_, (_, st))| *st == SiteState::Pending)
                .min_by(|(i, (a, _)), (j, (b, _))| {
                    (a.station_m - here)
                        .abs()
                        .total_cmp(&(b.station_m - here).abs())
                        .then(i.cmp(j))
                })
                .map(|(i, _)| i),
            Assignment::Explicit(table) => table.get(stinger).and_then(|own| {
                own.iter().find_map(|id| {
                    self.sites
                        .iter()
                        .position(|(s, st)| &s.id == id && *st == SiteState::Pending)
                })
            }),
        }?;
        let (site, state) = &mut self.sites[index];
        *state = SiteState::Active(stinger.to_string());
        if let Some(s) = self.stingers.get_mut(stinger) {
            s.busy = true;
        }
        Some(site.clone())
    }

    /// The site `site` ended; its Stinger is free again and stands at the site if `moved`.
    pub fn finish(&mut self, site: &str, moved: bool) {
        let Some((s, state)) = self.sites.iter_mut().find(|(s, _)| s.id == site) else {
            return;
        };
        if let SiteState::Active(stinger) = state {
            if let Some(slot) = self.stingers.get_mut(stinger.as_str()) {
                slot.busy = false;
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
            s.busy = false;
        }
        let mut orphans = Vec::new();
        let any_left = self.stingers.values().any(|s| s.out.is_none());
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

    /// True once no site is pending or active.
    pub fn is_finished(&self) -> bool {
        self.sites.iter().all(|(_, st)| *st == SiteState::Done)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::file::{DrillSpec, RobotIds};
    use std::path::PathBuf;

    fn campaign(stations: &[(&str, f64)], assignment: Assignment) -> Campaign {
        Campaign {
            name: "t".into(),
            mine: PathBuf::from("m.toml"),
            namespace: "fleet".into(),
            sites: stations
                .iter()
                .map(|(id, st)| SiteRef {
                    id: id.to_string(),
                    station_m: *st,
                    depth_m: 0.05,
                    thrust_n: 300.0,
                    holes_rad: Vec::new(),
                })
                .collect(),
            robots: RobotIds {
                stingers: vec!["s1".into(), "s2".into()],
                deployers: vec!["d1".into()],
                support: vec![],
                arms: Default::default(),
            },
            assignment,
            drill: DrillSpec::default(),
            time_scale: 10.0,
            site_timeout_s: 100.0,
            mine_digest: None,
            drift: None,
        }
    }

    #[test]
    fn auto_takes_the_nearest_undrilled_site_one_stinger_at_a_time() {
        let c = campaign(
            &[
                ("far", 90.0),
                ("mid", 40.0),
                ("near", 10.0),
                ("near2", 12.0),
            ],
            Assignment::Auto,
        );
        let mut s = Schedule::new(&c, 0.0);
        assert_eq!(s.take("s1").unwrap().id, "near");
        // Busy until its site ends; the other takes the next nearest, never the same.
        assert!(s.take("s1").is_none());
        assert_eq!(s.take("s2").unwrap().id, "near2");
        s.finish("near", true);
        // s1 now stands at 10 m: mid (30 m away) before far (80 m away).
        assert_eq!(s.take("s1").unwrap().id, "mid");
        s.finish("mid", true);
        s.finish("near2", true);
        assert_eq!(s.take("s2").unwrap().id, "far");
        assert!(s.take("s1").is_none());
        assert!(!s.is_finished());
        s.finish("far", true);
        assert!(s.is_finished());
    }

    #[test]
    fn explicit_keeps_each_stingers_own_order() {
        let mut table = BTreeMap::new();
        table.insert("s1".to_string(), vec!["c".to_string(), "a".to_string()]);
        table.insert("s2".to_string(), vec!["b".to_string()]);
        let c = campaign(
            &[("a", 0.0), ("b", 5.0), ("c", 9.0)],
            Assignment::Explicit(table),
        );
        let mut s = Schedule::new(&c, 0.0);
        assert_eq!(s.take("s1").unwrap().id, "c");
        assert_eq!(s.take("s2").unwrap().id, "b");
        s.finish("b", true);
        assert!(s.take("s2").is_none(), "s2 has nothing else");
        s.finish("c", true);
        assert_eq!(s.take("s1").unwrap().id, "a");
    }

    #[test]
    fn a_retired_stinger_leaves_its_explicit_sites_orphaned_and_auto_sites_to_others() {
        let mut table = BTreeMap::new();
        table.insert("s1".to_string(), vec!["a".to_string(), "c".to_string()]);
        table.insert("s2".to_string(), vec!["b".to_string()]);
        let c = campaign(
            &[("a", 0.0), ("b", 5.0), ("c", 9.0)],
            Assignment::Explicit(table),
        );
        let mut s = Schedule::new(&c, 0.0);
        assert_eq!(s.take("s1").unwrap().id, "a");
        s.finish("a", false);
        let orphans = s.retire("s1", "agent gone");
        assert_eq!(orphans.len(), 1);
        assert_eq!(orphans[0].id, "c");
        assert_eq!(s.out_reason("s1"), Some("agent gone"));
        assert!(s.take("s1").is_none());

        let c = campaign(&[("a", 0.0), ("b", 5.0), ("c", 9.0)], Assignment::Auto);
        let mut s = Schedule::new(&c, 0.0);
        s.take("s1");
        s.finish("a", false);
        assert!(s.retire("s1", "fault").is_empty());
        assert_eq!(s.take("s2").unwrap().id, "b");
        // The last Stinger out: nobody can drill what is left.
        let orphans = s.retire("s2", "fault");
        assert_eq!(
            orphans.iter().map(|o| o.id.as_str()).collect::<Vec<_>>(),
            ["c"]
        );
    }
}
