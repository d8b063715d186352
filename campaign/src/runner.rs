//! The campaign runner: drives a running fleet over Zenoh through a [`Campaign`]. One task per
//! Stinger takes its sites from the [`Schedule`]; the deployment robots are a pool a task holds
//! while it moves its Stinger (so one deployer serves both Stingers: while one drills, it moves
//! the other). Per site: the deployer goes to the Stinger and grips it (a braced Stinger is
//! released first), lifts it, places it at the site (the planner may refuse: skipped with its
//! reason), the Stinger braces with the plan's side angles and thrust capacity (the hand-over
//! runs between the two robots by themselves), the deployer is free again, the Stinger drills.
//! A Stinger that faults is recovered (gripped, reset, released) and its site failed; one that
//! disappears is out of the campaign. Support robots serve needs by themselves: their events
//! give the resupplies per site and their bars on the timeline.
//!
//! Here the tasks and their shared state; `site` (one site's procedure), `holes` (a site's
//! holes from one brace), `goals` (the goals sent and followed), `recovery` (a failed site's
//! Stinger recovered or parked, a deployer freed), `support` (the support robots' events),
//! `aside` (where a free deployer stands aside when the robots reserve zones), `tracks` (the
//! robots' tracks, braced spans and leases), `zone` (zone stops waited out).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::Result;
use stinger_client::{Fleet, Robot, RoleRobot};
use stinger_fleet::campaign::{
    judge, ActivityKind, Campaign, CampaignReport, Schedule, SiteOutcome, SiteRef, SiteResult,
    Take, Timeline,
};
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::traffic::zones::Drift;
use stinger_proto::mission::Phase;
use tokio::sync::{mpsc, watch};

mod aside;
mod goals;
mod holes;
mod recovery;
mod site;
mod support;
mod tracks;
mod zone;

use goals::{brace_command, deployer_goal, goal_words, stinger_goal};
use recovery::{free_deployer, park, recover};
use site::{check_mine, run_site};

pub use crate::clock::Clock;
use crate::links::Links;
use crate::peers::{run_goal_within, Ended, GoalLimit};
use crate::resend::{self, request_ids};

/// How the runner talks while it runs, and how long it waits for a Stinger that went away.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Print a line per step to stderr.
    pub verbose: bool,
    /// Wall-clock time a Stinger's liveliness token may be gone (a cut network, a restarting
    /// router) before the Stinger is out of the campaign and its site failed.
    pub lost_after: Duration,
    /// Wall-clock time the campaign waits for a zone stop holding its robots to be cleared
    /// before the step it stopped fails.
    pub zone_wait: Duration,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            verbose: false,
            lost_after: DEFAULT_LOST_AFTER,
            zone_wait: DEFAULT_ZONE_WAIT,
        }
    }
}

/// How long a Stinger may be unreachable by default: longer than a router restart or a short cut
/// (both seen to heal in a few seconds, docs/fleet.md), short enough that a dead Stinger's site
/// is failed within the minute.
pub const DEFAULT_LOST_AFTER: Duration = Duration::from_secs(20);

/// How long a campaign waits out a zone stop by default: a shift's inspection of a stretch of
/// drift, not a forgotten stop.
pub const DEFAULT_ZONE_WAIT: Duration = Duration::from_secs(3600);

/// How long a robot's clock may stand still (or its status not answer) on the network before
/// the goal it runs is given up: a running robot's clock moves with every status (10 Hz), and
/// even a machine so loaded that it ran the simulators at a twentieth of their time scale
/// (docs/BENCHMARKS.md) moved them every tick; a minute without is a stuck robot.
pub const STALL_AFTER: Duration = Duration::from_secs(60);

/// What every task shares.
/// The shortest wall-clock span recorded as a wait.
const MIN_WAIT: Duration = Duration::from_millis(20);

struct Shared {
    schedule: Schedule,
    timeline: Timeline,
    results: Vec<SiteResult>,
    /// The index in `results` of the site each Stinger is on (or was last on).
    current: HashMap<String, usize>,
}

