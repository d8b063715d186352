//! `stinger-plan`: the bracing planner. Pure and deterministic: for a robot, a tunnel
//! cross-section, gravity, friction, the region where the deployment robot can hold the body and
//! the drill's target, it chooses the body pose and the two side angles of a brace with margins,
//! or says, with numbers, why none exists. No I/O, no clock, no threads.
//!
//! Module map:
//! - [`request`]: [`PlanRequest`], [`DrillTarget`], the defaults; re-exports [`HoldRegion`],
//!   [`Margins`] and [`PlanError`].
//! - `margins`: [`HoldRegion`] and [`Margins`] (documented defaults), a leaf module.
//! - `error`: [`PlanError`] and the range check, a leaf module.
//! - [`section`]: [`Section`], the validated polygon, ray casts with contact normals.
//! - [`statics`]: the brace's statics as small linear programs (`clarabel`): thrust capacity,
//!   preload, lateral hold.
//! - `candidate`: a candidate brace, a failed constraint, the request's limits, a leg's ray.
//! - [`evaluate`]: one candidate brace against every constraint.
//! - [`hole`]: one more hole from a planned brace (a pattern of holes per site).
//! - `contact`: one leg's contact on its own (stroke, cone, the rock aside of it, the swing).
//! - [`reach`]: [`DeployerArm`], the deployment robot's arm, and the region it can hold.
//! - `screen`: the search's screens (up-axis line windows, side sweeps, interval statics).
//! - [`search`]: the levels, the compliant screen and the full checks, the alternatives
//!   ([`SearchGrid`]).
//! - `search::refine`: the pattern search from the best plan (or a refusal's closest candidate).
//! - `closest`: the coarse grid a refusal is phrased from.
//! - [`nearest`]: the nearest change that would make a refused site feasible.
//! - `change`: [`Change`] and [`Nearest`], the nearest change as data, a leaf module.
//! - [`outcome`]: [`PlanOutcome`], [`Plan`] with its margins, [`Reason`].
//! - [`sections`]: seeded families of irregular sections for tests and benchmarks.
//!
//! Frame: the section's own (x across, y up, metres); the body pose, contacts and the drill's
//! line are in it, with the kinematics convention of `stinger_proto` (up axis
//! `(-sin yaw, cos yaw)`, side angles from the outward horizontal, positive up).

mod candidate;
mod capacity;
mod change;
mod closest;
mod contact;
mod error;
pub mod evaluate;
pub mod hole;
mod margins;
pub mod nearest;
pub mod outcome;
pub mod reach;
pub mod request;
mod screen;
pub mod search;
pub mod section;
pub mod sections;
pub mod settle;
pub mod statics;

pub use hole::{check_hole, HoleRefused};
pub use nearest::{Change, Nearest};
pub use outcome::{
    Contact, DrillLine, Feasible, Infeasible, Plan, PlanMargins, PlanOutcome, Reason,
};
pub use reach::{ArmRegion, DeployerArm};
pub use request::{DrillTarget, HoldRegion, Margins, Neighbour, PlanError, PlanRequest};
pub use search::{plan_with, SearchGrid};
pub use section::Section;
pub use statics::ThrustLimit;

/// Plans one section with the default search grid; a refusal carries the nearest changes that
/// would brace ([`nearest::nearest`]).
pub fn plan(req: &PlanRequest) -> Result<PlanOutcome, PlanError> {
    match plan_with(req, &SearchGrid::default())? {
        PlanOutcome::Infeasible(mut i) => {
            i.nearest = nearest::nearest(req, &i.reason, &SearchGrid::for_nearest());
            Ok(PlanOutcome::Infeasible(i))
        }
        feasible => Ok(feasible),
    }
}
