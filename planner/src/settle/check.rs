//! The compliant brace's check of a candidate (statics (5)): its hand-over judged once, then
//! any drilling thrust, as planner failures with their reasons.

use stinger_proto::{Leg, Vec2};

use super::{
    first_failure, share, HandedOver, SettleModel, SettleState, StateForces, TipForce, TipGeometry,
};
use crate::evaluate::{leg_ray, Candidate, Failure};
use crate::outcome::Reason;
use crate::request::PlanRequest;
use crate::statics::Brace;

/// A candidate's compliant brace through the hand-over, ready to be judged at any thrust: one
/// model for the planned contacts and one for each side leg turned by its joint's accuracy
/// either way (where it may really stand: 2 cm along the rock at a metre, often onto another
/// face of a rough roof).
#[derive(Debug, Clone, PartialEq)]
pub struct Checked {
    models: Vec<(SettleModel, HandedOver)>,
    floor_n: f64,
    mu_use: f64,
    pull_fraction: f64,
    sag_fraction: f64,
    /// The largest tangential share of each tip over the hand-over's states, by `Leg`.
    pub hand_over_share: [f64; 3],
}

fn failure(s: &StateForces, leg: Leg, t: TipForce, floor_n: f64, mu_use: f64) -> Failure {
    let excess = if t.normal_n < floor_n {
        (floor_n - t.normal_n) / floor_n.max(1.0)
    } else {
        share(&t) / mu_use.max(1e-6) - 1.0
    };
    Failure {
        reason: Reason::TipLoad {
            state: s.state,
            leg,
            normal_n: t.normal_n,
            tangential_n: t.tangential_n.abs(),
            floor_n,
            share_allowed: mu_use,
        },
        severity: 0.1 + excess.clamp(0.0, 10.0),
    }
}

/// Rays across the patch a tip may land in (its ends, its middle and between).
const PATCH_RAYS: usize = 5;
/// Most polygon edges between two rays' faces taken as faces a tip may land on.
const PATCH_MAX_EDGES: usize = 16;

/// The tip geometries to judge: the planned one, and one for each other face a leg may really
/// land on. The patch is the ledge check's: the leg shifted up to `edge_m` aside (the body
/// settles a few millimetres in the grip), a side leg also turned the same way by up to its
/// joint's accuracy (it stands within that of its target: 2 cm at a metre). Five rays across it
/// find faces, and every edge of the polygon between two rays' faces (a step's riser no ray hit)
/// counts too, with the leg's direction of the nearer ray; an edge facing away from the leg is
/// skipped. A rough roof's step may present a face whose normal is far from the planned one
/// (`koutzi-x+061.0`: a tip planned 3 cm from the foot of a 4 cm roof step landed in its
/// corner and slid). A ray that meets no rock in the stroke is the ledge check's (`NearEdge`).
pub fn variants(
    req: &PlanRequest,
    c: &Candidate,
    tips: [TipGeometry; 3],
    ray_reach_m: f64,
) -> Vec<[TipGeometry; 3]> {
    let mut out = vec![tips];
    let e = req.margins.edge_m;
    let sec = &req.section;
    let n_edges = sec.points().len();
    for leg in Leg::ALL {
        let (hip, dir) = leg_ray(req, c, leg);
        let turn = match leg {
            Leg::Central => 0.0,
            _ => req.spec.side_joints.encoder_accuracy_rad,
        };
        let half_m = e + turn * (tips[leg.index()].tip_rel_m.norm() + e);
        if half_m <= 0.0 || n_edges < 3 {
            continue;
        }
        let aside = Vec2::new(-dir.y, dir.x);
        let hits: Vec<(Vec2, crate::section::RayHit)> = (0..PATCH_RAYS)
            .filter_map(|k| {
                let f = 2.0 * k as f64 / (PATCH_RAYS - 1) as f64 - 1.0;
                let (s, co) = (f * turn).sin_cos();
                let d = Vec2::new(co * dir.x - s * dir.y, s * dir.x + co * dir.y);
                sec.ray(hip + aside * (f * e), d, ray_reach_m)
                    .map(|h| (d, h))
            })
            .collect();
        let nominal = sec.ray(hip, dir, ray_reach_m).map(|h| h.edge);
        let mut faces: Vec<(usize, Vec2, Vec2, Vec2)> = Vec::new();
        let mut add = |edge: usize, point: Vec2, d: Vec2, normal: Vec2| {
            if Some(edge) != nominal && faces.iter().all(|f| f.0 != edge) && normal.dot(&d) < 0.0 {
                faces.push((edge, point, d, normal));
            }
        };
        for (d, h) in &hits {
            add(h.edge, h.point, *d, h.vertex.map_or(h.normal, |(_, n)| n));
        }
        for pair in hits.windows(2) {
            let ((da, a), (db, b)) = (&pair[0], &pair[1]);
            if a.edge == b.edge || (a.point - b.point).norm() > 2.0 * half_m + 0.01 {
                continue;
            }
            // The edges strictly between, along the polygon the shorter way round.
            let fwd = (b.edge + n_edges - a.edge) % n_edges;
            let (from, steps) = if fwd <= n_edges / 2 {
                (a.edge, fwd)
            } else {
                (b.edge, n_edges - fwd)
            };
            if steps > PATCH_MAX_EDGES {
                continue;
            }
            let mid = 0.5 * (a.point + b.point);
            for k in 1..steps {
                let j = (from + k) % n_edges;
                let (p, q) = sec.edge(j);
                let t =
                    ((mid - p).dot(&(q - p)) / (q - p).norm_squared().max(1e-12)).clamp(0.0, 1.0);
                let at = p + (q - p) * t;
                let d = if (at - a.point).norm() <= (at - b.point).norm() {
                    *da
                } else {
                    *db
                };
                add(j, at, d, sec.inward_normal(j));
            }
        }
        for (_, point, d, normal) in faces {
            let mut v = tips;
            v[leg.index()] = TipGeometry {
                tip_rel_m: point - c.pose.position(),
                dir: d,
                normal,
            };
            out.push(v);
        }
    }
    out
}