struct Ctx {
    shared: Mutex<Shared>,
    clock: Clock,
    /// The deployment robots free for a task to take.
    pool_tx: mpsc::UnboundedSender<RoleRobot>,
    pool_rx: tokio::sync::Mutex<mpsc::UnboundedReceiver<RoleRobot>>,
    /// Deployment robots still in the campaign (one left holding a lost Stinger is not).
    deployers_left: watch::Sender<usize>,
    /// Per Stinger: false once its liveliness token has been gone for `lost_after`.
    alive: HashMap<String, watch::Receiver<bool>>,
    /// Per Stinger: its liveliness token is on the network now.
    present: HashMap<String, watch::Receiver<bool>>,
    options: RunOptions,
    /// How long one goal may take on the robot's own clock (the campaign's `site_timeout_s`).
    goal_limit_s: f64,
    /// Every Stinger, by id (a zone stop is waited out for the Stinger a deployer serves).
    stingers: HashMap<String, Robot>,
    /// Every deployment robot (the one holding a Stinger is found by its status).
    deployers: Vec<RoleRobot>,
    /// Told whenever a site ends or a Stinger leaves the campaign: a Stinger the schedule
    /// keeps waiting asks again.
    schedule_changed: tokio::sync::Notify,
    /// The drift, where the robots reserve zones: a deployer set free stands aside in a refuge.
    stand_aside: Option<Drift>,
}

impl Ctx {
    fn say(&self, who: &str, what: &str) {
        if self.options.verbose {
            eprintln!("[{:>8.1} s] {who:<6} {what}", self.clock.now_s());
        }
    }

    fn record(&self, robot: &str, kind: ActivityKind, site: Option<&str>, start_s: f64, ok: bool) {
        let end = self.clock.now_s();
        if let Ok(mut s) = self.shared.lock() {
            s.timeline.record(robot, kind, site, start_s, end, ok);
        }
    }

    fn with_result(&self, stinger: &str, f: impl FnOnce(&mut SiteResult)) {
        if let Ok(mut s) = self.shared.lock() {
            if let Some(i) = s.current.get(stinger).copied() {
                f(&mut s.results[i]);
            }
        }
    }

    /// The next site for `stinger`, waiting while the schedule says it must (a braced Stinger
    /// in its way: until another Stinger's site ends); `None` when nothing is left for it.
    /// The lock is held for the schedule's decision only.
    async fn take_site(&self, stinger: &str) -> Option<SiteRef> {
        // The reason waited for and since when, recorded as a wait when it changes or ends.
        let mut waiting: Option<(String, f64)> = None;
        loop {
            // Armed before asking, so an end of site between the two is not missed.
            let changed = self.schedule_changed.notified();
            let take = self.shared.lock().ok()?.schedule.take(stinger);
            let why_now = match &take {
                Take::Wait(why) => Some(why.as_str()),
                _ => None,
            };
            if waiting.as_ref().map(|(w, _)| w.as_str()) != why_now {
                if let Some((why, since)) = waiting.take() {
                    self.record_wait(stinger, since, &why);
                }
                if let Some(why) = why_now {
                    self.say(stinger, &format!("waits: {why}"));
                    waiting = Some((why.to_string(), self.clock.now_s()));
                }
            }
            match take {
                Take::Site(site) => return Some(site),
                Take::Done(why) => {
                    self.say(stinger, &format!("no more sites: {why}"));
                    return None;
                }
                Take::Wait(_) => {
                    let _ = tokio::time::timeout(SCHEDULE_RECHECK, changed).await;
                }
            }
        }
    }

    /// `robot` waited from `since_s` until now, for `why` (a wait shorter than a scheduler's
    /// hand-over, [`MIN_WAIT`] of wall clock, is none: the thing was there at once).
    fn record_wait(&self, robot: &str, since_s: f64, why: &str) {
        let now = self.clock.now_s();
        if now - since_s < self.clock.campaign_s(MIN_WAIT.as_secs_f64()) {
            return;
        }
        if let Ok(mut s) = self.shared.lock() {
            s.timeline.wait(robot, since_s, now, why);
        }
    }

    /// A free deployment robot; `None` once none is left in the campaign.
    async fn take_deployer(&self) -> Option<RoleRobot> {
        let mut left = self.deployers_left.subscribe();
        let mut rx = self.pool_rx.lock().await;
        loop {
            if *left.borrow_and_update() == 0 {
                return rx.try_recv().ok();
            }
            tokio::select! {
                d = rx.recv() => return d,
                changed = left.changed() => if changed.is_err() { return None },
            }
        }
    }

