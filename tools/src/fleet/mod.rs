//! The fleet subcommands of `stingerctl`: talk to running agents over Zenoh.
//!
//! - [`net`]: the network flags every fleet subcommand shares, and exit codes.
//! - [`look`]: `status`, `watch`, `list`.
//! - [`bench`]: `stingerctl bench`, the agent's latency, throughput, jitter, CPU and memory.
//! - [`command`]: one subcommand per command verb, with `--wait` and `--json`.
//! - [`progress`]: the progress line of a goal being followed.
//! - [`mission`]: `stingerctl mission`, the full mission against an agent on the simulator.

pub mod bench;
pub mod command;
pub mod look;
pub mod mission;
pub mod net;
pub mod progress;
