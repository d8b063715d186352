//! The deterministic search. The central leg and the drill are screened along lines of the up
//! axis (exact windows of body positions, every yaw and line of a fine grid over the hold
//! region); the poses in them, coarse levels first, get both side legs screened by an angular
//! sweep and every kept pair of side angles the statics' interval tests; the best screened
//! candidates get the compliant screen (statics (5) at their planned contacts, which refuses
//! only what the full check refuses) and the full check (`evaluate`), the best plan a
//! pattern-search refinement, then distinct alternatives and workspace areas. A refusal is
//! phrased from the closest candidate of a coarse grid (`closest`) and carries the nearest
//! change that would brace (`nearest`).

use serde::{Deserialize, Serialize};
use stinger_proto::workspace::{analyse, DEFAULT_TOL_M};
use stinger_proto::{BodyPose, Leg, Side, Vec2};

use crate::closest::{screen, CoarseGrid, Screened};
use crate::evaluate::{
    evaluate, evaluate_for_search, leg_ray, Candidate, Evaluation, Failure, Limits,
};
use crate::outcome::{Feasible, Infeasible, Plan, PlanOutcome, Reason};
mod refine;

use crate::request::{PlanError, PlanRequest};
use crate::screen::{balances, pose_options, side_options, Level, PoseOption};
use crate::settle;
use refine::refine;

/// How finely the planner searches (defaults: lines and positions 1.25 cm apart, yaw every
/// 1 deg, in three levels coarse to fine; 91 side angles a side (2 deg); at most 12 kept per
/// side and pose; 4000 poses; 48 full checks a level; 2 refinement rounds; 3 alternatives; the
/// compliant screen on).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SearchGrid {
    /// Finest spacing of the up-axis lines and of positions along them.
    pub pose_step_m: f64,
    /// Finest yaw step.
    pub yaw_step_rad: f64,
    /// Side angles sampled over the joint's whole range.
    pub n_angles: usize,
    /// Side angles kept per side and pose for the statics' screen.
    pub keep_per_side: usize,
    /// Most poses given the side screen, over all levels.
    pub max_poses: usize,
    /// Screened candidates given the full check, per level.
    pub screened: usize,
    /// Halvings of the refinement's step.
    pub refine_rounds: usize,
    /// Alternatives reported beside the best plan.
    pub alternatives: usize,
    /// Screen each candidate's compliant brace at its planned contacts before its full check
    /// (`settle::planned_contacts_hold`: refuses only what the full check refuses, so the
    /// plans are the same either way; off only to show that).
    #[serde(default = "screen_on")]
    pub compliant_screen: bool,
}

fn screen_on() -> bool {
    true
}

impl Default for SearchGrid {
    fn default() -> Self {
        SearchGrid {
            pose_step_m: 0.0125,
            yaw_step_rad: 1f64.to_radians(),
            n_angles: 91,
            keep_per_side: 12,
            max_poses: 4000,
            screened: 48,
            refine_rounds: 2,
            alternatives: 3,
            compliant_screen: true,
        }
    }
}

impl SearchGrid {
    /// The grid of a refusal's relaxed searches (`nearest`): a sixth of the poses.
    pub fn for_nearest() -> SearchGrid {
        let g = SearchGrid::default();
        SearchGrid {
            max_poses: g.max_poses / 6,
            ..g
        }
    }

    /// The three levels: every 4th yaw and line at 4 steps, every 2nd at 2, all at 1.
    fn levels(&self) -> [Level; 3] {
        [4, 2, 1].map(|k| Level {
            yaw_stride: k,
            s_stride: k,
            u_step_m: self.pose_step_m * k as f64,
        })
    }
}

/// A pair of side angles at a pose that passed every screen.
#[derive(Debug, Clone, Copy)]
struct Screen {
    cand: Candidate,
    score: f64,
}

