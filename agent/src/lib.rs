//! `stinger-agent`: the mission agent.
//!
//! Module map:
//! - [`controller`]: the bracing and drilling policy as a pure, deterministic state machine.
//! - [`backend`]: the [`backend::Backend`] trait every robot link implements.
//! - [`sim_backend`]: the simulator behind the `Backend` trait.
//! - [`serial_backend`]: the Arduino over USB serial (protocol v1), with reconnects.
//! - [`runner`]: the headless lockstep mission runner (no Tokio, no Zenoh, no clock).
//! - [`config`]: [`config::AgentConfig`], the agent's flags and TOML file.
//! - [`service`]: the Zenoh shell: control loop thread, publishers, queryables.
//! - [`cli`]: the `stinger-agent` command line (flags, backend choice, signals).

pub mod backend;
pub mod cli;
pub mod config;
pub mod controller;
pub mod runner;
pub mod serial_backend;
pub mod service;
pub mod sim_backend;

pub use backend::{Backend, BackendError, LinkHealth};
pub use controller::{Controller, ControllerConfig, Input};
