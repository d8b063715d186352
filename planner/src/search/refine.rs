//! The pattern-search refinement of a candidate (`search`): from a plan, towards a higher
//! score among the moves that brace; from a refused candidate, towards smaller violations.

use stinger_proto::BodyPose;

use super::{plan_of, SearchGrid};
use crate::evaluate::{evaluate, Candidate, Evaluation, Limits};
use crate::request::PlanRequest;

/// Pattern search from a candidate: each of x, y, yaw and the two angles in turn, the step
/// halved each round, within the hold region and the joint ranges. From a feasible plan a move
/// is kept when the plan stays feasible and scores higher; from an infeasible candidate, when
/// the violations shrink (a feasible one ends the search: a grid can step over a narrow window).
pub(crate) fn refine(
    req: &PlanRequest,
    lim: &Limits,
    grid: &SearchGrid,
    start: Candidate,
    rounds: usize,
) -> (Candidate, Evaluation, usize) {
    let h = &req.hold;
    let jm = req.margins.joint_rad;
    let angle_step = (lim.amax - lim.amin) / (grid.n_angles.max(2) - 1) as f64;
    let mut step = [
        2.0 * grid.pose_step_m,
        2.0 * grid.pose_step_m,
        2.0 * grid.yaw_step_rad,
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
                // From a plan only the moves that brace count, so they get the search's check;
                // from a refused candidate every failure counts (its badness).
                let e = if started_feasible {
                    match plan_of(req, lim, grid, &c) {
                        Some(p) => Evaluation::Feasible(Box::new(p)),
                        None => continue,
                    }
                } else {
                    evaluate(req, lim, &c)
                };
                let feasible = matches!(e, Evaluation::Feasible(_));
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
