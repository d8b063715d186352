//! The forces of a candidate whose geometry holds: the compliant brace (statics (5)), the
//! preload, a push across, the thrust it takes and the whole drilling load path; then the plan
//! with its margins.

use stinger_proto::{Leg, Side, Vec2};

use super::{score, swing_failure, Candidate, Evaluation, Failure, Limits};
use crate::outcome::{Contact, DrillLine, Plan, PlanMargins, Reason};
use crate::request::PlanRequest;
use crate::settle;
use crate::statics::{self, Brace, LoadPath, ThrustLimit};

/// What the geometric checks found: the three contacts, the legs' directions and lengths, and
/// the drill's line.
pub(super) struct Geometry {
    /// The contacts, by `Leg`.
    pub contacts: [Contact; 3],
    /// The legs' unit directions (world), by `Leg`.
    pub dirs: [Vec2; 3],
    /// The legs' lengths to the rock, by `Leg`.
    pub lengths: [f64; 3],
    /// The drill's line.
    pub drill: DrillLine,
}

/// The statics of a brace along the drilling load path.
struct Statics {
    preload_n: [f64; 3],
    capacity_n: f64,
    limited_by: ThrustLimit,
    capacity_forces_n: [f64; 3],
    path: LoadPath,
    floor_left_n: [f64; 3],
}

/// The forces of a candidate whose geometry holds (`failures` is empty), and its plan.
pub(super) fn braced(
    req: &PlanRequest,
    lim: &Limits,
    c: &Candidate,
    geo: Geometry,
    late_swing: bool,
) -> Evaluation {
    let Geometry {
        contacts,
        dirs,
        lengths,
        drill,
    } = geo;
    let hips_rel = Leg::ALL.map(|l| c.pose.rotate(req.spec.hip_offsets_m.of(l)));
    let brace = Brace {
        leg_dirs: dirs,
        hips_rel_m: hips_rel,
        drill_axis: Vec2::new(drill.axis[0], drill.axis[1]),
        drill_origin_rel_m: hips_rel[Leg::Central.index()],
        weight_n: lim.weight,
    };
    // The compliant brace (statics (5)) through the controller's hard brace, the hand-over and
    // drilling at the thrust asked, at the planned contacts and every other face a leg may land
    // on: before the LPs, as it needs none and refuses many candidates.
    let tips = settle::variants(req, c, settle::tips_of(c, dirs, &contacts), lim.ray_reach());
    let settled = settle::check(req, &tips, &brace, c.side_angles_rad)
        .and_then(|k| k.fails_at(req.thrust_n).map_or(Ok(k), Err));
    let settled = match settled {
        Ok(k) => k,
        Err(f) => return Evaluation::infeasible(vec![f], false),
    };
    if late_swing {
        let failures: Vec<Failure> = Side::ALL
            .into_iter()
            .filter_map(|s| swing_failure(req, lim, c, s))
            .collect();
        if !failures.is_empty() {
            return Evaluation::infeasible(failures, true);
        }
    }
    let s = match statics_of(req, lim, c, &brace) {
        Ok(s) => s,
        Err(f) => return Evaluation::infeasible(vec![f], false),
    };
    let (capacity, limited_by, forces) = crate::capacity::bounded(
        req,
        lim,
        &brace,
        s.preload_n,
        &settled,
        (s.capacity_n, s.limited_by, s.capacity_forces_n),
    );
    let stroke_left = lengths.map(|l| (l - lim.lmin).min(lim.lmax - l));
    let joint_left = c.side_angles_rad.map(|a| (a - lim.amin).min(lim.amax - a));
    let reach_left = req.spec.drill.stroke_m - drill.gap_m - req.depth_m;
    let margins = PlanMargins {
        stroke_left_m: stroke_left,
        joint_left_rad: joint_left,
        cone_margin_rad: contacts.map(|k| k.cone_margin_rad),
        drill_reach_left_m: reach_left,
        thrust_left_n: capacity - req.thrust_n,
        load_path_floor_left_n: s.floor_left_n,
        tip_friction_used: settled.worst_share(capacity).map(|w| w / req.mu.max(1e-9)),
    };
    Evaluation::Feasible(Box::new(Plan {
        pose: c.pose,
        side_angles_rad: c.side_angles_rad,
        leg_lengths_m: lengths,
        contacts,
        drill,
        margins,
        thrust_capacity_n: capacity,
        thrust_limited_by: limited_by,
        capacity_forces_n: forces,
        preload_n: s.preload_n,
        brace_preload_n: settled.preload_n(),
        load_path: Some(s.path),
        workspace: None,
        workspace_area_m2: None,
        score: score(req, lim, &margins, capacity),
    }))
}

