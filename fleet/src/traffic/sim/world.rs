//! The simulation's state and event loop: robots start moves only at events (a grant needs
//! something freed, and things are freed only at events), so time jumps from one event to the
//! next: a drive's end, a zone let go on the way, an act's end, a drill's end.

use std::collections::BTreeMap;

use super::{
    BlockSpan, HoldSpan, Mode, SimError, SimFleet, SimSpec, SiteEnd, SiteRun, TrackPoint, WaitSpan,
};
use crate::campaign::SiteRef;
use crate::traffic::rules::{Block, Queue};
use crate::traffic::table::{Claim, Reservations};
use crate::traffic::zones::{Drift, Place};

/// What kind of mobile robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    Deployer,
    Support,
}

/// The steps of a robot's work.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Stage {
    ToPickup,
    Grip,
    Release,
    Lift,
    ToSite,
    SetDown,
    Hold,
    ToStinger,
    Swap,
    Home,
}

/// A robot's work: a Stinger to a site, a need to serve, or home to the depot.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Job {
    pub stage: Stage,
    /// The Stinger (index) it concerns.
    pub stinger: Option<usize>,
    /// The site (index) it places at.
    pub site: Option<usize>,
    /// The need (index) it serves.
    pub need: Option<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Act {
    /// Deciding: at a refuge, or at a work place in a lane between two acts.
    Idle,
    /// Driving; ends at `end_s`.
    Moving { end_s: f64, to_m: f64 },
    /// Working in place; ends at `end_s`.
    Busy { end_s: f64 },
}

#[derive(Debug, Clone)]
pub(super) struct Mover {
    pub id: String,
    pub kind: Kind,
    pub pos: f64,
    pub act: Act,
    pub job: Option<Job>,
    /// The refuge it has a place in (where it stands, or stands aside next).
    pub refuge: usize,
    /// Driving back to its refuge, its job kept.
    pub retreating: bool,
    /// The wait under way: since, reason.
    pub waiting: Option<(f64, String)>,
    pub track: Vec<TrackPoint>,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) enum SState {
    /// At the depot, stowed.
    Depot,
    /// On a deployer.
    Carried,
    /// Braced at a station; drilling until, if it drills.
    Braced {
        station_m: f64,
        drilling_until: Option<f64>,
    },
}

