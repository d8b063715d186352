//! `stinger-robots`: the deployment and support robots (`docs/fleet.md`), each its own program
//! and participant, over the pure models of `stinger-fleet` and the node runtime of
//! `stinger-node`.
//!
//! Module map:
//! - [`deployer`]: the deployment robot's actions (the simulated world's grip and placement,
//!   `cmd/holder/{id}` to the Stinger, following its hand-over events).
//! - `again`: an act asked again while nobody answers, and its result for the model.
//! - [`holder_line`]: its holder reports to each Stinger, in order, repeated while it grips.
//! - [`support`]: the support robot's actions (watching every Stinger's status, `cmd/resupply`,
//!   the world's refill).
//! - [`cli`]: both command lines.

mod again;
pub mod cli;
pub mod deployer;
pub mod holder_line;
pub mod support;
