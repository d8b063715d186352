//! One candidate brace (body pose and side angles) checked against every constraint: leg rays
//! to the rock, stroke, joint range, friction cones, the folded swing, the drill's reach, then
//! the statics. Gives the plan, or the failed constraints with how far each is violated.

use stinger_proto::{Leg, Side, Vec2};

use crate::outcome::{Plan, PlanMargins, Reason};
use crate::request::PlanRequest;

mod drill;
mod forces;

pub use drill::{drill_axis, drill_line};

pub(crate) use crate::candidate::RAY_REACH_FACTOR;
pub use crate::candidate::{leg_ray, Candidate, Failure, Limits, SWING_STEP_RAD};
pub use crate::contact::{leg_contact, near_edge, off_normal, swing_blocked_at};

/// The result of checking one candidate.
#[derive(Debug, Clone, PartialEq)]
pub enum Evaluation {
    /// Every constraint holds.
    Feasible(Box<Plan>),
    /// These fail; `geometric` tells whether the statics were not reached.
    Infeasible {
        /// The failures, in check order.
        failures: Vec<Failure>,
        /// True when a geometric check failed (the statics were not run).
        geometric: bool,
    },
}

impl Evaluation {
    /// An infeasible candidate with these failures.
    pub(crate) fn infeasible(failures: Vec<Failure>, geometric: bool) -> Evaluation {
        Evaluation::Infeasible {
            failures,
            geometric,
        }
    }

    /// Ranking of an infeasible candidate: fewer and smaller violations are closer to a brace.
    pub fn badness(&self) -> f64 {
        match self {
            Evaluation::Feasible(_) => 0.0,
            Evaluation::Infeasible {
                failures,
                geometric,
            } => {
                let base: f64 = failures.iter().map(|f| 1.0 + f.severity).sum();
                if *geometric {
                    base + 2.0
                } else {
                    base
                }
            }
        }
    }

    /// The binding failure: the most severe one.
    pub fn binding(&self) -> Option<&Failure> {
        match self {
            Evaluation::Feasible(_) => None,
            Evaluation::Infeasible { failures, .. } => failures
                .iter()
                .max_by(|a, b| a.severity.total_cmp(&b.severity)),
        }
    }
}

/// Checks one candidate against every constraint (geometry first, then statics).
pub fn evaluate(req: &PlanRequest, lim: &Limits, c: &Candidate) -> Evaluation {
    evaluate_with(req, lim, c, false)
}

/// The same verdict as [`evaluate`] on whether a candidate braces, the folded swing (many ray
/// casts) checked only once statics (5) holds: for the search, which needs only the plans (a
/// refusal's closest candidate needs every geometric failure, so takes `evaluate`).
pub(crate) fn evaluate_for_search(req: &PlanRequest, lim: &Limits, c: &Candidate) -> Evaluation {
    evaluate_with(req, lim, c, true)
}

fn swing_failure(req: &PlanRequest, lim: &Limits, c: &Candidate, side: Side) -> Option<Failure> {
    let a = c.side_angles_rad[side.index()];
    swing_blocked_at(req, lim, c, side).map(|at| Failure {
        reason: Reason::SwingBlocked {
            side,
            at_deg: at.to_degrees(),
            to_deg: a.to_degrees(),
        },
        severity: 0.5 + (a - at).abs() / std::f64::consts::PI,
    })
}

fn evaluate_with(req: &PlanRequest, lim: &Limits, c: &Candidate, late_swing: bool) -> Evaluation {
    let mut failures = Vec::new();
    match geometry(req, lim, c, late_swing, &mut failures) {
        Some(geo) if failures.is_empty() => forces::braced(req, lim, c, geo, late_swing),
        _ => Evaluation::infeasible(failures, true),
    }
}

/// The geometric checks of a candidate: the hold, the legs' rays to the rock, the side joints
/// (and their swing unless `late_swing`), the drill's line. `None` when a leg or the drill has no
/// contact to judge further; every failure found is on `failures`.
fn geometry(
    req: &PlanRequest,
    lim: &Limits,
    c: &Candidate,
    late_swing: bool,
    failures: &mut Vec<Failure>,
) -> Option<forces::Geometry> {
    if !req.section.contains(c.pose.position()) {
        failures.push(Failure {
            reason: Reason::HoldOutsideSection,
            severity: 10.0,
        });
        return None;
    }
    if !lim.holdable(&req.hold, &c.pose) {
        failures.push(Failure {
            reason: Reason::OutOfReach {
                x_m: c.pose.x_m,
                y_m: c.pose.y_m,
                yaw_deg: c.pose.yaw_rad.to_degrees(),
            },
            severity: 1.0,
        });
    }
    let mut contacts = Vec::with_capacity(3);
    let mut dirs = [Vec2::zeros(); 3];
    let mut lengths = [0.0; 3];
    for leg in Leg::ALL {
        let (hip, dir) = leg_ray(req, c, leg);
        dirs[leg.index()] = dir;
        let hit = req.section.ray(hip, dir, lim.ray_reach());
        let before = failures.len();
        if let Some((hit, contact)) = leg_contact(lim, leg, hit, dir, failures) {
            lengths[leg.index()] = hit.distance_m;
            contacts.push(contact);
            // Only a contact that passes on its own is looked at aside.
            if failures.len() == before {
                failures.extend(near_edge(req, lim, leg, hip, dir));
            }
        }
    }
    let jm = req.margins.joint_rad;
    for side in Side::ALL {
        let a = c.side_angles_rad[side.index()];
        if a < lim.amin + jm || a > lim.amax - jm {
            failures.push(Failure {
                reason: Reason::JointOutOfRange {
                    side,
                    angle_deg: a.to_degrees(),
                    min_deg: (lim.amin + jm).to_degrees(),
                    max_deg: (lim.amax - jm).to_degrees(),
                },
                severity: 1.0,
            });
        } else if !late_swing {
            failures.extend(swing_failure(req, lim, c, side));
        }
    }
    let drill = drill_line(req, lim, c, failures)?;
    let [cc, cl, cr] = contacts.as_slice() else {
        return None;
    };
    Some(forces::Geometry {
        contacts: [*cc, *cl, *cr],
        dirs,
        lengths,
        drill,
    })
}

/// The smallest normalised margin of a plan, in [0, 1].
pub fn min_margin(req: &PlanRequest, lim: &Limits, m: &PlanMargins) -> f64 {
    let half_stroke = 0.5 * (lim.lmax - lim.lmin);
    let half_joint = 0.5 * (lim.amax - lim.amin);
    let stroke = m.stroke_left_m.iter().fold(f64::MAX, |a, &b| a.min(b)) / half_stroke;
    let joint = m.joint_left_rad.iter().fold(f64::MAX, |a, &b| a.min(b)) / half_joint;
    let cone = m.cone_margin_rad.iter().fold(f64::MAX, |a, &b| a.min(b)) / lim.cone.max(1e-3);
    let reach = m.drill_reach_left_m / req.spec.drill.stroke_m;
    stroke.min(joint).min(cone).min(reach).clamp(0.0, 1.0)
}

fn score(req: &PlanRequest, lim: &Limits, m: &PlanMargins, capacity_n: f64) -> f64 {
    0.5 * min_margin(req, lim, m) + 0.5 * (capacity_n / req.spec.drill.max_thrust_n).clamp(0.0, 1.0)
}