#[derive(Debug, Clone)]
pub(super) struct Sting {
    pub id: String,
    pub state: SState,
    pub drilled: u32,
    /// The deployer that will move it.
    pub reserved_by: Option<String>,
    /// Its open need (index).
    pub need: Option<usize>,
    /// The site it is drilling (index).
    pub site: Option<usize>,
    /// Its block span under way (index).
    pub block: Option<usize>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum SiteState {
    Pending,
    Active,
    Done,
}

pub(super) struct Need {
    pub stinger: usize,
    pub raised_s: f64,
    pub claimed_by: Option<String>,
    pub served: Option<(f64, String)>,
}

pub(super) struct World {
    pub spec: SimSpec,
    pub drift: Drift,
    pub table: Reservations,
    pub queue: Queue,
    pub movers: Vec<Mover>,
    pub stingers: Vec<Sting>,
    pub sites: Vec<(SiteRef, SiteState, SiteRun)>,
    pub needs: Vec<Need>,
    pub assignment: crate::campaign::Assignment,
    /// Zones to let go on the way: (time, robot index, zone).
    pub(super) releases: Vec<(f64, usize, usize)>,
    pub(super) holds: Vec<HoldSpan>,
    pub(super) open_holds: BTreeMap<(String, String), f64>,
    pub(super) waits: Vec<WaitSpan>,
    pub blocks: Vec<BlockSpan>,
    pub now: f64,
    pub(super) events: usize,
    /// The sites on each side of the depot (the face's side first), farthest first, and how
    /// many of each list's head are done (so `auto`'s farthest site left is found at once).
    pub far_order: [Vec<usize>; 2],
    pub far_done: [usize; 2],
}

impl World {
    pub fn new(mine: &crate::mine::Mine, fleet: &SimFleet, spec: &SimSpec) -> World {
        let drift = mine.drift();
        let depot = drift.depot;
        let depot_m = drift.depot_m;
        let mover = |id: &String, kind| Mover {
            id: id.clone(),
            kind,
            pos: depot_m,
            act: Act::Idle,
            job: None,
            refuge: depot,
            retreating: false,
            waiting: None,
            track: vec![TrackPoint {
                time_s: 0.0,
                station_m: depot_m,
                place: drift.refuges[depot].name.clone(),
            }],
        };
        let mut movers: Vec<Mover> = fleet
            .deployers
            .iter()
            .map(|d| mover(d, Kind::Deployer))
            .chain(fleet.support.iter().map(|s| mover(s, Kind::Support)))
            .collect();
        movers.sort_by(|a, b| a.id.cmp(&b.id));
        let mut w = World {
            table: Reservations::new(&drift),
            queue: Queue::default(),
            stingers: fleet
                .stingers
                .iter()
                .map(|id| Sting {
                    id: id.clone(),
                    state: SState::Depot,
                    drilled: 0,
                    reserved_by: None,
                    need: None,
                    site: None,
                    block: None,
                })
                .collect(),
            sites: fleet
                .sites
                .iter()
                .map(|s| {
                    let run = SiteRun {
                        site: s.id.clone(),
                        station_m: s.station_m,
                        stinger: None,
                        deployer: None,
                        placed_s: None,
                        drilled_s: None,
                        outcome: SiteEnd::NotReached {
                            reason: "not begun".into(),
                        },
                    };
                    (s.clone(), SiteState::Pending, run)
                })
                .collect(),
            needs: Vec::new(),
            assignment: fleet.assignment.clone(),
            releases: Vec::new(),
            holds: Vec::new(),
            open_holds: BTreeMap::new(),
            waits: Vec::new(),
            blocks: Vec::new(),
            now: 0.0,
            events: 0,
            spec: spec.clone(),
            far_order: far_order(&fleet.sites, drift.depot_m),
            far_done: [0, 0],
            drift,
            movers: Vec::new(),
        };
        for m in &mut movers {
            if w.spec.mode == Mode::Traffic {
                let _ = w.table.grant(
                    &m.id,
                    &Claim {
                        zones: Vec::new(),
                        slot: Some(depot),
                    },
                );
            }
            let key = (
                m.id.clone(),
                format!("{} place", w.drift.refuges[depot].name),
            );
            w.open_holds.insert(key, 0.0);
        }
        w.movers = movers;
        w
    }

    /// Every braced Stinger, and every placement chosen and not yet set down (owned by its
    /// deployer). None in [`Mode::Free`].
    pub fn blocks_now(&self) -> Vec<Block> {
        if self.spec.mode == Mode::Free {
            return Vec::new();
        }
        let mut out: Vec<Block> = self
            .stingers
            .iter()
            .filter_map(|s| match s.state {
                SState::Braced { station_m, .. } => Some(Block {
                    stinger: s.id.clone(),
                    station_m,
                    owner: None,
                }),
                _ => None,
            })
            .collect();
        for m in &self.movers {
            if let Some(Job {
                stage: Stage::ToPickup | Stage::Grip | Stage::Release | Stage::Lift | Stage::ToSite,
                stinger: Some(s),
                site: Some(y),
                ..
            }) = &m.job
            {
                out.push(Block {
                    stinger: self.stingers[*s].id.clone(),
                    station_m: self.sites[*y].0.station_m,
                    owner: Some(m.id.clone()),
                });
            }
        }
        out
    }

