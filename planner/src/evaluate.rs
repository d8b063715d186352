//! One candidate brace (body pose and side angles) checked against every constraint: leg rays
//! to the rock, stroke, joint range, friction cones, the folded swing, the drill's reach, then
//! the statics. Gives the plan, or the failed constraints with how far each is violated.

use stinger_proto::kinematics::leg_direction_body;
use stinger_proto::{BodyPose, Leg, Side, Vec2};

use crate::outcome::{DrillLine, Plan, PlanMargins, Reason};
use crate::reach::ArmRegion;
use crate::request::{DrillTarget, HoldRegion, PlanRequest};
use crate::settle;
use crate::statics::{self, Brace};

pub use crate::contact::{leg_contact, near_edge, off_normal, swing_blocked_at};

/// Longest step between checked angles of a folded side leg's swing (3 deg).
pub const SWING_STEP_RAD: f64 = 0.0524;

/// How far out rays look for rock, in leg lengths: far enough to say how far the rock is.
pub(crate) const RAY_REACH_FACTOR: f64 = 4.0;

/// Largest distance between a rock point target and where the drill's line meets the rock.
const TARGET_TOL_M: f64 = 0.005;

/// A body pose and side angles to check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Body pose.
    pub pose: BodyPose,
    /// Side joint angles, by `Side`.
    pub side_angles_rad: [f64; 2],
}

/// One failed constraint and how far it is violated (normalised; larger is worse).
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// What fails, in numbers.
    pub reason: Reason,
    /// Normalised violation, > 0.
    pub severity: f64,
}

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

/// Limits of a request, derived once.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Leg length limits of the spec.
    pub lmin: f64,
    /// Longest leg.
    pub lmax: f64,
    /// Usable lengths (stroke margin off both ends).
    pub lmin_use: f64,
    /// Usable longest.
    pub lmax_use: f64,
    /// Joint limits of the spec.
    pub amin: f64,
    /// Upper joint limit.
    pub amax: f64,
    /// Friction cone half-angle, atan(mu).
    pub cone: f64,
    /// Cone half-angle less the margin.
    pub cone_use: f64,
    /// Usable leg force.
    pub force_use: f64,
    /// Weight in the plane.
    pub weight: Vec2,
    /// The deployer arm's region in this section, when the request has an arm.
    pub arm: Option<ArmRegion>,
}

impl Limits {
    /// Derives the limits of a (validated) request.
    pub fn of(req: &PlanRequest) -> Limits {
        let (lmin, lmax) = req.spec.leg_length_range();
        let (amin, amax) = req.spec.side_angle_range(Side::Left);
        let m = &req.margins;
        let cone = req.mu.atan();
        Limits {
            lmin,
            lmax,
            lmin_use: lmin + m.stroke_m,
            lmax_use: lmax - m.stroke_m,
            amin,
            amax,
            cone,
            cone_use: cone - m.cone_rad,
            force_use: req.spec.legs.max_force_n * m.force_fraction,
            weight: req.gravity_mps2 * req.mass_kg,
            arm: req.arm.map(|a| a.region(&req.section, &req.margins)),
        }
    }

    /// True when the deployer can hold the body at `pose` (the box, and the arm's reach).
    pub fn holdable(&self, hold: &HoldRegion, pose: &BodyPose) -> bool {
        hold.contains(pose.x_m, pose.y_m, pose.yaw_rad)
            && self.arm.is_none_or(|a| {
                a.holds(pose.position())
                    && (a.bounds.yaw_rad[0]..=a.bounds.yaw_rad[1]).contains(&pose.yaw_rad)
            })
    }

    pub(crate) fn ray_reach(&self) -> f64 {
        RAY_REACH_FACTOR * self.lmax
    }
}

