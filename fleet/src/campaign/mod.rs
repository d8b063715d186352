//! Campaigns (`docs/fleet.md`, "The campaign file"): several sites drilled by a fleet.
//!
//! - [`file`]: the campaign file (TOML) and its validation against the mine ([`Campaign`]).
//! - `arms`: the deployers' arms in the file, checked as the planner checks an arm.
//! - `error`: [`CampaignError`], why a file was refused (shared by the two above).
//! - [`of_mine`]: the mine's sites as the campaign sees them.
//! - [`judge`]: the planner's answer for sites a campaign left undone (`skipped` if refused).
//! - [`schedule`]: which Stinger drills which site next ([`Schedule`]).
//! - [`report`]: per-site results, the table, the verdict ([`CampaignReport`]).
//! - [`links`]: each Stinger's outages and events as received ([`LinkTally`]).
//! - [`timeline`]: what each robot did when ([`Activity`]), for the SVG.

mod arms;
mod error;
pub mod file;
pub mod judge;
pub mod links;
pub mod of_mine;
pub mod report;
pub mod schedule;
pub mod timeline;

pub use file::{Assignment, Campaign, CampaignError, CampaignFile, SiteRef};
pub use links::LinkTally;
pub use report::{
    CampaignReport, HoleResult, Outage, SiteOutcome, SiteResult, StingerLink, TrafficFindings,
    ZoneWait, AT_STINGER_M,
};
pub use schedule::{Schedule, SiteState, Take};
pub use timeline::{Activity, ActivityKind, Timeline};
