//! `stinger-control`: the Stinger's control core. Pure: no Zenoh, no Tokio, no serial port, no
//! clock; every driver (the headless runner, the live agent, the firmware emulator) steps it.
//!
//! Module map:
//! - [`controller`]: the bracing and drilling policy as a pure, deterministic state machine.
//! - [`backend`]: the [`backend::Backend`] trait every robot link implements.
//! - [`sim_backend`]: the simulator behind the `Backend` trait.
//! - [`sim_world`]: [`sim_world::SimWorld`], the simulated world the fleet's simulated robots
//!   act on (place, grip, refill).
//! - [`remote_holder`]: [`remote_holder::RemoteHolder`], a backend whose holder reports over
//!   the fleet interface.
//! - [`holder_bind`]: [`holder_bind::HolderBinding`], the robot's one holder (bound on its
//!   first grip, refused to any other id, stale when it falls silent).
//! - [`stepper`]: the one read-step-write cycle every driver uses, the time rule and pacing.
//! - [`placement`]: the body's placement resolved in one place (fixed, or by the planner).
//! - [`runner`]: the headless lockstep mission runner.
//! - [`derive`]: what is derived from measured frames (drilled depth), in one place.
//! - [`report`]: the controller's view as wire messages (status reports, event messages and
//!   their texts): the one translation the live agent and a headless recording share.

pub mod backend;
pub mod controller;
pub mod derive;
pub mod holder_bind;
pub mod placement;
pub mod remote_holder;
pub mod report;
pub mod runner;
pub mod sim_backend;
pub mod sim_world;
pub mod stepper;

pub use backend::{Backend, BackendError, LinkHealth, SensorTraits};
pub use controller::{Controller, ControllerConfig, Input};
pub use stepper::{Pacing, Step, Stepper};
