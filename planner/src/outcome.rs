//! What the planner answers: a [`Plan`] (with margins and ranked alternatives) or a specific
//! [`Reason`] why no brace exists.

use serde::{Deserialize, Serialize};
use stinger_proto::{BodyPose, Leg, Side, Workspace};

use crate::statics::ThrustLimit;

/// One leg tip on the rock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// The tip, section frame.
    pub point_m: [f64; 2],
    /// Inward unit normal of the rock there (at a vertex: the worse of the two edges').
    pub normal: [f64; 2],
    /// Index of the polygon edge hit.
    pub edge: usize,
    /// Set when the tip lies on a vertex (within 1 mm): its index.
    pub vertex: Option<usize>,
    /// Angle between the leg's push on the rock and the normal.
    pub off_normal_rad: f64,
    /// Friction cone half-angle minus `off_normal_rad` (positive: inside the cone).
    pub cone_margin_rad: f64,
}

/// What each constraint has left in a plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanMargins {
    /// Stroke left per leg to the nearer end (minimum or maximum length), by `Leg`.
    pub stroke_left_m: [f64; 3],
    /// Joint angle left per side to the nearer limit, by `Side`.
    pub joint_left_rad: [f64; 2],
    /// Angle inside each contact's friction cone, by `Leg`.
    pub cone_margin_rad: [f64; 3],
    /// Drill stroke left once the hole is at depth.
    pub drill_reach_left_m: f64,
    /// Thrust capacity beyond the thrust asked.
    pub thrust_left_n: f64,
    /// Least force over the drilling load path's states above the contact floor, by `Leg`.
    #[serde(default)]
    pub load_path_floor_left_n: [f64; 3],
    /// The largest share of its friction (tangential over normal force, over `mu`) each tip
    /// uses in the compliant brace's states (statics (5)), by `Leg`.
    #[serde(default)]
    pub tip_friction_used: [f64; 3],
}

/// The drill's line to the rock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DrillLine {
    /// Unit axis, from the drill towards the rock.
    pub axis: [f64; 2],
    /// Where the bit meets the rock.
    pub rock_point_m: [f64; 2],
    /// Distance the bit travels (from retracted) before it touches the rock.
    pub gap_m: f64,
}

/// A brace that keeps every limit and margin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Body pose, section frame.
    pub pose: BodyPose,
    /// Side joint angles, by `Side`.
    pub side_angles_rad: [f64; 2],
    /// Leg lengths hip to tip at contact, by `Leg`.
    pub leg_lengths_m: [f64; 3],
    /// The three contacts, by `Leg`.
    pub contacts: [Contact; 3],
    /// The drill's line.
    pub drill: DrillLine,
    /// What is left of each limit.
    pub margins: PlanMargins,
    /// Largest drill thrust the brace holds with every leg within its limits.
    pub thrust_capacity_n: f64,
    /// What binds the capacity.
    pub thrust_limited_by: ThrustLimit,
    /// Leg forces at the capacity, by `Leg`.
    pub capacity_forces_n: [f64; 3],
    /// The planned preload (least-total balance meeting the requested least forces), by `Leg`.
    pub preload_n: [f64; 3],
    /// The leg forces the controller's hard brace leaves after the hand-over (the compliant
    /// model, statics (5)): what the drill starts from, by `Leg`.
    #[serde(default)]
    pub brace_preload_n: [f64; 3],
    /// The drilling load path from that preload (locked legs, one re-brace), see `statics`.
    pub load_path: Option<crate::statics::LoadPath>,
    /// The workspace at these anchors (paper Fig. 2), where the analysis applies.
    pub workspace: Option<Workspace>,
    /// Its area, m^2 (`None` where the analysis refuses the spec).
    pub workspace_area_m2: Option<f64>,
    /// Score in [0, 1]: half the smallest normalised margin, half the thrust capacity's
    /// fraction of the drill's limit.
    pub score: f64,
}

