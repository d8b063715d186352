//! The rule a robot follows to move (`docs/fleet.md`, "Traffic"): before it moves it holds,
//! in one grant, every zone from where it is to where it goes, and, when it goes to work in a
//! lane, the zones from there back to a refuge on the depot's side and a place in that refuge
//! ([`plan_move`]). No route crosses a braced Stinger ([`Block`]). Requests are served oldest
//! first where they want the same zones ([`Queue`]).

use serde::{Deserialize, Serialize};

use super::table::{Claim, Reservations, WaitReason};
use super::zones::{Drift, Place};

/// A Stinger braced across the drift (or about to be: a placement under way), which no
/// route crosses but its own deployer's (`owner`, until it sets the Stinger down).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Block {
    /// The Stinger.
    pub stinger: String,
    /// Where it is (or will be) braced, metres.
    pub station_m: f64,
    /// The deployer whose own routes it does not stop (a placement not yet set down).
    pub owner: Option<String>,
}

/// Where a move ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// Standing aside in refuge `i`.
    Rest(usize),
    /// Working at a station (in a lane or a refuge).
    Work(f64),
}

/// A move the rules allow, with what it must hold.
#[derive(Debug, Clone, PartialEq)]
pub struct MovePlan {
    /// Where it starts, metres.
    pub from_m: f64,
    /// Where it stops, metres.
    pub to_m: f64,
    /// Everything it holds from the grant: the zones on the way and to its refuge, its place
    /// in the refuge.
    pub claim: Claim,
    /// The zones it still holds once it stands at `to_m` (where it works and its way to the
    /// refuge); the others it lets go as it leaves them.
    pub keep: Vec<usize>,
    /// The refuge it stands aside in afterwards.
    pub refuge: usize,
}

/// Why a move is not made now.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Refusal {
    /// It would pass a braced Stinger: not a wait, the way is shut until that Stinger goes.
    Blocked {
        /// The Stinger.
        stinger: String,
        /// Where it is braced.
        station_m: f64,
    },
    /// The move waits for this.
    Wait(WaitReason),
}

/// The first block a move from `a` to `b` by `robot` would pass or run into (a block at
/// either end counts: a robot stands beside a Stinger, never at it).
pub fn crossing<'a>(blocks: &'a [Block], robot: &str, a: f64, b: f64) -> Option<&'a Block> {
    let (lo, hi) = (a.min(b), a.max(b));
    blocks
        .iter()
        .filter(|k| k.owner.as_deref() != Some(robot))
        .find(|k| k.station_m >= lo && k.station_m <= hi && lo != hi)
}