/// Hip (world) and unit direction (world) of a leg.
pub fn leg_ray(req: &PlanRequest, c: &Candidate, leg: Leg) -> (Vec2, Vec2) {
    let hip = c.pose.to_world(req.spec.hip_offsets_m.of(leg));
    let dir = c.pose.rotate(leg_direction_body(leg, c.side_angles_rad));
    (hip, dir)
}

/// The drill's unit axis at a candidate (towards the rock): the up axis, or towards the rock
/// point.
pub fn drill_axis(req: &PlanRequest, c: &Candidate) -> Vec2 {
    let up = c.pose.up();
    match req.drill {
        DrillTarget::UpAxis => up,
        DrillTarget::RockPoint { point_m } => {
            let origin = c.pose.to_world(req.spec.hip_offsets_m.of(Leg::Central));
            let v = Vec2::new(point_m[0], point_m[1]) - origin;
            if v.norm() < 1e-9 {
                up
            } else {
                v.normalize()
            }
        }
    }
}

/// The drill's line to the rock, or what fails (pushed onto `failures`).
pub fn drill_line(
    req: &PlanRequest,
    lim: &Limits,
    c: &Candidate,
    failures: &mut Vec<Failure>,
) -> Option<DrillLine> {
    let d = &req.spec.drill;
    let failed_before = failures.len();
    let origin = c.pose.to_world(req.spec.hip_offsets_m.of(Leg::Central));
    let up = c.pose.up();
    let axis = match req.drill {
        DrillTarget::UpAxis => up,
        DrillTarget::RockPoint { point_m } => {
            let p = Vec2::new(point_m[0], point_m[1]);
            let v = p - origin;
            if v.norm() < 1e-9 {
                failures.push(Failure {
                    reason: Reason::DrillTargetUnreachable {
                        detail: "the rock point is at the drill".into(),
                    },
                    severity: 1.0,
                });
                return None;
            }
            let axis = v.normalize();
            let off = axis.dot(&up).clamp(-1.0, 1.0).acos();
            if off > d.max_align_rad {
                failures.push(Failure {
                    reason: Reason::DrillTargetUnreachable {
                        detail: format!(
                            "the rock point is {:.0} deg off the up axis, the drill aligns within {:.0} deg",
                            off.to_degrees(),
                            d.max_align_rad.to_degrees()
                        ),
                    },
                    severity: (off - d.max_align_rad) / d.max_align_rad.max(1e-3),
                });
            }
            axis
        }
    };
    let Some(hit) = req.section.ray(origin, axis, lim.ray_reach()) else {
        failures.push(Failure {
            reason: Reason::DrillTargetUnreachable {
                detail: "no rock along the drill's axis".into(),
            },
            severity: RAY_REACH_FACTOR,
        });
        return None;
    };
    if let DrillTarget::RockPoint { point_m } = req.drill {
        let miss = (hit.point - Vec2::new(point_m[0], point_m[1])).norm();
        if miss > TARGET_TOL_M {
            failures.push(Failure {
                reason: Reason::DrillTargetUnreachable {
                    detail: format!(
                        "the drill's line meets the rock {miss:.3} m from the rock point"
                    ),
                },
                severity: miss / d.stroke_m,
            });
        }
    }
    // The bit pushes on the face like a leg's tip: outside the face's friction cone it skids
    // (and at a vertex the worse face counts).
    // A bit square to the face never skids, however slick the rock.
    let (off, _) = off_normal(&hit, axis);
    let cone = lim.cone_use.max(0.0);
    if off > cone {
        failures.push(Failure {
            reason: Reason::DrillOffNormal {
                off_normal_deg: off.to_degrees(),
                cone_deg: cone.to_degrees(),
            },
            severity: (off - cone) / lim.cone.max(1e-3),
        });
    }
    let gap = hit.distance_m - d.base_reach_m;
    let usable = d.stroke_m - req.margins.reach_m;
    if gap <= 0.0 {
        failures.push(Failure {
            reason: Reason::DrillTooClose { gap_m: gap },
            severity: 1.0 - gap / d.stroke_m,
        });
    } else if gap + req.depth_m > usable {
        failures.push(Failure {
            reason: Reason::DrillOutOfReach {
                gap_m: gap,
                depth_m: req.depth_m,
                stroke_m: usable,
            },
            severity: (gap + req.depth_m - usable) / d.stroke_m,
        });
    }
    // The drill unit's line from the body to the face keeps clear of every other rock, up to
    // where the face itself (inclined `off` to the axis) comes within the margin of it. Judged
    // for a line the drill could use at all, so a refusal names what else is wrong with it.
    let need = req.margins.drill_clearance_m;
    let free_m = hit.distance_m - need / off.cos().max(0.5);
    let drillable = failures.len() == failed_before;
    if drillable && need > 0.0 && free_m > 0.0 {
        // The segment's end lies `need` from the face itself: judged with a micrometre's slack.
        let clearance = req
            .section
            .segment_clearance(origin, origin + axis * free_m);
        if clearance < need - 1e-6 {
            failures.push(Failure {
                reason: Reason::DrillLineNearRock {
                    clearance_m: clearance,
                    needed_m: need,
                },
                severity: (need - clearance) / d.stroke_m,
            });
        }
    }
    Some(DrillLine {
        axis: [axis.x, axis.y],
        rock_point_m: [hit.point.x, hit.point.y],
        gap_m: gap,
    })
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
    if !req.section.contains(c.pose.position()) {
        failures.push(Failure {
            reason: Reason::HoldOutsideSection,
            severity: 10.0,
        });
        return Evaluation::Infeasible {
            failures,
            geometric: true,
        };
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
        if let Some((hit, contact)) = leg_contact(lim, leg, hit, dir, &mut failures) {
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
    let drill = drill_line(req, lim, c, &mut failures);
    let (Some(drill), [cc, cl, cr]) = (drill, contacts.as_slice()) else {
        return Evaluation::Infeasible {
            failures,
            geometric: true,
        };
    };
    if !failures.is_empty() {
        return Evaluation::Infeasible {
            failures,
            geometric: true,
        };
    }
    let contacts = [*cc, *cl, *cr];
    let hips_rel = Leg::ALL.map(|l| c.pose.rotate(req.spec.hip_offsets_m.of(l)));
    let brace = Brace {
        leg_dirs: dirs,
        hips_rel_m: hips_rel,
        drill_axis: Vec2::new(drill.axis[0], drill.axis[1]),
        drill_origin_rel_m: hips_rel[Leg::Central.index()],
        weight_n: lim.weight,
    };
    let m = &req.margins;
    // The compliant brace (statics (5)) through the controller's hard brace, the hand-over and
    // drilling at the thrust asked, at the planned contacts and every other face a leg may land
    // on: before the LPs, as it needs none and refuses many candidates.
    let tips = settle::variants(req, c, settle::tips_of(c, dirs, &contacts), lim.ray_reach());
    let settled = settle::check(req, &tips, &brace, c.side_angles_rad)
        .and_then(|k| k.fails_at(req.thrust_n).map_or(Ok(k), Err));
    let settled = match settled {
        Ok(k) => k,
        Err(f) => {
            failures.push(f);
            return Evaluation::Infeasible {
                failures,
                geometric: false,
            };
        }
    };
    if late_swing {
        failures.extend(
            Side::ALL
                .into_iter()
                .filter_map(|s| swing_failure(req, lim, c, s)),
        );
        if !failures.is_empty() {
            return Evaluation::Infeasible {
                failures,
                geometric: true,
            };
        }
    }
    let Some(preload) = statics::preload(&brace, req.preload_n, lim.force_use) else {
        failures.push(Failure {
            reason: Reason::PreloadUnbalanced {
                least_n: req.preload_n,
                limit_n: lim.force_use,
                weight_n: lim.weight.norm(),
            },
            severity: 1.0,
        });
        return Evaluation::Infeasible {
            failures,
            geometric: false,
        };
    };
    let across = c.pose.rotate(Vec2::new(1.0, 0.0)) * m.lateral_disturbance_n;
    if m.lateral_disturbance_n > 0.0
        && !(statics::holds(&brace, across, m.contact_floor_n, lim.force_use)
            && statics::holds(&brace, -across, m.contact_floor_n, lim.force_use))
    {
        failures.push(Failure {
            reason: Reason::LateralUnheld {
                disturbance_n: m.lateral_disturbance_n,
            },
            severity: 0.8,
        });
        return Evaluation::Infeasible {
            failures,
            geometric: false,
        };
    }
    let cap = statics::thrust_capacity(
        &brace,
        m.contact_floor_n,
        lim.force_use,
        req.spec.drill.max_thrust_n,
    );
    let cap = match cap {
        Some(k) if k.thrust_n >= req.thrust_n => k,
        other => {
            let capacity = other.map_or(0.0, |k| k.thrust_n);
            failures.push(Failure {
                reason: Reason::ThrustTooLow {
                    capacity_n: capacity,
                    asked_n: req.thrust_n,
                    limited_by: other.map(|k| k.limited_by),
                },
                severity: 0.2 + (req.thrust_n - capacity).max(0.0) / req.thrust_n.max(1.0),
            });
            return Evaluation::Infeasible {
                failures,
                geometric: false,
            };
        }
    };
    let (capacity, limited_by, forces) = (cap.thrust_n, cap.limited_by, cap.leg_forces_n);
    // The whole drilling load path: thrust on with the legs locked, re-braced, thrust off at
    // once, the retract pulling back.
    let pull = m.retract_pull_fraction * req.thrust_n;
    let Some(path) = statics::load_path(&brace, preload, req.thrust_n, pull, m.sag_fraction) else {
        failures.push(Failure {
            reason: Reason::PreloadUnbalanced {
                least_n: req.preload_n,
                limit_n: lim.force_use,
                weight_n: lim.weight.norm(),
            },
            severity: 1.0,
        });
        return Evaluation::Infeasible {
            failures,
            geometric: false,
        };
    };
    let mut floor_left = [f64::MAX; 3];
    for (state, f) in path.states() {
        for leg in Leg::ALL {
            let v = f[leg.index()];
            floor_left[leg.index()] = floor_left[leg.index()].min(v - m.contact_floor_n);
            if v < m.contact_floor_n || v > lim.force_use {
                let miss = (m.contact_floor_n - v).max(v - lim.force_use);
                failures.push(Failure {
                    reason: Reason::LoadPath {
                        state,
                        leg,
                        force_n: v,
                        floor_n: m.contact_floor_n,
                        limit_n: lim.force_use,
                    },
                    severity: 0.1 + miss / lim.force_use,
                });
                return Evaluation::Infeasible {
                    failures,
                    geometric: false,
                };
            }
        }
    }
    let (capacity, limited_by, forces) = crate::capacity::bounded(
        req,
        lim,
        &brace,
        preload,
        &settled,
        (capacity, limited_by, forces),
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
        load_path_floor_left_n: floor_left,
        tip_friction_used: settled.worst_share(capacity).map(|w| w / req.mu.max(1e-9)),
    };
    let plan = Plan {
        pose: c.pose,
        side_angles_rad: c.side_angles_rad,
        leg_lengths_m: lengths,
        contacts,
        drill,
        margins,
        thrust_capacity_n: capacity,
        thrust_limited_by: limited_by,
        capacity_forces_n: forces,
        preload_n: preload,
        brace_preload_n: settled.preload_n(),
        load_path: Some(path),
        workspace: None,
        workspace_area_m2: None,
        score: score(req, lim, &margins, capacity),
    };
    Evaluation::Feasible(Box::new(plan))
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