/// Side-screens one pose and its pairs; pushes the passing candidates (at most `per_pose`,
/// best first).
fn screen_pose(
    req: &PlanRequest,
    lim: &Limits,
    grid: &SearchGrid,
    pose: &PoseOption,
    per_pose: usize,
    out: &mut Vec<Screen>,
) {
    let [left, right] =
        Side::ALL.map(|s| side_options(req, lim, &pose.pose, s, grid.n_angles, grid.keep_per_side));
    if left.is_empty() || right.is_empty() {
        return;
    }
    let concurrent = req.spec.hip_offsets_m.all_zero();
    // Each leg's push depends on its own angle alone (and the pose): worked out once per
    // option, not per pair (the same numbers, so the same verdicts).
    let at = |angles: [f64; 2]| Candidate {
        pose: pose.pose,
        side_angles_rad: angles,
    };
    let push = |leg: Leg, angles: [f64; 2]| -leg_ray(req, &at(angles), leg).1;
    let central = push(Leg::Central, [0.0; 2]);
    let lefts: Vec<Vec2> = left
        .iter()
        .map(|l| push(Leg::Left, [l.angle, 0.0]))
        .collect();
    let rights: Vec<Vec2> = right
        .iter()
        .map(|r| push(Leg::Right, [0.0, r.angle]))
        .collect();
    let loads = PoseLoads::of(req, &at([0.0; 2]));
    let mut found: Vec<Screen> = Vec::new();
    for (l, &pl) in left.iter().zip(&lefts) {
        for (r, &pr) in right.iter().zip(&rights) {
            if concurrent && !statics_may_hold(req, lim, [central, pl, pr], &loads) {
                continue;
            }
            found.push(Screen {
                cand: at([l.angle, r.angle]),
                score: pose.score.min(l.score).min(r.score),
            });
        }
    }
    found.sort_by(|a, b| b.score.total_cmp(&a.score));
    out.extend(found.into_iter().take(per_pose));
}

/// What the statics' screen loads a pose's brace with, beside the weight: the lateral push
/// (across the body) and the drill's axis (the thrust pushes back along it).
struct PoseLoads {
    across: Vec2,
    axis: Vec2,
}

impl PoseLoads {
    fn of(req: &PlanRequest, c: &Candidate) -> PoseLoads {
        PoseLoads {
            across: c.pose.rotate(Vec2::new(1.0, 0.0)) * req.margins.lateral_disturbance_n,
            axis: crate::evaluate::drill_axis(req, c),
        }
    }
}

/// The statics of a concurrent brace (legs pushing the body by `pushes`, by `Leg`) as
/// interval tests: the preload, the lateral push both ways, the thrust asked (see `evaluate`).
fn statics_may_hold(req: &PlanRequest, lim: &Limits, pushes: [Vec2; 3], loads: &PoseLoads) -> bool {
    let m = &req.margins;
    let floor = [m.contact_floor_n; 3];
    let ok =
        |load: Vec2, least: [f64; 3]| balances(pushes, load, least, lim.force_use) != Some(false);
    if !ok(lim.weight, req.preload_n) {
        return false;
    }
    let across = loads.across;
    if m.lateral_disturbance_n > 0.0
        && !(ok(lim.weight + across, floor) && ok(lim.weight - across, floor))
    {
        return false;
    }
    ok(lim.weight - loads.axis * req.thrust_n, floor)
}

/// The plan of a candidate that braces, `None` when it does not: the compliant screen first
/// (when on), then the search's full check (the same verdict as `evaluate`).
pub(crate) fn plan_of(
    req: &PlanRequest,
    lim: &Limits,
    grid: &SearchGrid,
    c: &Candidate,
) -> Option<Plan> {
    if grid.compliant_screen && !settle::planned_contacts_hold(req, lim, c) {
        return None;
    }
    match evaluate_for_search(req, lim, c) {
        Evaluation::Feasible(p) => Some(*p),
        Evaluation::Infeasible { .. } => None,
    }
}

/// Full checks of the screened candidates, best first: at most `n`, stopping at `enough`
/// feasible plans. With `grid.compliant_screen` a candidate whose compliant brace fails at its
/// planned contacts is dropped before its full check (which would refuse it): it still counts
/// among the `n`, so the same candidates are looked at and the same plans found.
fn check_best(
    req: &PlanRequest,
    lim: &Limits,
    grid: &SearchGrid,
    mut found: Vec<Screen>,
    n: usize,
    enough: usize,
) -> (Vec<Plan>, usize) {
    found.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut plans = Vec::new();
    let mut evaluated = 0;
    for s in found.iter().take(n) {
        evaluated += 1;
        if let Some(p) = plan_of(req, lim, grid, &s.cand) {
            plans.push(p);
            if plans.len() >= enough {
                break;
            }
        }
    }
    (plans, evaluated)
}