    /// The event loop: decide, jump to the next event, apply it; until nothing is left.
    pub fn run(&mut self) -> Result<(), SimError> {
        loop {
            self.dispatch();
            let Some(t) = self.next_event() else {
                break;
            };
            self.events += 1;
            if self.events > self.spec.max_events {
                return Err(SimError::TooLong(self.spec.max_events));
            }
            self.now = t;
            self.apply_events();
        }
        Ok(())
    }

    fn next_event(&self) -> Option<f64> {
        let movers = self.movers.iter().filter_map(|m| match m.act {
            Act::Moving { end_s, .. } | Act::Busy { end_s } => Some(end_s),
            Act::Idle => None,
        });
        let releases = self.releases.iter().map(|r| r.0);
        let drills = self.stingers.iter().filter_map(|s| match s.state {
            SState::Braced {
                drilling_until: Some(t),
                ..
            } => Some(t),
            _ => None,
        });
        movers
            .chain(releases)
            .chain(drills)
            .fold(None, |a: Option<f64>, t| Some(a.map_or(t, |a| a.min(t))))
    }

    fn apply_events(&mut self) {
        let now = self.now;
        let due: Vec<(f64, usize, usize)> = self
            .releases
            .iter()
            .copied()
            .filter(|r| r.0 <= now)
            .collect();
        self.releases.retain(|r| r.0 > now);
        for (_, m, z) in due {
            let id = self.movers[m].id.clone();
            self.release_zone(&id, z);
        }
        for s in 0..self.stingers.len() {
            if let SState::Braced {
                drilling_until: Some(t),
                station_m,
            } = self.stingers[s].state
            {
                if t <= now {
                    self.stingers[s].state = SState::Braced {
                        station_m,
                        drilling_until: None,
                    };
                    self.drilled(s);
                }
            }
        }
        for m in 0..self.movers.len() {
            let end = match self.movers[m].act {
                Act::Moving { end_s, .. } | Act::Busy { end_s } => end_s,
                Act::Idle => continue,
            };
            if end <= now {
                self.act_ended(m);
            }
        }
    }

    /// A Stinger's drilling ended: its site is drilled; a need every so many sites.
    fn drilled(&mut self, s: usize) {
        let now = self.now;
        let st = &mut self.stingers[s];
        st.drilled += 1;
        if let Some(y) = st.site.take() {
            let (_, state, run) = &mut self.sites[y];
            *state = SiteState::Done;
            run.drilled_s = Some(now);
            run.outcome = SiteEnd::Drilled;
            for side in 0..2 {
                let order = &self.far_order[side];
                while self.far_done[side] < order.len()
                    && self.sites[order[self.far_done[side]]].1 == SiteState::Done
                {
                    self.far_done[side] += 1;
                }
            }
        }
        let every = self.spec.needs_every_sites;
        let supported = self.movers.iter().any(|m| m.kind == Kind::Support);
        if supported && every > 0 && st.drilled.is_multiple_of(every) {
            st.need = Some(self.needs.len());
            self.needs.push(Need {
                stinger: s,
                raised_s: now,
                claimed_by: None,
                served: None,
            });
        }
    }

    /// True when robot `m` stands in a lane (not in a refuge).
    pub fn in_lane(&self, m: usize) -> bool {
        matches!(self.drift.place_of(self.movers[m].pos), Place::Zone(_))
    }
}

/// The sites on the face's side of the depot (at it included) and on the portal's side, each
/// farthest from the depot first (the campaign's order on a tie).
fn far_order(sites: &[SiteRef], depot_m: f64) -> [Vec<usize>; 2] {
    let side = |right: bool| {
        let mut v: Vec<usize> = (0..sites.len())
            .filter(|y| (sites[*y].station_m >= depot_m) == right)
            .collect();
        v.sort_by(|a, b| {
            let (da, db) = (
                (sites[*a].station_m - depot_m).abs(),
                (sites[*b].station_m - depot_m).abs(),
            );
            db.total_cmp(&da).then(a.cmp(b))
        });
        v
    };
    [side(true), side(false)]
}
