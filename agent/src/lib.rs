//! `stinger-agent`: the mission agent.
//!
//! Module map:
//! - [`controller`]: the bracing and drilling policy as a pure, deterministic state machine.
//! - [`backend`]: the [`backend::Backend`] trait every robot link implements.
//! - [`sim_backend`]: the simulator behind the `Backend` trait.
//! - [`runner`]: the headless lockstep mission runner (no Tokio, no Zenoh, no clock).

pub mod backend;
pub mod controller;
pub mod runner;
pub mod sim_backend;

pub use backend::{Backend, BackendError, LinkHealth};
pub use controller::{Controller, ControllerConfig, Input};