/// The rigid statics of a brace, in the order the planner has always judged them: the preload,
/// a push across either way, the thrust capacity, then every state of the load path inside the
/// contact floor and the force limit. The first failure ends it.
fn statics_of(
    req: &PlanRequest,
    lim: &Limits,
    c: &Candidate,
    brace: &Brace,
) -> Result<Statics, Failure> {
    let m = &req.margins;
    let unbalanced = || Failure {
        reason: Reason::PreloadUnbalanced {
            least_n: req.preload_n,
            limit_n: lim.force_use,
            weight_n: lim.weight.norm(),
        },
        severity: 1.0,
    };
    let preload = statics::preload(brace, req.preload_n, lim.force_use).ok_or_else(unbalanced)?;
    // The disturbance pushes along the body's x axis, across the tunnel.
    let across = c.pose.rotate(Vec2::new(1.0, 0.0)) * m.lateral_disturbance_n;
    if m.lateral_disturbance_n > 0.0
        && !(statics::holds(brace, across, m.contact_floor_n, lim.force_use)
            && statics::holds(brace, -across, m.contact_floor_n, lim.force_use))
    {
        return Err(Failure {
            reason: Reason::LateralUnheld {
                disturbance_n: m.lateral_disturbance_n,
            },
            severity: 0.8,
        });
    }
    let cap = statics::thrust_capacity(
        brace,
        m.contact_floor_n,
        lim.force_use,
        req.spec.drill.max_thrust_n,
    );
    let cap = match cap {
        Some(k) if k.thrust_n >= req.thrust_n => k,
        other => {
            let capacity = other.map_or(0.0, |k| k.thrust_n);
            return Err(Failure {
                reason: Reason::ThrustTooLow {
                    capacity_n: capacity,
                    asked_n: req.thrust_n,
                    limited_by: other.map(|k| k.limited_by),
                },
                severity: 0.2 + (req.thrust_n - capacity).max(0.0) / req.thrust_n.max(1.0),
            });
        }
    };
    // The whole drilling load path: thrust on with the legs locked, re-braced, thrust off at
    // once, the retract pulling back.
    let pull = m.retract_pull_fraction * req.thrust_n;
    let path = statics::load_path(brace, preload, req.thrust_n, pull, m.sag_fraction)
        .ok_or_else(unbalanced)?;
    let floor_left_n = load_path_floor_left(req, lim, &path)?;
    Ok(Statics {
        preload_n: preload,
        capacity_n: cap.thrust_n,
        limited_by: cap.limited_by,
        capacity_forces_n: cap.leg_forces_n,
        path,
        floor_left_n,
    })
}

/// How far above the contact floor each leg stays over the load path, or the first state in
/// which a leg leaves the floor or passes the force limit.
fn load_path_floor_left(
    req: &PlanRequest,
    lim: &Limits,
    path: &LoadPath,
) -> Result<[f64; 3], Failure> {
    let floor = req.margins.contact_floor_n;
    let mut floor_left = [f64::MAX; 3];
    for (state, f) in path.states() {
        for leg in Leg::ALL {
            let v = f[leg.index()];
            floor_left[leg.index()] = floor_left[leg.index()].min(v - floor);
            if v < floor || v > lim.force_use {
                let miss = (floor - v).max(v - lim.force_use);
                return Err(Failure {
                    reason: Reason::LoadPath {
                        state,
                        leg,
                        force_n: v,
                        floor_n: floor,
                        limit_n: lim.force_use,
                    },
                    severity: 0.1 + miss / lim.force_use,
                });
            }
        }
    }
    Ok(floor_left)
}