    /// `d` is out of the campaign (`why`): it stays where it is.
    fn retire_deployer(&self, d: &RoleRobot, why: &str) {
        self.deployers_left
            .send_modify(|n| *n = n.saturating_sub(1));
        self.say(d.keys().id(), &format!("out of the campaign: {why}"));
        tracing::warn!("{} is out of the campaign: {why}", d.keys().id());
    }

    /// `d` is free again. Where the robots reserve zones it first stands aside in the nearest
    /// refuge on the depot's side (a bay, the depot), so it does not keep the lane it worked in
    /// while another deployer needs it; then it joins the pool (a drive that fails leaves it
    /// where it stopped, in the pool all the same).
    fn give_back(&self, d: RoleRobot) {
        let Some(drift) = self.stand_aside.clone() else {
            let _ = self.pool_tx.send(d);
            return;
        };
        let (pool, limit) = (self.pool_tx.clone(), self.goal_limit());
        let blocks = match self.shared.lock() {
            Ok(s) => s.schedule.blocking_stations(),
            Err(_) => Vec::new(),
        };
        tokio::spawn(async move {
            if let Ok(status) = d.status::<DeployerStatus>().await {
                if let Some(to) = aside::stand_aside_at(&drift, &blocks, status.station_m) {
                    let args = serde_json::json!({ "station_m": to });
                    if let Err(e) = run_goal_within(&d, "goto", &args, limit).await {
                        tracing::warn!("{} did not stand aside: {e}", d.keys().id());
                    }
                }
            }
            let _ = pool.send(d);
        });
    }

    fn is_alive(&self, stinger: &str) -> bool {
        self.alive.get(stinger).is_none_or(|rx| *rx.borrow())
    }

    /// How long one goal may take: the site's time-out on the robot's own clock.
    fn goal_limit(&self) -> GoalLimit {
        GoalLimit::RobotTime {
            limit_s: self.goal_limit_s,
            stall: STALL_AFTER,
        }
    }

    /// The site `stinger` is on now, if any.
    fn site_of(&self, stinger: &str) -> Option<String> {
        let s = self.shared.lock().ok()?;
        let i = *s.current.get(stinger)?;
        Some(s.results[i].site.clone())
    }

    fn is_present(&self, stinger: &str) -> bool {
        self.present.get(stinger).is_none_or(|rx| *rx.borrow())
    }

    /// Resolves when `stinger`'s token goes.
    async fn lost(&self, stinger: &str) {
        let Some(mut rx) = self.alive.get(stinger).cloned() else {
            return std::future::pending().await;
        };
        while *rx.borrow_and_update() {
            if rx.changed().await.is_err() {
                return std::future::pending().await;
            }
        }
    }
}

/// How often a Stinger the schedule keeps waiting asks again even if told nothing.
const SCHEDULE_RECHECK: Duration = Duration::from_secs(1);

/// Why a step of a site did not go on.
enum Stop {
    /// The planner refused the site (its reason).
    Skipped(String),
    /// The site failed; the Stinger is still there (recover it).
    Failed(String),
    /// The Stinger's agent is gone.
    Lost(String),
}

/// A deployer holding a Stinger.
struct Carrier {
    /// The deployer.
    d: RoleRobot,
    /// Lifted onto the deployer (ready for `place`), or only gripped where it stands.
    lifted: bool,
}

/// Where one Stinger stands between sites.
struct StingerState {
    /// The deployer holding it, if one does.
    held_by: Option<Carrier>,
    /// Braced somewhere (a deployer must grip and release it before moving it).
    braced: bool,
    /// The last site it was braced at (where it can be parked again).
    last_braced: Option<SiteRef>,
}