/// A feasible plan near the least positive `key`: level by level (coarse first), each
/// level's poses with a positive key in order of it, each one's screened pairs checked whole,
/// the first that braces (at most `grid.max_poses` poses in all).
pub(crate) fn nearest_brace(
    req: &PlanRequest,
    grid: &SearchGrid,
    key: &dyn Fn(&BodyPose) -> f64,
) -> Option<Plan> {
    let lim = Limits::of(req);
    let levels = grid.levels();
    let mut budget = grid.max_poses;
    for level in 0..levels.len() {
        let poses = pose_options(
            req,
            &lim,
            lim.arm.as_ref(),
            grid.yaw_step_rad,
            grid.pose_step_m,
            &levels,
            Some(level),
        );
        let mut keyed: Vec<(f64, &PoseOption)> = poses
            .iter()
            .map(|p| (key(&p.pose), p))
            .filter(|(k, _)| *k > 1e-9)
            .collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.score.total_cmp(&a.1.score)));
        for (_, p) in keyed {
            if budget == 0 {
                return None;
            }
            budget -= 1;
            let mut found = Vec::new();
            screen_pose(req, &lim, grid, p, 2, &mut found);
            let (plans, _) = check_best(req, &lim, grid, found, 2, 1);
            if let Some(plan) = plans.into_iter().next() {
                return Some(plan);
            }
        }
    }
    None
}

/// Every plan the levels find (see `search_levels`), for a relaxed request.
pub(crate) fn plans_found(req: &PlanRequest, grid: &SearchGrid) -> Vec<Plan> {
    search_levels(req, &Limits::of(req), grid).0
}

/// Poses side-screened between full checks, within a level.
const CHUNK: usize = 64;

/// The search over the screened levels, coarse first, each level's poses best first: once a
/// chunk of poses leaves `grid.screened` candidates (or the level ends) the best get the full
/// check, and the first plans found end the search; candidates that fail are dropped and the
/// screening goes on. Gives the plans and the candidates looked at.
fn search_levels(req: &PlanRequest, lim: &Limits, grid: &SearchGrid) -> (Vec<Plan>, usize) {
    let levels = grid.levels();
    let enough = grid.alternatives + 2;
    let mut candidates = 0;
    let mut budget = grid.max_poses;
    for level in 0..levels.len() {
        let mut found: Vec<Screen> = Vec::new();
        let mut these = pose_options(
            req,
            lim,
            lim.arm.as_ref(),
            grid.yaw_step_rad,
            grid.pose_step_m,
            &levels,
            Some(level),
        );
        these.sort_by(|a, b| b.score.total_cmp(&a.score));
        let n_chunks = these.len().div_ceil(CHUNK);
        for (ci, chunk) in these.chunks(CHUNK).enumerate() {
            let take = chunk.len().min(budget);
            budget -= take;
            for p in &chunk[..take] {
                screen_pose(req, lim, grid, p, 2, &mut found);
            }
            let last = budget == 0 || ci + 1 == n_chunks;
            if found.len() >= grid.screened || (last && !found.is_empty()) {
                candidates += found.len();
                let (plans, n) = check_best(
                    req,
                    lim,
                    grid,
                    std::mem::take(&mut found),
                    grid.screened,
                    enough,
                );
                candidates += n;
                if !plans.is_empty() {
                    return (plans, candidates);
                }
            }
            if budget == 0 {
                return (Vec::new(), candidates);
            }
        }
    }
    (Vec::new(), candidates)
}

fn distinct(a: &Plan, b: &Plan) -> bool {
    (a.pose.x_m - b.pose.x_m).abs() > 0.03
        || (a.pose.y_m - b.pose.y_m).abs() > 0.03
        || (a.pose.yaw_rad - b.pose.yaw_rad).abs() > 0.02
        || (a.side_angles_rad[0] - b.side_angles_rad[0]).abs() > 5f64.to_radians()
        || (a.side_angles_rad[1] - b.side_angles_rad[1]).abs() > 5f64.to_radians()
}

fn with_workspace(req: &PlanRequest, mut p: Plan) -> Plan {
    let anchors = p.contacts.map(|c| Vec2::new(c.point_m[0], c.point_m[1]));
    if let Ok(ws) = analyse(&req.spec, anchors, DEFAULT_TOL_M) {
        p.workspace_area_m2 = Some(ws.area_m2);
        p.workspace = Some(ws);
    }
    p
}

