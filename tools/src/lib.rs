//! `stinger-tools`: `stingerctl`'s commands, each a thin module over the libraries (the
//! campaign is `stinger-campaign`, secure mode `stinger-secure`, the firmware emulator
//! `stinger-serial`).
//!
//! Module map:
//! - [`campaign`]: `stingerctl campaign`, `stingerctl fleet`, `stingerctl bench-fleet` (issue 11).
//! - [`workspace_cmd`]: `stingerctl workspace` (summary, JSON, SVG, paper figure, sweep).
//! - [`svg`]: the small SVG writer the figures share.
//! - [`fleet`]: the fleet subcommands (`status`, `watch`, `list`, one per command verb,
//!   `mission`) over Zenoh.
//! - [`mission_plan`]: the plan's part of `sim-mission` (JSON, text, a refused mission).
//! - [`sim_mission`]: `stingerctl sim-mission` (headless mission on the simulator).
//! - [`record_bench`]: `stingerctl bench-record` (the recorder's cost, bytes per robot-hour,
//!   replay at 10x).
//! - [`record_cmd`]: `stingerctl record`, `replay`, `foxglove` (MCAP, the live bridge;
//!   docs/recording.md).
//! - [`seconds`]: the checked seconds of every waiting flag (`--timeout-s`, `--zone-wait-s`, ...).
//! - [`plan_cmd`]: `stingerctl plan` (the bracing planner on a scenario's section, text, JSON, SVG).

pub mod campaign;
pub mod fleet;
pub mod mission_plan;
pub mod plan_cmd;
pub mod record_bench;
pub mod record_cmd;
pub mod seconds;
pub mod sim_mission;
pub mod svg;
pub mod workspace_cmd;
