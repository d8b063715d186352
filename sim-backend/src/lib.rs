//! `stinger-sim`: the internal dynamics simulator of the Stinger robot in a mine tunnel's
//! cross-section. Deterministic for a seed; no network, no threads, no clock: time advances only
//! through [`Simulator::step`].
//!
//! Module map:
//! - [`sim`]: [`Simulator`], the stepping core: a [`SimModel`] (robot, section, rock, contact
//!   law: fixed during a run) and a [`SimState`] (pose, velocities, forces, the hole, supplies,
//!   grip: what a step changes), apart as MuJoCo's `mjModel`/`mjData`;
//!   [`Simulator::place`] swaps the model and keeps the state.
//! - `contact`: penalty contact with Coulomb stick-slip friction for a leg tip.
//! - `actuator`: prismatic legs and drill feed, worm-geared self-locking rotary joints.
//! - `sensors`: ground truth to sensor frame (noise, bias, quantisation, sensor faults).
//! - [`truth`]: [`GroundTruth`], the true state for tests and plots.
//! - [`tunnel`]: [`Tunnel`], the wall polygon and its geometric queries (parry2d).
//! - [`shapes`]: built-in tunnel shapes and the cross-section JSON format (Koutzi data shipped).
//! - [`scenario`]: [`Scenario`] and its TOML format.
//! - [`placement`]: [`PlacementMode`] (fixed or planned) and [`ReachRegion`].
//! - [`tunnel_source`]: [`TunnelSource`], how a scenario names its tunnel.
//! - [`builtin`]: the built-in scenarios (`paper`, shapes, Koutzi sections) and
//!   [`random_scenario`].
//! - [`fault`]: [`FaultKind`], [`ScheduledFault`].
//! - [`load`]: reading scenarios: [`load_scenario`], and [`resolve_scenario`] (file, else
//!   built-in name) for every program's `--scenario`.
//! - [`input`]: the only file I/O: [`input::read_bounded`], a regular file under a stated size.
//! - [`error`]: [`ScenarioError`], [`SimError`].

mod actuator;
pub mod builtin;
mod contact;
pub mod error;
pub mod fault;
pub mod input;
pub mod load;
pub mod placement;
pub mod scenario;
mod sensors;
pub mod shapes;
pub mod sim;
pub mod truth;
pub mod tunnel;
pub mod tunnel_source;

pub use builtin::random_scenario;
pub use contact::ContactResult;
pub use error::{ScenarioError, SimError};
pub use fault::{FaultEvent, FaultKind, ForceSensor, ScheduledFault};
pub use load::{load_scenario, resolve_scenario, DEFAULT_SCENARIO};
pub use placement::{PlacementMode, ReachRegion};
pub use scenario::{
    HolderSpec, InitialJoints, PowerSpec, RockSpec, Scenario, SensorSpec, TunnelSource,
};
pub use sim::{SimModel, SimState, Simulator};
pub use truth::{ContactTruth, GroundTruth};
pub use tunnel::{Tunnel, WallProbe};