/// Runs `campaign` over `fleet`. `depot_station_m` is where Stingers start.
pub async fn run_campaign(
    fleet: &Fleet,
    campaign: &Campaign,
    depot_station_m: f64,
    options: RunOptions,
) -> Result<CampaignReport> {
    let (stingers, deployers, supports) = campaign_robots(fleet, campaign).await?;
    // Campaign time is the Stingers' simulated time: their time scale.
    let config = stingers[0].config().await?;
    let scale = config.time_scale.max(1e-3);
    let clock = Clock::new(scale);

    let mut schedule = Schedule::new(campaign, depot_station_m);
    for s in &stingers {
        if let Ok(Some(st)) = s.status().await.map(|st| st.station_m) {
            schedule.set_station(s.id(), st);
        }
    }
    let (links, alive, present) =
        Links::follow(fleet, &stingers, clock, options.lost_after).await?;
    let tracks = match &campaign.drift {
        Some(drift) => {
            Some(tracks::TrackRecorder::start(drift, clock, &stingers, &deployers, &supports).await)
        }
        None => None,
    };

    let (pool_tx, pool_rx) = mpsc::unbounded_channel();
    let (deployers_left, _) = watch::channel(deployers.len());
    let deployers: Vec<_> = deployers
        .into_iter()
        .map(|d| d.with_timeout(Duration::from_secs(10)))
        .collect();
    for d in &deployers {
        let _ = pool_tx.send(d.clone());
    }
    let stingers: Vec<_> = stingers
        .into_iter()
        .map(|r| r.with_timeout(Duration::from_secs(10)))
        .collect();
    let results = campaign
        .sites
        .iter()
        .map(|s| SiteResult::begin(&s.id, s.station_m, None, 0.0))
        .collect();
    let ctx = Arc::new(Ctx {
        shared: Mutex::new(Shared {
            schedule,
            timeline: Timeline::new(),
            results,
            current: HashMap::new(),
        }),
        clock,
        pool_tx,
        pool_rx: tokio::sync::Mutex::new(pool_rx),
        deployers_left,
        alive,
        present,
        options,
        goal_limit_s: campaign.site_timeout_s,
        stingers: stingers
            .iter()
            .map(|r| (r.id().to_string(), r.clone()))
            .collect(),
        deployers,
        schedule_changed: tokio::sync::Notify::new(),
        stand_aside: campaign.drift.clone().filter(|_| campaign.reserve_zones),
    });

    let support_tasks: Vec<_> = supports
        .into_iter()
        .map(|p| tokio::spawn(support::follow_support(ctx.clone(), p)))
        .collect();
    let tasks: Vec<_> = stingers
        .into_iter()
        .map(|r| tokio::spawn(stinger_task(ctx.clone(), r)))
        .collect();
    for t in tasks {
        if let Err(e) = t.await {
            tracing::error!("a Stinger task ended abnormally: {e}");
        }
    }
    for t in support_tasks {
        t.abort();
        let _ = t.await;
    }
    let links = links.finish(&campaign.robots.stingers).await;
    let wall_s = ctx.clock.wall_s();
    let campaign_s = ctx.clock.now_s();
    let recorded = tracks.map(|t| t.finish(campaign_s)).unwrap_or_default();
    let shared = match Arc::try_unwrap(ctx) {
        Ok(ctx) => ctx
            .shared
            .into_inner()
            .map_err(|_| anyhow::anyhow!("campaign state poisoned"))?,
        Err(_) => anyhow::bail!("campaign tasks still hold the state"),
    };
    let (timeline, waits) = shared.timeline.finish();
    Ok(CampaignReport {
        name: campaign.name.clone(),
        sites: undone_explained(shared.results, campaign, &config.spec),
        timeline,
        waits,
        time_scale: scale,
        campaign_s,
        wall_s,
        links,
        tracks: recorded.tracks,
        blocks: recorded.blocks,
        traffic: recorded.traffic,
        leases: recorded.leases,
    })
}

/// The sites' results with those left undone explained: no Stinger left to drill one, or the
/// planner's refusal (skipped with its reason), whatever ended the campaign early.
fn undone_explained(
    mut results: Vec<SiteResult>,
    campaign: &Campaign,
    spec: &stinger_proto::RobotSpec,
) -> Vec<SiteResult> {
    for r in &mut results {
        if r.stinger.is_none() {
            if let SiteOutcome::Failed { reason } = &mut r.outcome {
                if reason == "not finished" {
                    *reason = "no Stinger left to drill it".into();
                }
            }
        }
    }
    if let Err(why) = judge::judge_undone(&mut results, campaign, spec) {
        tracing::warn!("sites left undone not judged: {why}");
    }
    results
}

