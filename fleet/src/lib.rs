//! `stinger-fleet`: the pure models of the fleet around the Stinger (`docs/fleet.md`). No I/O
//! beyond reading the files it is given, no clock, no threads: the Zenoh shells of the
//! deployment and support robots (`stinger-agent`'s `deployment-robot` and `support-robot`) and
//! the campaign runner (`stingerctl campaign`, `stingerctl fleet`) drive these models.
//!
//! Module map:
//! - [`campaign`]: the campaign file, the schedule of sites, the report and the timeline.
//! - (to come: `mine`, `deployer`, `support`.)

pub mod campaign;