/// Why no brace was found: the best candidate's binding constraint, in numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Reason {
    /// The tunnel is wider than the side legs can span.
    TooWide {
        /// Width at the hold region's middle height.
        width_m: f64,
        /// What the legs span, both side legs at full length.
        reach_m: f64,
    },
    /// A leg's rock is beyond its longest length (with the stroke margin).
    LegTooLong {
        /// Which leg.
        leg: Leg,
        /// Distance to the rock (`None`: no rock within reach at all).
        length_m: Option<f64>,
        /// Usable maximum.
        max_m: f64,
    },
    /// A leg's rock is closer than its shortest length (with the stroke margin).
    LegTooShort {
        /// Which leg.
        leg: Leg,
        /// Distance to the rock.
        length_m: f64,
        /// Usable minimum.
        min_m: f64,
    },
    /// A contact's leg axis lies outside the friction cone (with the margin).
    OutsideCone {
        /// Which leg.
        leg: Leg,
        /// Angle of its push off the rock's normal.
        off_normal_deg: f64,
        /// The cone's half-angle, atan(mu), less the margin.
        cone_deg: f64,
    },
    /// A side leg cannot swing open from folded at its shortest length.
    SwingBlocked {
        /// Which side.
        side: Side,
        /// The angle where its tip meets the rock.
        at_deg: f64,
        /// The angle it must reach.
        to_deg: f64,
    },
    /// A side angle is outside the joint's range (with the margin).
    JointOutOfRange {
        /// Which side.
        side: Side,
        /// The angle.
        angle_deg: f64,
        /// Usable lower limit.
        min_deg: f64,
        /// Usable upper limit.
        max_deg: f64,
    },
    /// The drill cannot reach the rock, hole included.
    DrillOutOfReach {
        /// Distance from the retracted bit to the rock.
        gap_m: f64,
        /// Hole depth asked.
        depth_m: f64,
        /// The drill's usable stroke.
        stroke_m: f64,
    },
    /// The drill meets the rock outside the face's friction cone: its bit would skid along the
    /// face instead of collaring a hole.
    DrillOffNormal {
        /// Angle of the drill's axis off the face's normal where it meets the rock.
        off_normal_deg: f64,
        /// The cone's half-angle, atan(mu), less the margin.
        cone_deg: f64,
    },
    /// A leg's tip lands next to a rock edge it could slip past: the rock a little aside of
    /// it is out of the leg's stroke (a ledge, a corner).
    NearEdge {
        /// Which leg.
        leg: Leg,
        /// How far aside the rock was looked at (`Margins::edge_m`).
        aside_m: f64,
        /// Distance to the rock there (`None`: none within reach).
        length_m: Option<f64>,
    },
    /// The drill's line passes other rock on its way to the face closer than the margin
    /// (`Margins::drill_clearance_m`): a spike or a step beside the drill unit.
    DrillLineNearRock {
        /// Least distance from the line to that rock.
        clearance_m: f64,
        /// The margin asked.
        needed_m: f64,
    },
    /// The retracted bit already touches (or is in) the rock.
    DrillTooClose {
        /// Distance from the retracted bit to the rock (negative: inside).
        gap_m: f64,
    },
    /// The rock point is not where the drill's line first meets the rock, or out of alignment.
    DrillTargetUnreachable {
        /// What is wrong, in words.
        detail: String,
    },
    /// The body cannot be held where the region says (outside the polygon).
    HoldOutsideSection,
    /// The deployer cannot hold the body at this pose (outside its box or its arm's reach).
    OutOfReach {
        /// Body point x.
        x_m: f64,
        /// Body point y.
        y_m: f64,
        /// Yaw.
        yaw_deg: f64,
    },
    /// The deployer's arm cannot carry the body.
    PayloadTooHeavy {
        /// Body and gripper.
        load_kg: f64,
        /// The arm's rated payload.
        payload_kg: f64,
    },
    /// No leg forces within the limits hold the planned preload in balance.
    PreloadUnbalanced {
        /// Least forces asked, by `Leg`.
        least_n: [f64; 3],
        /// Usable force limit.
        limit_n: f64,
        /// The weight in the plane.
        weight_n: f64,
    },
    /// The preloaded brace cannot hold the lateral disturbance.
    LateralUnheld {
        /// The disturbance asked.
        disturbance_n: f64,
    },
    /// A state of the drilling load path takes a leg off the rock or over its limit.
    LoadPath {
        /// Which state.
        state: crate::statics::LoadState,
        /// Which leg.
        leg: Leg,
        /// Its force then.
        force_n: f64,
        /// The contact floor.
        floor_n: f64,
        /// The usable limit.
        limit_n: f64,
    },
    /// In a state of the compliant brace (statics (5): the hand-over's settle, the drilling
    /// thrust, the retract), a tip would slide along the rock or leave it.
    TipLoad {
        /// Which state.
        state: crate::settle::SettleState,
        /// Which leg.
        leg: Leg,
        /// Its normal force then.
        normal_n: f64,
        /// Its force along the rock then (magnitude).
        tangential_n: f64,
        /// The least normal force (the contact floor).
        floor_n: f64,
        /// The share of the normal force friction may carry: mu times the friction margin.
        share_allowed: f64,
    },
    /// The brace holds less thrust than asked.
    ThrustTooLow {
        /// What it holds.
        capacity_n: f64,
        /// What was asked.
        asked_n: f64,
        /// What binds.
        limited_by: Option<ThrustLimit>,
    },
}