/// The move of `robot` from `from_m` to `stop`, if the blocks allow it and the table can
/// grant its claim now (its own holdings count as free); the refuge for work in a lane is the
/// nearest on the depot's side with room and no braced Stinger in the way, the depot (room for
/// every robot) at the latest; then, for a robot shut in beyond a braced Stinger, the nearest
/// other.
pub fn plan_move(
    drift: &Drift,
    table: &Reservations,
    robot: &str,
    from_m: f64,
    stop: Stop,
    blocks: &[Block],
) -> Result<MovePlan, Refusal> {
    let to_m = match stop {
        Stop::Rest(r) => drift.refuges.get(r).map(|r| r.station_m).unwrap_or(from_m),
        Stop::Work(q) => q,
    };
    if let Some(b) = crossing(blocks, robot, from_m, to_m) {
        return Err(Refusal::Blocked {
            stinger: b.stinger.clone(),
            station_m: b.station_m,
        });
    }
    let route = drift.zones_between(from_m, to_m);
    let settle = |claim: Claim, keep: Vec<usize>, refuge: usize| match table.obstacle(robot, &claim)
    {
        None => Ok(MovePlan {
            from_m,
            to_m,
            claim,
            keep,
            refuge,
        }),
        Some(why) => Err(why),
    };
    let refuge_here = match (stop, drift.place_of(to_m)) {
        (Stop::Rest(r), _) => Some(r),
        (Stop::Work(_), Place::Refuge(r)) => Some(r),
        (Stop::Work(_), Place::Zone(_)) => None,
    };
    if let Some(r) = refuge_here {
        let claim = Claim {
            zones: route,
            slot: Some(r),
        };
        return settle(claim, Vec::new(), r).map_err(Refusal::Wait);
    }
    let mut first = None;
    // Towards the depot first; a robot shut in beyond a braced Stinger tries the others.
    let mut order = drift.refuges_towards_depot(to_m);
    let mut rest: Vec<usize> = (0..drift.refuges.len())
        .filter(|r| !order.contains(r))
        .collect();
    rest.sort_by(|a, b| {
        let da = (drift.refuges[*a].station_m - to_m).abs();
        da.total_cmp(&(drift.refuges[*b].station_m - to_m).abs())
    });
    order.extend(rest);
    for r in order {
        let at = drift.refuges[r].station_m;
        if crossing(blocks, robot, to_m, at).is_some() {
            continue;
        }
        let back = drift.zones_between(to_m, at);
        let mut zones: Vec<usize> = route.iter().chain(&back).copied().collect();
        zones.sort_unstable();
        zones.dedup();
        match settle(
            Claim {
                zones,
                slot: Some(r),
            },
            back,
            r,
        ) {
            Ok(plan) => return Ok(plan),
            Err(why) => {
                first.get_or_insert(why);
            }
        }
    }
    Err(Refusal::Wait(first.unwrap_or(WaitReason::RefugeFull {
        refuge: drift.refuges[drift.depot].name.clone(),
    })))
}

/// A request waiting for its grant.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Who asks.
    pub robot: String,
    /// Since when, seconds.
    pub since_s: f64,
    /// The zones of its way (what later requests must not take before it).
    pub zones: Vec<usize>,
    /// It waits only for a refuge's place: it keeps no later request waiting.
    pub for_place: bool,
}

/// The waiting requests, oldest first: a request is granted only when no older one wants any
/// of its zones (bounded waits: nobody is overtaken for ever). A request waiting only for a
/// refuge's place holds nobody back (the place frees when its holder leaves, which may need
/// those very zones).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Queue {
    waiting: Vec<Request>,
}

impl Queue {
    /// `robot` waits for `zones` since `since_s` (an older request by it is kept, its time
    /// with it).
    pub fn wait(&mut self, robot: &str, since_s: f64, zones: Vec<usize>, for_place: bool) {
        if let Some(r) = self.waiting.iter_mut().find(|r| r.robot == robot) {
            r.zones = zones;
            r.for_place = for_place;
            return;
        }
        self.waiting.push(Request {
            robot: robot.to_string(),
            since_s,
            zones,
            for_place,
        });
        self.waiting
            .sort_by(|a, b| a.since_s.total_cmp(&b.since_s).then(a.robot.cmp(&b.robot)));
    }

    /// Whether `robot` may take `zones` now: the older request that wants one of them, if any.
    pub fn ahead(&self, robot: &str, drift: &Drift, zones: &[usize]) -> Option<WaitReason> {
        let mut wanted = vec![false; drift.zones.len()];
        for &z in zones {
            if let Some(w) = wanted.get_mut(z) {
                *w = true;
            }
        }
        for r in &self.waiting {
            if r.robot == robot {
                return None;
            }
            if r.for_place {
                continue;
            }
            if let Some(z) = r
                .zones
                .iter()
                .find(|z| wanted.get(**z).copied().unwrap_or(false))
            {
                return Some(WaitReason::Queued {
                    behind: r.robot.clone(),
                    zone: drift.zones[*z].name.clone(),
                });
            }
        }
        None
    }

    /// `robot` no longer waits; since when it waited, if it did.
    pub fn done(&mut self, robot: &str) -> Option<f64> {
        let i = self.waiting.iter().position(|r| r.robot == robot)?;
        Some(self.waiting.remove(i).since_s)
    }

    /// The waiting robots, oldest first.
    pub fn robots(&self) -> impl Iterator<Item = &str> {
        self.waiting.iter().map(|r| r.robot.as_str())
    }
}
