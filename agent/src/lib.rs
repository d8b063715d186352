//! `stinger-agent`: the mission agent.
//!
//! The control core (controller, `Backend`, runner, simulator backend) is `stinger-control`;
//! this crate is its shells.
//!
//! Module map:
//! - [`serial_backend`]: the Arduino over USB serial (protocol v1), with reconnects.
//! - [`config`]: [`config::AgentConfig`], the agent's flags and TOML file.
//! - [`service`]: the Zenoh shell: control loop thread, publishers, queryables.
//! - [`cli`]: the `stinger-agent` command line (flags, backend choice, signals).
//! - [`container`]: a robot's id from its compose container's replica number.
//! - [`fleet_robot`]: the shells of `deployment-robot` and `support-robot` (`docs/fleet.md`),
//!   over `stinger-fleet`'s models and this crate's service machinery.

pub mod cli;
pub mod config;
pub mod container;
pub mod fleet_robot;
pub mod serial_backend;
pub mod service;

pub use stinger_control::{Backend, BackendError, Controller, ControllerConfig, Input, LinkHealth};