impl std::fmt::Display for Reason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Reason::DrillOutOfReach {
                gap_m,
                depth_m,
                stroke_m,
            } => write!(
                f,
                "rock {gap_m:.2} m from the drill, plus a {depth_m:.2} m hole; its stroke is {stroke_m:.2} m"
            ),
            Reason::DrillOffNormal {
                off_normal_deg,
                cone_deg,
            } => write!(
                f,
                "the drill meets the rock {off_normal_deg:.0} deg off its normal, the friction cone is {cone_deg:.0} deg: the bit would skid"
            ),
            Reason::DrillLineNearRock {
                clearance_m,
                needed_m,
            } => write!(
                f,
                "the drill's line passes {:.0} mm from the rock before its face, it must keep {:.0} mm",
                clearance_m * 1000.0,
                needed_m * 1000.0
            ),
            Reason::DrillTooClose { gap_m } => write!(
                f,
                "the retracted bit is {:.3} m from the rock: no room to start",
                gap_m
            ),
            Reason::DrillTargetUnreachable { detail } => write!(f, "drill target: {detail}"),
            Reason::PreloadUnbalanced {
                least_n,
                limit_n,
                weight_n,
            } => write!(
                f,
                "no leg forces between {:.0}/{:.0}/{:.0} N and {limit_n:.0} N hold the body ({weight_n:.0} N weight) in balance",
                least_n[0], least_n[1], least_n[2]
            ),
            Reason::LateralUnheld { disturbance_n } => write!(
                f,
                "the brace cannot hold a {disturbance_n:.0} N push across the body"
            ),
            Reason::LoadPath {
                state,
                leg,
                force_n,
                floor_n,
                limit_n,
            } => write!(
                f,
                "the {leg} leg would carry {force_n:.0} N {state}, outside [{floor_n:.0}, {limit_n:.0}] N"
            ),
            Reason::TipLoad {
                state,
                leg,
                normal_n,
                tangential_n,
                floor_n,
                share_allowed,
            } => tip_load_text(f, *state, *leg, [*normal_n, *tangential_n, *floor_n], *share_allowed),
            Reason::ThrustTooLow {
                capacity_n,
                asked_n,
                limited_by,
            } => {
                write!(
                    f,
                    "the brace holds {capacity_n:.0} N of drill thrust, {asked_n:.0} N asked"
                )?;
                limited_by.map_or(Ok(()), |l| write!(f, " ({l})"))
            }
            // The legs' and the deployer's reach.
            other => reach_text(f, other),
        }
    }
}

