//! The fleet subcommands of `stingerctl`: talk to running agents over Zenoh.
//!
//! - [`net`]: the network flags every fleet subcommand shares, and exit codes.
//! - [`look`]: `status`, `watch`, `list`.
//! - [`health`]: `health`, a robot's or the router's health check (containers).
//! - [`bench`]: `stingerctl bench`, the agent's latency, throughput, jitter, CPU and memory.
//! - [`bench_router`]: `stingerctl bench-router`, every Stinger's status round trip through a
//!   router (the compose fleet at scale).
//! - [`bench_secure`]: `stingerctl bench --secure`, what secure mode costs on the status
//!   round trip.
//! - [`command`]: one subcommand per command verb, with `--wait` and `--json`.
//! - [`peer_cmd`]: `stingerctl deployer VERB` and `stingerctl support VERB`, the deployment
//!   and support robots' commands.
//! - [`gate_cmd`]: `stingerctl gate list|serve|trip`, the mine's gates as simulated devices.
//! - [`zone_cmd`]: `stingerctl zone stop|clear|list`, zone stops over every robot at once.
//! - [`progress`]: the progress line of a goal being followed.
//! - [`mission`]: `stingerctl mission`, the full mission against an agent on the simulator.
//! - [`firmware_rig`]: `mission --backend firmware`: the firmware in simavr on a pseudo-terminal.

pub mod bench;
pub mod bench_router;
pub mod bench_secure;
pub mod command;
pub mod firmware_rig;
pub mod gate_cmd;
pub mod health;
pub mod look;
pub mod mission;
pub mod net;
pub mod peer_cmd;
pub mod progress;
pub mod zone_cmd;
