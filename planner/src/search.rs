//! The deterministic search: a coarse grid over the hold region and the side angles (each side
//! screened on its own ray), full checks with statics of the best screened candidates, a local
//! pattern-search refinement of the best plan, then distinct alternatives and workspace areas.

use serde::{Deserialize, Serialize};
use stinger_proto::workspace::{analyse, DEFAULT_TOL_M};
use stinger_proto::{BodyPose, Leg, Side, Vec2};

use crate::evaluate::{
    drill_line, evaluate, leg_contact, leg_ray, Candidate, Evaluation, Failure, Limits,
};
use crate::outcome::{Feasible, Infeasible, Plan, PlanOutcome, Reason};
use crate::request::{PlanError, PlanRequest};

/// How finely the planner searches (defaults: 5 x 7 x 5 poses, 46 angles a side in 6 bands,
/// 24 full checks, 2 refinement rounds, 3 alternatives).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SearchGrid {
    /// Body positions across the hold region's x range.
    pub nx: usize,
    /// Body positions across its y range.
    pub ny: usize,
    /// Yaws across its yaw range.
    pub nyaw: usize,
    /// Side angles sampled over the joint's whole range (the swing check reuses them).
    pub n_angles: usize,
    /// Bands of the joint range per side; the best angle of each is kept after screening.
    pub per_side: usize,
    /// Screened candidates given the full check with statics.
    pub screened: usize,
    /// Halvings of the refinement's step.
    pub refine_rounds: usize,
    /// Alternatives reported beside the best plan.
    pub alternatives: usize,
}

impl Default for SearchGrid {
    fn default() -> Self {
        SearchGrid {
            nx: 5,
            ny: 7,
            nyaw: 5,
            n_angles: 46,
            per_side: 6,
            screened: 24,
            refine_rounds: 2,
            alternatives: 3,
        }
    }
}

impl SearchGrid {
    /// The finer grid `plan` falls back to when the default finds no brace: 9 x 9 x 7 poses,
    /// twice the full checks (a brace can sit between the default grid's poses).
    pub fn fine() -> SearchGrid {
        SearchGrid {
            nx: 9,
            ny: 9,
            nyaw: 7,
            screened: 48,
            ..SearchGrid::default()
        }
    }
}

