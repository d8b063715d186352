//! `stinger-node`: the runtime every robot's program shares (the Stinger's agent, the deployment
//! and support robots): one way to open a session, declare publishers and queryables, answer
//! commands, start with the liveliness token last and end in order.
//!
//! Module map:
//! - [`program`]: the session (loopback by default, exposure warnings), signals, `main`'s
//!   runtime and exit codes.
//! - [`lifecycle`]: [`Declared`], the liveliness-last start and the orderly end.
//! - [`publish`]: the status, telemetry and events publishers (zenoh-ext's cache is the one
//!   history of events).
//! - [`query`]: reply formats, replies and refusals, the `status` and `events` queryables, the
//!   command answer.
//! - [`requests`]: [`requests::Requests`], the requests a robot took by their `request_id`
//!   (the same id again is the same request).
//! - [`shed`]: [`shed::Shedder`], the queries a robot answers per second before it sheds them
//!   (`busy`, counted).
//! - [`shell`]: [`shell::RoleRobot`], a fleet robot's node over a pure model stepped on a task.
//! - [`gate`]: [`gate::serve_gate`], a simulated gate's device: tripped, it stops its zones.
//! - [`lease`]: [`lease::LeaseKeeper`], a fleet robot's zone leases as liveliness tokens.
//! - [`zone`]: the zone queryable (`{ns}/zone/*/*`): zone stops and clears for every robot.
//! - [`container`]: a robot's id from its compose container's replica number.
//! - [`stats`]: [`stats::percentile`], the one rule for timing percentiles.

pub mod container;
pub mod gate;
pub mod lease;
pub mod lifecycle;
pub mod program;
pub mod publish;
pub mod query;
pub mod requests;
pub mod shed;
pub mod shell;
pub mod stats;
pub mod zone;

pub use lifecycle::Declared;

/// Why a node could not start or stop cleanly.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// Zenoh refused the configuration, a declaration or the session.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The configuration is invalid.
    #[error("configuration: {0}")]
    Config(String),
    /// The robot's loop could not be started or ended badly.
    #[error("control loop: {0}")]
    Loop(String),
}

impl ServiceError {
    /// A Zenoh error, in words.
    pub fn zenoh(e: impl std::fmt::Display) -> Self {
        ServiceError::Zenoh(e.to_string())
    }
}
