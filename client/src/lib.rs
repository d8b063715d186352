//! `stinger-client`: a typed async client of Stinger mission agents over Zenoh. It needs
//! neither the agent nor the simulator: only the wire contract of `stinger-proto`.
//!
//! Module map:
//! - [`options`]: how to join the network ([`ZenohOptions`]: mode, endpoints, config file).
//! - `flags` (feature `clap`): `ZenohFlags`, the same Zenoh flags for every binary.
//! - [`fleet`]: [`Fleet`], a session on a namespace: discover robots, get a [`Robot`].
//! - [`robot`]: the [`Robot`] handle: status, config, workspace, each command, waiting for a goal.
//! - [`stream`]: typed subscriptions to events, status and telemetry.
//! - [`role`]: [`RoleRobot`], a deployment or support robot (`docs/fleet.md`).
//! - [`sim_world`]: [`SimWorld`], a simulated Stinger's world (placing, gripping, refilling:
//!   simulation only, `docs/fleet.md`).
//! - [`trust`]: [`Trust`], which Zenoh session speaks for a robot (replies and samples from
//!   any other are dropped, with a warning).
//! - [`exposure`]: what a Zenoh configuration exposes (listening beyond loopback without
//!   authentication), for the warnings every binary logs.
//! - [`limits`]: the largest message Zenoh reassembles for a robot's or router's session.
//! - [`zone`]: [`Fleet::zone`], a zone stop or clear sent to every robot, the answers weighed
//!   by who gave them.
//! - `answer`: a reply's payload and encoding, decoded once the caller knows what it expects.
//! - [`error`]: [`ClientError`], what every call can fail with.
//!
//! ```no_run
//! # async fn mission() -> Result<(), stinger_client::ClientError> {
//! use std::time::Duration;
//! let fleet = stinger_client::Fleet::connect(&Default::default(), "fleet").await?;
//! let robot = fleet.wait_for_robot("s1", Duration::from_secs(5)).await?;
//! let goal = robot.brace(Default::default()).await?;
//! let result = robot.wait_goal(goal, Duration::from_secs(120)).await?;
//! println!("brace ended {:?} in phase {}", result.state, robot.status().await?.phase);
//! # Ok(()) }
//! ```

mod answer;
pub mod error;
pub mod exposure;
#[cfg(feature = "clap")]
pub mod flags;
pub mod fleet;
pub mod limits;
pub mod options;
pub mod robot;
pub mod role;
pub mod sim_world;
pub mod stream;
pub mod trust;
pub mod zone;

pub use error::ClientError;
#[cfg(feature = "clap")]
pub use flags::ZenohFlags;
pub use fleet::Fleet;
pub use options::{Mode, ZenohOptions};
pub use robot::Robot;
pub use role::RoleRobot;
pub use sim_world::SimWorld;
pub use stinger_proto as proto;
pub use stream::{EventStream, StatusStream, TelemetryStream};
pub use trust::Trust;