/// The text of a reason of reach (legs, joints, the deployer's arm); [`Reason`]'s `Display`
/// writes the others.
fn reach_text(f: &mut std::fmt::Formatter<'_>, reason: &Reason) -> std::fmt::Result {
    match reason {
        Reason::NearEdge {
            leg,
            aside_m,
            length_m,
        } => near_edge_text(f, *leg, *aside_m, *length_m),
        Reason::TooWide { width_m, reach_m } => write!(
            f,
            "tunnel {width_m:.2} m across, the legs reach {reach_m:.2} m"
        ),
        Reason::LegTooLong {
            leg,
            length_m: Some(l),
            max_m,
        } => write!(
            f,
            "best {leg} contact is {l:.2} m away, the leg reaches {max_m:.3} m"
        ),
        Reason::LegTooLong {
            leg,
            length_m: None,
            max_m,
        } => write!(f, "no rock within {max_m:.3} m of the {leg} leg"),
        Reason::LegTooShort { leg, length_m, min_m } => write!(
            f,
            "best {leg} contact is {length_m:.3} m away, the leg is at least {min_m:.3} m"
        ),
        Reason::OutsideCone {
            leg,
            off_normal_deg,
            cone_deg,
        } => write!(
            f,
            "best {leg} contact is {off_normal_deg:.0} deg off its normal, the friction cone is {cone_deg:.0} deg"
        ),
        Reason::SwingBlocked { side, at_deg, to_deg } => write!(
            f,
            "the {side} leg cannot swing open to {to_deg:.0} deg: folded, it meets the rock at {at_deg:.0} deg"
        ),
        Reason::JointOutOfRange {
            side,
            angle_deg,
            min_deg,
            max_deg,
        } => write!(
            f,
            "the {side} joint would need {angle_deg:.0} deg, outside [{min_deg:.0}, {max_deg:.0}] deg"
        ),
        Reason::HoldOutsideSection => {
            f.write_str("the hold region lies outside the section")
        }
        Reason::OutOfReach { x_m, y_m, yaw_deg } => write!(
            f,
            "the deployer cannot hold the body at ({x_m:.2}, {y_m:.2}) m, yaw {yaw_deg:.0} deg"
        ),
        Reason::PayloadTooHeavy { load_kg, payload_kg } => write!(
            f,
            "the deployer's arm carries {payload_kg:.1} kg, the body and gripper are {load_kg:.1} kg"
        ),
        // `Display` writes the others; a reason neither knows still says what it is.
        other => write!(f, "{other:?}"),
    }
}

/// A leg's contact at a rock edge, with the rock's distance if any is in reach.
fn near_edge_text(
    f: &mut std::fmt::Formatter<'_>,
    leg: Leg,
    aside_m: f64,
    length_m: Option<f64>,
) -> std::fmt::Result {
    let there = length_m.map_or("no rock in reach".to_string(), |l| {
        format!("rock {l:.2} m away")
    });
    write!(
        f,
        "best {leg} contact is at a rock edge: {:.0} mm aside, {there}, out of the leg's stroke",
        aside_m * 1000.0
    )
}

/// A tip's load in a load state: under the floor, or sliding (normal, tangential and floor
/// forces, N).
fn tip_load_text(
    f: &mut std::fmt::Formatter<'_>,
    state: crate::settle::SettleState,
    leg: Leg,
    [normal_n, tangential_n, floor_n]: [f64; 3],
    share_allowed: f64,
) -> std::fmt::Result {
    if normal_n < floor_n {
        write!(
            f,
            "the {leg} tip would press the rock with {normal_n:.0} N {state}, under the {floor_n:.0} N floor"
        )
    } else {
        write!(
            f,
            "the {leg} tip would carry {:.2} of its {normal_n:.0} N normal force along the rock {state} (the brace's compliance loads it), friction allows {share_allowed:.2}: it would slip",
            tangential_n / normal_n.max(1e-9)
        )
    }
}

/// No brace: the reason, its words, how many candidates were looked at, and the nearest
/// changes that would brace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Infeasible {
    /// The best candidate's binding constraint.
    pub reason: Reason,
    /// The same in words.
    pub message: String,
    /// Candidate braces evaluated.
    pub candidates: usize,
    /// The nearest changes found that would make the site feasible, nearest first, with words;
    /// `None` when none was looked for or found.
    #[serde(default)]
    pub nearest: Option<crate::change::Nearest>,
}

/// A brace found: the best plan and up to three ranked alternatives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Feasible {
    /// The best plan.
    pub plan: Plan,
    /// Next best, distinct plans, best first.
    pub alternatives: Vec<Plan>,
    /// Candidate braces evaluated.
    pub candidates: usize,
}

/// The planner's answer for a valid request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum PlanOutcome {
    /// A brace exists.
    Feasible(Box<Feasible>),
    /// None does; here is why.
    Infeasible(Infeasible),
}

impl PlanOutcome {
    /// The best plan, if any.
    pub fn plan(&self) -> Option<&Plan> {
        match self {
            PlanOutcome::Feasible(f) => Some(&f.plan),
            PlanOutcome::Infeasible(_) => None,
        }
    }
}