/// The compliant brace of a candidate (statics (5)) for each tip geometry of `variants`: its
/// hand-over judged, or the first tip that fails. `brace` is the candidate's statics.
pub fn check(
    req: &PlanRequest,
    variants: &[[TipGeometry; 3]],
    brace: &Brace,
    side_angles_rad: [f64; 2],
) -> Result<Checked, Failure> {
    let m = &req.margins;
    let mu_use = req.mu * m.tip_friction_fraction;
    let degenerate = || Failure {
        reason: Reason::PreloadUnbalanced {
            least_n: [req.compliance.hard_threshold_n; 3],
            limit_n: req.spec.legs.max_force_n * m.force_fraction,
            weight_n: brace.weight_n.norm(),
        },
        severity: 1.0,
    };
    let mut hand_over_share = [0.0f64; 3];
    let mut models = Vec::with_capacity(variants.len());
    for tips in variants {
        let model = SettleModel::new(
            *tips,
            req.spec.legs.stiffness_n_per_m,
            &req.compliance,
            brace.weight_n,
            brace.drill_axis,
            brace.drill_origin_rel_m,
            side_angles_rad,
        )
        .ok_or_else(degenerate)?
        .with_landing(req.mu * m.contact_floor_n);
        let (states, handed_over) = model.hand_over().ok_or_else(degenerate)?;
        for s in &states {
            // In the grip a slip is a refused brace, not a fall (the holder carries the body):
            // the whole cone; once nobody holds it, the margin.
            let allowed = if s.state == SettleState::HardBraced {
                req.mu
            } else {
                mu_use
            };
            if let Some((leg, t)) = first_failure(s, m.contact_floor_n, allowed) {
                return Err(failure(s, leg, t, m.contact_floor_n, allowed));
            }
            for (w, t) in hand_over_share.iter_mut().zip(&s.tips) {
                *w = w.max(share(t));
            }
        }
        models.push((model, handed_over));
    }
    Ok(Checked {
        models,
        floor_n: m.contact_floor_n,
        mu_use,
        pull_fraction: m.retract_pull_fraction,
        sag_fraction: m.sag_fraction,
        hand_over_share,
    })
}

