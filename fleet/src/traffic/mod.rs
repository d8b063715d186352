//! Traffic in a one-lane drift (`docs/fleet.md`, "Traffic"): zones between refuges, the
//! reservation table, the rule a robot follows to move, braced Stingers that block the lane,
//! and a pure simulation of a campaign under those rules. No clock: time comes in as
//! arguments (seconds of the campaign's clock).
//!
//! - [`zones`]: [`zones::Drift`], the drift cut into zones between its refuges (the layout's
//!   bays, the depot, open ends).
//! - [`table`]: [`table::Reservations`], who holds which zone and which refuge place;
//!   [`table::Claim`], granted whole or not at all; [`table::WaitReason`].
//! - [`lanes`]: [`lanes::Lanes`], the zones a live robot holds to drive (the leases its
//!   shell holds on the network) and the claims it asks.
//! - [`rules`]: [`rules::plan_move`], the move rule (hold the way and a way back to a refuge
//!   before moving; never cross a [`rules::Block`]), [`rules::Queue`] (oldest request first).
//! - [`trip`]: [`trip::Trip`], a drive's timing in closed form (the profile of
//!   [`crate::drive::Drive`]).
//! - [`sim`]: [`sim::simulate`], a campaign's deployers, support robots and Stingers under the
//!   rules, as discrete events: tracks, reservations, waits with their reasons.
//! - [`check`]: the rules checked from a simulation's output alone (no two robots in a lane,
//!   nobody passing a braced Stinger).

pub mod check;
pub mod lanes;
pub mod rules;
pub mod sim;
pub mod table;
pub mod trip;
pub mod zones;
