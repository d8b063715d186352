//! `stinger-fleet`: the pure models of the fleet around the Stinger (`docs/fleet.md`). No I/O
//! beyond reading the files it is given, no clock, no threads: the Zenoh shells of the
//! deployment and support robots (`stinger-agent`'s `deployment-robot` and `support-robot`) and
//! the campaign runner (`stingerctl campaign`, `stingerctl fleet`) drive these models.
//!
//! Module map:
//! - [`mine`]: [`mine::Mine`], the mine file (sections at stations, the rule between them,
//!   friction, gravity, drill sites), the shipped sample mine.
//! - [`layout`]: [`layout::Layout`], the drift's passing bays, depot and dead ends (the mine
//!   file's `[layout]`).
//! - [`gate`]: [`gate::Gate`], the mine's light curtains and interlocked doors, and the zones
//!   each stops when tripped.
//! - [`mine_gen`]: [`mine_gen::generate`], seeded mines of any length.
//! - [`drive`]: [`drive::Drive`], the kinematic model both robots move by (speed, acceleration,
//!   battery).
//! - [`robot`]: what both robots share on the wire: goals, outcomes, replies, numbered events
//!   ([`robot::Journal`]), refusal helpers.
//! - [`deployer`]: [`deployer::Deployer`], the deployment robot (grip, lift, carry, plan, place,
//!   hold and hand over); `deployer::wire` its verbs and status.
//! - [`support`]: [`support::Support`], the support robot (needs queue, stock, resupply);
//!   `support::wire` its verbs and status.
//! - [`traffic`]: the one-lane drift's zones, the reservation table and the move rule, braced
//!   Stingers that block the lane, and a pure simulation of a campaign under them.
//! - [`campaign`]: the campaign file (checked against the mine), the schedule of sites, the
//!   report (table, JSON, verdict) and the timeline.

pub mod campaign;
pub mod deployer;
pub mod drive;
pub mod gate;
pub mod layout;
pub mod mine;
pub mod mine_gen;
pub mod robot;
pub mod support;
pub mod traffic;