/// The campaign's robots once each is present (a deployer's mine checked against the
/// campaign's): its Stingers, deployers and support robots.
async fn campaign_robots(
    fleet: &Fleet,
    campaign: &Campaign,
) -> Result<(Vec<Robot>, Vec<RoleRobot>, Vec<RoleRobot>)> {
    let wait = Duration::from_secs(20);
    let mut stingers = Vec::new();
    for id in &campaign.robots.stingers {
        stingers.push(fleet.wait_for_robot(id, wait).await?);
    }
    let mut deployers = Vec::new();
    for id in &campaign.robots.deployers {
        let d = fleet.deployer(id)?;
        d.wait_present(fleet, wait).await?;
        check_mine(&d, campaign).await?;
        deployers.push(d);
    }
    let mut supports = Vec::new();
    for id in &campaign.robots.support {
        let s = fleet.support(id)?;
        s.wait_present(fleet, wait).await?;
        supports.push(s);
    }
    Ok((stingers, deployers, supports))
}

/// One Stinger's part of the campaign: its sites one after another.
async fn stinger_task(ctx: Arc<Ctx>, robot: Robot) {
    let id = robot.id().to_string();
    let mut state = StingerState {
        held_by: None,
        braced: matches!(robot.status().await.map(|s| s.phase), Ok(Phase::Braced)),
        last_braced: None,
    };
    while let Some(site) = ctx.take_site(&id).await {
        let start = ctx.clock.now_s();
        if let Ok(mut s) = ctx.shared.lock() {
            if let Some(i) = s.results.iter().position(|r| r.site == site.id) {
                s.results[i] = SiteResult::begin(&site.id, site.station_m, Some(&id), start);
                s.current.insert(id.clone(), i);
            }
        }
        ctx.say(
            &id,
            &format!("takes site {} ({:.1} m)", site.id, site.station_m),
        );
        let stop = run_site(&ctx, &robot, &site, &mut state).await;
        let (outcome, moved, lost) = match stop {
            Ok(halted) => (SiteOutcome::drilled(halted), true, None),
            Err(Stop::Skipped(reason)) => (SiteOutcome::Skipped { reason }, false, None),
            Err(Stop::Failed(reason)) => {
                let recovered = recover(&ctx, &robot, &site, &mut state).await;
                let reason = match &recovered {
                    Ok(None) => reason,
                    Ok(Some(note)) => format!("{reason}; {note}"),
                    Err(why) => format!("{reason}; not recovered: {why}"),
                };
                (SiteOutcome::Failed { reason }, true, recovered.err())
            }
            Err(Stop::Lost(reason)) => (
                SiteOutcome::Failed {
                    reason: reason.clone(),
                },
                false,
                Some(reason),
            ),
        };
        ctx.say(&id, &format!("site {}: {}", site.id, outcome.words()));
        let end = ctx.clock.now_s();
        ctx.with_result(&id, |r| {
            r.end_s = end;
            r.outcome = outcome;
        });
        if let Ok(mut s) = ctx.shared.lock() {
            s.schedule.finish(&site.id, moved);
            if let Some(why) = &lost {
                let orphans = s.schedule.retire(&id, why);
                for o in &orphans {
                    if let Some(r) = s.results.iter_mut().find(|r| r.site == o.id) {
                        r.outcome = SiteOutcome::Failed {
                            reason: format!("its Stinger {id} is out of the campaign: {why}"),
                        };
                        r.start_s = end;
                        r.end_s = end;
                    }
                }
            }
        }
        // A Stinger waiting behind this one, or for it to be placed, may go now.
        ctx.schedule_changed.notify_waiters();
        if lost.is_some() {
            if let Some(c) = state.held_by.take() {
                free_deployer(&ctx, c.d).await;
            }
            break;
        }
    }
    ctx.schedule_changed.notify_waiters();
    // Nothing left, and still on a deployer (its last site refused, or recovered): parked
    // braced at the last site it braced at, so the deployer can serve the others.
    if state.held_by.is_some() {
        match park(&ctx, &robot, &mut state).await {
            Ok(()) => ctx.say(&id, "parked"),
            Err(why) => {
                ctx.say(&id, &format!("not parked: {why}"));
                if let Some(c) = state.held_by.take() {
                    ctx.give_back(c.d);
                }
            }
        }
    }
}

fn stop_words(s: Stop) -> String {
    match s {
        Stop::Skipped(r) | Stop::Failed(r) | Stop::Lost(r) => r,
    }
}