/// Phrases the best infeasible candidate's binding failure (a leg with no rock in reach, or
/// only rock it would skid on, in a section wider than both side legs is "too wide": no pose
/// in it would do, whichever leg the closest candidate happened to miss with).
fn reason_of(req: &PlanRequest, lim: &Limits, failure: &Failure) -> Reason {
    if let Reason::LegTooLong { .. } | Reason::NearEdge { .. } | Reason::OutsideCone { .. } =
        failure.reason
    {
        let h = &req.hold;
        let (x, y) = (0.5 * (h.x_m[0] + h.x_m[1]), 0.5 * (h.y_m[0] + h.y_m[1]));
        if let Some(width) = req.section.width_at(x, y) {
            let reach = 2.0 * lim.lmax_use;
            if width > reach {
                return Reason::TooWide {
                    width_m: width,
                    reach_m: reach,
                };
            }
        }
    }
    failure.reason.clone()
}

/// The refusal when no brace was found: the binding constraint of the coarse grid's closest
/// candidate, refined.
fn refusal(req: &PlanRequest, lim: &Limits, grid: &SearchGrid, candidates: usize) -> Infeasible {
    let coarse = CoarseGrid::default();
    let screened = screen(req, lim, &coarse);
    let mut candidates = candidates + screened.len();
    let mut all: Vec<&Screened> = screened.iter().collect();
    all.sort_by(|a, b| a.badness.total_cmp(&b.badness));
    let mut starts: Vec<(Candidate, Evaluation)> = all
        .iter()
        .take(4)
        .map(|s| (s.cand, evaluate(req, lim, &s.cand)))
        .collect();
    starts.sort_by(|a, b| a.1.badness().total_cmp(&b.1.badness()));
    let mut closest: Option<Evaluation> = None;
    for (cand, _) in starts.iter().take(2) {
        let (_, e, n) = refine(req, lim, grid, *cand, grid.refine_rounds + 1);
        candidates += n;
        if matches!(e, Evaluation::Feasible(_)) {
            // A brace the screens missed; a refusal must not stand beside it, so phrase the
            // start instead (the caller only reaches here with no plan).
            continue;
        }
        if closest.as_ref().is_none_or(|c| e.badness() < c.badness()) {
            closest = Some(e);
        }
    }
    let reason = match closest.as_ref().and_then(Evaluation::binding) {
        Some(f) => reason_of(req, lim, f),
        None => Reason::HoldOutsideSection,
    };
    Infeasible {
        message: reason.to_string(),
        reason,
        candidates,
        nearest: None,
    }
}

/// Plans one section with a given search grid (see [`crate::plan`]).
pub fn plan_with(req: &PlanRequest, grid: &SearchGrid) -> Result<PlanOutcome, PlanError> {
    req.validate()?;
    let lim = Limits::of(req);
    if let Some(arm) = &req.arm {
        let load = arm.load_kg(req.mass_kg);
        if load > arm.payload_kg {
            let reason = Reason::PayloadTooHeavy {
                load_kg: load,
                payload_kg: arm.payload_kg,
            };
            return Ok(PlanOutcome::Infeasible(Infeasible {
                message: reason.to_string(),
                reason,
                candidates: 0,
                nearest: None,
            }));
        }
    }
    let (mut plans, mut candidates) = search_levels(req, &lim, grid);
    if plans.is_empty() {
        let i = refusal(req, &lim, grid, candidates);
        tracing::debug!(reason = %i.reason, candidates = i.candidates, "no brace");
        return Ok(PlanOutcome::Infeasible(i));
    }
    plans.sort_by(|a, b| b.score.total_cmp(&a.score));
    let start = Candidate {
        pose: plans[0].pose,
        side_angles_rad: plans[0].side_angles_rad,
    };
    let (_, refined, n) = refine(req, &lim, grid, start, grid.refine_rounds);
    candidates += n;
    let best = match refined {
        Evaluation::Feasible(p) => *p,
        _ => plans[0].clone(),
    };
    let mut alternatives: Vec<Plan> = Vec::new();
    for p in plans {
        if alternatives.len() >= grid.alternatives {
            break;
        }
        if distinct(&p, &best) && alternatives.iter().all(|q| distinct(&p, q)) {
            alternatives.push(p);
        }
    }
    let plan = with_workspace(req, best);
    let alternatives = alternatives
        .into_iter()
        .map(|p| with_workspace(req, p))
        .collect();
    tracing::debug!(score = plan.score, candidates, "brace planned");
    Ok(PlanOutcome::Feasible(Box::new(Feasible {
        plan,
        alternatives,
        candidates,
    })))
}
