//! `stinger-plan`: the bracing planner. Pure and deterministic: for a robot, a tunnel
//! cross-section, gravity, friction, the region where the deployment robot can hold the body and
//! the drill's target, it chooses the body pose and the two side angles of a brace with margins,
//! or says, with numbers, why none exists. No I/O, no clock, no threads.
//!
//! Module map:
//! - [`request`]: [`PlanRequest`], [`HoldRegion`], [`DrillTarget`], [`Margins`] (documented
//!   defaults) and [`PlanError`].
//! - [`section`]: [`Section`], the validated polygon, ray casts with contact normals.
//! - [`statics`]: the brace's statics as small linear programs (`clarabel`): thrust capacity,
//!   preload, lateral hold.
//! - [`evaluate`]: one candidate brace against every constraint.
//! - [`search`]: the grid, the screening, the refinement, the alternatives ([`SearchGrid`]).
//! - [`outcome`]: [`PlanOutcome`], [`Plan`] with its margins, [`Reason`].
//! - [`sections`]: seeded families of irregular sections for tests and benchmarks.
//!
//! Frame: the section's own (x across, y up, metres); the body pose, contacts and the drill's
//! line are in it, with the kinematics convention of `stinger_proto` (up axis
//! `(-sin yaw, cos yaw)`, side angles from the outward horizontal, positive up).

pub mod evaluate;
pub mod outcome;
pub mod request;
pub mod search;
pub mod section;
pub mod sections;
pub mod statics;

pub use outcome::{
    Contact, DrillLine, Feasible, Infeasible, Plan, PlanMargins, PlanOutcome, Reason,
};
pub use request::{DrillTarget, HoldRegion, Margins, PlanError, PlanRequest};
pub use search::{plan_with, SearchGrid};
pub use section::Section;
pub use statics::ThrustLimit;

/// Plans one section with the default search grid and, where that finds no brace, again with
/// the finer one ([`SearchGrid::fine`]); a refusal is the finer search's.
pub fn plan(req: &PlanRequest) -> Result<PlanOutcome, PlanError> {
    match plan_with(req, &SearchGrid::default())? {
        PlanOutcome::Infeasible(_) => plan_with(req, &SearchGrid::fine()),
        feasible => Ok(feasible),
    }
}