impl Checked {
    /// The first tip that fails drilling at `thrust_n`, as a planner failure.
    pub fn fails_at(&self, thrust_n: f64) -> Option<Failure> {
        let pull = self.pull_fraction * thrust_n;
        self.models.iter().find_map(|(model, from)| {
            let Some(states) = model.drilling(from, thrust_n, pull, self.sag_fraction) else {
                return Some(Failure {
                    reason: Reason::DrillTargetUnreachable {
                        detail: "the compliant brace is degenerate under the thrust".into(),
                    },
                    severity: 1.0,
                });
            };
            states.iter().find_map(|s| {
                first_failure(s, self.floor_n, self.mu_use)
                    .map(|(leg, t)| failure(s, leg, t, self.floor_n, self.mu_use))
            })
        })
    }

    /// The preload the controller drills from (after the hand-over, the planned contacts), by
    /// `Leg`.
    pub fn preload_n(&self) -> [f64; 3] {
        self.models.first().map_or([0.0; 3], |(_, h)| h.preload_n)
    }

    /// The largest tangential share of each tip over the hand-over and drilling at `thrust_n`.
    pub fn worst_share(&self, thrust_n: f64) -> [f64; 3] {
        let mut w = self.hand_over_share;
        let pull = self.pull_fraction * thrust_n;
        for (model, from) in &self.models {
            for s in model
                .drilling(from, thrust_n, pull, self.sag_fraction)
                .iter()
                .flatten()
            {
                for (w, t) in w.iter_mut().zip(&s.tips) {
                    *w = w.max(share(t));
                }
            }
        }
        w
    }
}

/// Every state's tip forces of a candidate's compliant brace at `thrust_n`, unjudged (for
/// reports and tests); `None` for a degenerate brace.
pub fn states(
    req: &PlanRequest,
    tips: [TipGeometry; 3],
    brace: &Brace,
    side_angles_rad: [f64; 2],
    thrust_n: f64,
) -> Option<Vec<StateForces>> {
    let model = SettleModel::new(
        tips,
        req.spec.legs.stiffness_n_per_m,
        &req.compliance,
        brace.weight_n,
        brace.drill_axis,
        brace.drill_origin_rel_m,
        side_angles_rad,
    )?
    .with_landing(req.mu * req.margins.contact_floor_n);
    let (mut out, handed) = model.hand_over()?;
    let pull = req.margins.retract_pull_fraction * thrust_n;
    out.extend(model.drilling(&handed, thrust_n, pull, req.margins.sag_fraction)?);
    Some(out)
}

/// The compliant model's inputs for a plan (its pose, angles and contacts), to re-judge it.
pub fn of_plan(req: &PlanRequest, plan: &crate::Plan) -> ([TipGeometry; 3], Brace) {
    let c = crate::evaluate::Candidate {
        pose: plan.pose,
        side_angles_rad: plan.side_angles_rad,
    };
    let dirs = Leg::ALL.map(|l| crate::evaluate::leg_ray(req, &c, l).1);
    let hips_rel = Leg::ALL.map(|l| c.pose.rotate(req.spec.hip_offsets_m.of(l)));
    let brace = Brace {
        leg_dirs: dirs,
        hips_rel_m: hips_rel,
        drill_axis: Vec2::new(plan.drill.axis[0], plan.drill.axis[1]),
        drill_origin_rel_m: hips_rel[Leg::Central.index()],
        weight_n: req.gravity_mps2 * req.mass_kg,
    };
    (tips_of(&c, dirs, &plan.contacts), brace)
}

/// The compliant model's tip geometry of a candidate: its contacts and leg directions.
pub fn tips_of(
    c: &Candidate,
    dirs: [Vec2; 3],
    contacts: &[crate::outcome::Contact; 3],
) -> [TipGeometry; 3] {
    std::array::from_fn(|i| TipGeometry {
        tip_rel_m: Vec2::new(contacts[i].point_m[0], contacts[i].point_m[1]) - c.pose.position(),
        dir: dirs[i],
        normal: Vec2::new(contacts[i].normal[0], contacts[i].normal[1]),
    })
}