fn steps(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n <= 1 || hi - lo < 1e-12 {
        return vec![0.5 * (lo + hi)];
    }
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

/// One side's screened angle: its index in the samples, and a score or a badness.
#[derive(Debug, Clone, Copy)]
struct SideOption {
    k: usize,
    score: f64,
    badness: f64,
}

/// A screened candidate: geometric score when every screened check passed, else its badness.
#[derive(Debug, Clone, Copy)]
struct Screened {
    bands: (usize, usize),
    cand: Candidate,
    score: f64,
    badness: f64,
}

/// Screens every side angle of one pose; returns the kept options per side.
fn screen_sides(
    req: &PlanRequest,
    lim: &Limits,
    grid: &SearchGrid,
    pose: BodyPose,
    angles: &[f64],
) -> [Vec<SideOption>; 2] {
    let half_stroke = 0.5 * (lim.lmax - lim.lmin);
    let half_joint = 0.5 * (lim.amax - lim.amin);
    let swing_need = lim.lmin + req.margins.swing_clearance_m;
    let jm = req.margins.joint_rad;
    let mut out: [Vec<SideOption>; 2] = [Vec::new(), Vec::new()];
    for side in Side::ALL {
        let mut blocked = false;
        let mut options = Vec::with_capacity(angles.len());
        for (k, &a) in angles.iter().enumerate() {
            let mut sa = [0.0; 2];
            sa[side.index()] = a;
            let c = Candidate {
                pose,
                side_angles_rad: sa,
            };
            let (hip, dir) = leg_ray(req, &c, side.leg());
            let hit = req.section.ray(hip, dir, 4.0 * lim.lmax);
            if hit.is_some_and(|h| h.distance_m < swing_need) {
                blocked = true;
            }
            if a < lim.amin + jm || a > lim.amax - jm {
                continue;
            }
            let mut failures: Vec<Failure> = Vec::new();
            let contact = leg_contact(lim, side.leg(), hit, dir, &mut failures);
            let mut badness: f64 = failures.iter().map(|f| 1.0 + f.severity).sum();
            if blocked {
                badness += 1.5;
            }
            let score = match contact {
                Some((h, ct)) if badness == 0.0 => {
                    let l = h.distance_m;
                    let stroke = (l - lim.lmin).min(lim.lmax - l) / half_stroke;
                    let joint = (a - lim.amin).min(lim.amax - a) / half_joint;
                    let cone = ct.cone_margin_rad / lim.cone.max(1e-3);
                    stroke.min(joint).min(cone)
                }
                _ => f64::NAN,
            };
            options.push(SideOption { k, score, badness });
        }
        // The best angle of each band of the range: geometric margins alone favour legs near
        // horizontal, which may not hold the weight; the statics choose among the bands.
        let mut kept: Vec<SideOption> = Vec::new();
        let bands = grid.per_side.max(1);
        let band_of = |k: usize| k * bands / angles.len().max(1);
        for band in 0..bands {
            let best = options
                .iter()
                .filter(|o| o.badness == 0.0 && band_of(o.k) == band)
                .max_by(|a, b| a.score.total_cmp(&b.score).then(b.k.cmp(&a.k)));
            if let Some(o) = best {
                kept.push(*o);
            }
        }
        if kept.is_empty() {
            if let Some(o) = options
                .iter()
                .min_by(|a, b| a.badness.total_cmp(&b.badness).then(a.k.cmp(&b.k)))
            {
                kept.push(*o);
            }
        }
        out[side.index()] = kept;
    }
    out
}

/// A screening shortcut, not the statics: with the hips at the body point the legs' pushes meet
/// there, their balance is a one-parameter family (a null vector of the 2 x 3 push matrix), and
/// whether any member keeps every leg within `[least, limit]` is an interval test. Candidates
/// that fail it are not worth an LP; the plan's statics are still `clarabel`'s. `None` when the
/// shortcut does not apply (offset hips, collinear side legs).
fn preload_may_balance(
    pushes: [Vec2; 3],
    weight: Vec2,
    least: [f64; 3],
    limit: f64,
) -> Option<bool> {
    let cross = |a: Vec2, b: Vec2| a.x * b.y - a.y * b.x;
    let [uc, ul, ur] = pushes;
    let det = cross(ul, ur);
    if det.abs() < 1e-6 {
        return None;
    }
    // Particular solution with no central force, plus t times the null vector.
    let p = [0.0, cross(-weight, ur) / det, cross(ul, -weight) / det];
    let k = [det, cross(ur, uc), cross(uc, ul)];
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..3 {
        let (a, b) = ((least[i] - p[i]), (limit - p[i]));
        if k[i].abs() < 1e-12 {
            if a > 0.0 || b < 0.0 {
                return Some(false);
            }
            continue;
        }
        let (t0, t1) = if k[i] > 0.0 {
            (a / k[i], b / k[i])
        } else {
            (b / k[i], a / k[i])
        };
        lo = lo.max(t0);
        hi = hi.min(t1);
    }
    Some(lo <= hi + 1e-9)
}

/// The coarse grid: every pose, its central leg and drill, and the kept side pairs.
fn screen(req: &PlanRequest, lim: &Limits, grid: &SearchGrid) -> Vec<Screened> {
    let h = &req.hold;
    let angles = steps(lim.amin, lim.amax, grid.n_angles.max(2));
    let mut out = Vec::new();
    for &yaw in &steps(h.yaw_rad[0], h.yaw_rad[1], grid.nyaw) {
        for &y in &steps(h.y_m[0], h.y_m[1], grid.ny) {
            for &x in &steps(h.x_m[0], h.x_m[1], grid.nx) {
                let pose = BodyPose {
                    x_m: x,
                    y_m: y,
                    yaw_rad: yaw,
                };
                if !req.section.contains(pose.position()) {
                    continue;
                }
                let base = Candidate {
                    pose,
                    side_angles_rad: [0.0; 2],
                };
                let mut failures = Vec::new();
                let (hip, dir) = leg_ray(req, &base, Leg::Central);
                let hit = req.section.ray(hip, dir, 4.0 * lim.lmax);
                let central = leg_contact(lim, Leg::Central, hit, dir, &mut failures);
                let drill = drill_line(req, lim, &base, &mut failures);
                let pose_bad: f64 = failures.iter().map(|f| 1.0 + f.severity).sum();
                let pose_score = match (central, drill) {
                    (Some((h, ct)), Some(d)) if pose_bad == 0.0 => {
                        let l = h.distance_m;
                        let stroke =
                            (l - lim.lmin).min(lim.lmax - l) / (0.5 * (lim.lmax - lim.lmin));
                        let reach = (req.spec.drill.stroke_m - d.gap_m - req.depth_m)
                            / req.spec.drill.stroke_m;
                        stroke
                            .min(ct.cone_margin_rad / lim.cone.max(1e-3))
                            .min(reach)
                    }
                    _ => f64::NAN,
                };
                let [left, right] = screen_sides(req, lim, grid, pose, &angles);
                let concurrent = req.spec.hip_offsets_m.all_zero();
                for l in &left {
                    for r in &right {
                        let mut badness = pose_bad + l.badness + r.badness;
                        if concurrent && badness == 0.0 {
                            let c = Candidate {
                                pose,
                                side_angles_rad: [angles[l.k], angles[r.k]],
                            };
                            let pushes = Leg::ALL.map(|leg| -leg_ray(req, &c, leg).1);
                            if preload_may_balance(pushes, lim.weight, req.preload_n, lim.force_use)
                                == Some(false)
                            {
                                badness = 1.5;
                            }
                        }
                        let score = if badness == 0.0 {
                            pose_score.min(l.score).min(r.score)
                        } else {
                            f64::NAN
                        };
                        let band = |k: usize| k * grid.per_side.max(1) / angles.len().max(1);
                        out.push(Screened {
                            bands: (band(l.k), band(r.k)),
                            cand: Candidate {
                                pose,
                                side_angles_rad: [angles[l.k], angles[r.k]],
                            },
                            score,
                            badness,
                        });
                    }
                }
            }
        }
    }
    out
}

/// Pattern search from a candidate: each of x, y, yaw and the two angles in turn, the step
/// halved each round, within the hold region and the joint ranges. From a feasible plan a move
/// is kept when the plan stays feasible and scores higher; from an infeasible candidate, when
/// the violations shrink (a feasible one ends the search: a grid can step over a narrow window).
fn refine(
    req: &PlanRequest,
    lim: &Limits,
    grid: &SearchGrid,
    start: Candidate,
    rounds: usize,
) -> (Candidate, Evaluation, usize) {
    let h = &req.hold;
    let jm = req.margins.joint_rad;
    let span = |a: [f64; 2], n: usize| (a[1] - a[0]) / (n.max(2) - 1) as f64;
    let angle_step = 0.5 * (lim.amax - lim.amin) / (grid.n_angles.max(2) - 1) as f64;
    let mut step = [
        0.5 * span(h.x_m, grid.nx),
        0.5 * span(h.y_m, grid.ny),
        0.5 * span(h.yaw_rad, grid.nyaw),
        angle_step,
        angle_step,
    ];
    let lo = [
        h.x_m[0],
        h.y_m[0],
        h.yaw_rad[0],
        lim.amin + jm,
        lim.amin + jm,
    ];
    let hi = [
        h.x_m[1],
        h.y_m[1],
        h.yaw_rad[1],
        lim.amax - jm,
        lim.amax - jm,
    ];
    // Lower is better: minus the score when feasible, the badness when not.
    let value = |e: &Evaluation| match e {
        Evaluation::Feasible(p) => -p.score,
        e => e.badness(),
    };
    let mut best = start;
    let mut best_eval = evaluate(req, lim, &start);
    let mut evaluated = 1;
    let started_feasible = matches!(best_eval, Evaluation::Feasible(_));
    for _ in 0..rounds {
        for i in 0..5 {
            for sign in [1.0, -1.0] {
                let mut v = [
                    best.pose.x_m,
                    best.pose.y_m,
                    best.pose.yaw_rad,
                    best.side_angles_rad[0],
                    best.side_angles_rad[1],
                ];
                v[i] = (v[i] + sign * step[i]).clamp(lo[i], hi[i]);
                let c = Candidate {
                    pose: BodyPose {
                        x_m: v[0],
                        y_m: v[1],
                        yaw_rad: v[2],
                    },
                    side_angles_rad: [v[3], v[4]],
                };
                if c == best {
                    continue;
                }
                evaluated += 1;
                let e = evaluate(req, lim, &c);
                let feasible = matches!(e, Evaluation::Feasible(_));
                if started_feasible && !feasible {
                    continue;
                }
                if value(&e) < value(&best_eval) - 1e-9 {
                    best = c;
                    best_eval = e;
                    if feasible && !started_feasible {
                        return (best, best_eval, evaluated);
                    }
                }
            }
        }
        step = step.map(|s| 0.5 * s);
    }
    (best, best_eval, evaluated)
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

/// Phrases the best infeasible candidate's binding failure (a side leg with no rock in reach
/// in a section wider than both legs is "too wide").
fn reason_of(req: &PlanRequest, lim: &Limits, failure: &Failure) -> Reason {
    if let Reason::LegTooLong { leg, .. } = failure.reason {
        if leg != Leg::Central {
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
    }
    failure.reason.clone()
}

/// Plans one section with a given search grid (see [`crate::plan`] for the defaults).
pub fn plan_with(req: &PlanRequest, grid: &SearchGrid) -> Result<PlanOutcome, PlanError> {
    req.validate()?;
    let lim = Limits::of(req);
    let screened = screen(req, &lim, grid);
    let mut candidates = screened.len();
    let mut good: Vec<&Screened> = screened.iter().filter(|s| s.badness == 0.0).collect();
    good.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut plans: Vec<Plan> = Vec::new();
    let mut failed: Vec<Evaluation> = Vec::new();
    // The best of each pair of bands first, then the rest by score.
    let mut chosen: Vec<&Screened> = Vec::with_capacity(grid.screened);
    let mut seen: Vec<(usize, usize)> = Vec::new();
    for s in &good {
        if chosen.len() < grid.screened && !seen.contains(&s.bands) {
            seen.push(s.bands);
            chosen.push(s);
        }
    }
    for s in &good {
        if chosen.len() >= grid.screened {
            break;
        }
        if !chosen.iter().any(|c| std::ptr::eq(*c, *s)) {
            chosen.push(s);
        }
    }
    let mut chosen_cands: Vec<Candidate> = Vec::new();
    for s in chosen {
        match evaluate(req, &lim, &s.cand) {
            Evaluation::Feasible(p) => plans.push(*p),
            e => {
                failed.push(e);
                chosen_cands.push(s.cand);
            }
        }
    }
    if plans.is_empty() {
        let mut bad: Vec<&Screened> = screened.iter().filter(|s| s.badness > 0.0).collect();
        bad.sort_by(|a, b| a.badness.total_cmp(&b.badness));
        let mut starts: Vec<(Candidate, Evaluation)> = bad
            .iter()
            .take(4)
            .map(|s| (s.cand, evaluate(req, &lim, &s.cand)))
            .collect();
        starts.extend(
            failed
                .into_iter()
                .zip(chosen_cands.iter().copied())
                .map(|(e, c)| (c, e)),
        );
        starts.sort_by(|a, b| a.1.badness().total_cmp(&b.1.badness()));
        let mut closest: Option<Evaluation> = None;
        for (cand, _) in starts.iter().take(3) {
            let (_, e, n) = refine(req, &lim, grid, *cand, grid.refine_rounds + 2);
            candidates += n;
            if let Evaluation::Feasible(p) = e {
                plans.push(*p);
                break;
            }
            if closest.as_ref().is_none_or(|c| e.badness() < c.badness()) {
                closest = Some(e);
            }
        }
        if plans.is_empty() {
            let reason = match closest.as_ref().and_then(Evaluation::binding) {
                Some(f) => reason_of(req, &lim, f),
                None => Reason::HoldOutsideSection,
            };
            tracing::debug!(%reason, candidates, "no brace");
            return Ok(PlanOutcome::Infeasible(Infeasible {
                message: reason.to_string(),
                reason,
                candidates,
            }));
        }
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
