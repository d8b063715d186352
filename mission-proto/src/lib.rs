//! `stinger-proto`: the shared language of the Stinger fleet. Pure: no I/O, no async, no clocks.
//!
//! Module map:
//! - [`leg`]: names of the legs and side joints (`Leg`, `Side`), the indices every array uses.
//! - [`spec`]: [`RobotSpec`], the robot's description and limits (paper defaults, TOML, validation).
//! - [`kinematics`]: forward and inverse kinematics in the tunnel cross-section (the frame contract).
//! - [`workspace`]: the set of body positions reachable for three anchor points (paper Fig. 2).
//! - [`sweep`]: workspace area against tunnel size for a fixed deployment layout.
//! - [`serial`]: the agent-firmware serial protocol v1 (framing, messages, scaling).
//! - [`frame`]: the backend interface types: [`SensorFrame`] in, [`Setpoints`] out.
//! - [`keys`]: Zenoh key expressions of a robot, id and namespace validation.
//! - [`fleet`]: keys of the deployment and support robots and of the simulated world, and the
//!   holding and resupply messages between robots (`docs/fleet.md`).
//! - [`limits`]: bounds on input files and messages (file sizes, polygon points, site counts).
//! - [`range`]: the one rule for a number a field allows (finite, within `[lo, hi]`).
//! - [`reject`]: refusals on the wire (`RejectCode`, `Rejected`), a leaf every message module uses.
//! - [`wire`]: wire contract v1 messages (commands, replies, status, events).
//! - [`codec`]: MessagePack/JSON encoding and its negotiation.
//! - [`zone`]: zone stops: the order, a robot's answer and the fences it keeps.
//! - [`mission`]: phases, commands, events, fault reasons and rejections (controller and wire).
//!
//! # Frame and angle convention (the contract for every crate)
//!
//! Everything lives in the plane of the tunnel cross-section, in SI units. The world frame has its
//! origin at the central leg's anchor point (the paper's global frame), `x` across the tunnel and
//! `y` up. The body's pose is `(x, y, yaw)`; the body's **up** axis is `(-sin yaw, cos yaw)`.
//!
//! - The **central leg** is rigid to the body and points straight down the up axis: its tip is at
//!   `hip_central - length * up`. So the up axis points from the central anchor to the body.
//! - A **side leg**'s angle `theta` is measured from the body's outward horizontal on its own
//!   side, positive towards up: `-90 deg` is folded alongside the central leg (stowed), `0` is
//!   horizontal, `+90 deg` points straight up, antiparallel to the central leg.
//! - The **left** leg lives on the left of the up axis (direction `(-cos theta, sin theta)` in the
//!   body frame), the **right** leg on the right (`(cos theta, sin theta)`).
//! - Arrays over legs are indexed by [`Leg`] (`central, left, right`); arrays over side joints by
//!   [`Side`] (`left, right`).

pub mod codec;
pub mod compliance;
pub mod fleet;
pub mod frame;
pub mod keys;
pub mod kinematics;
pub mod leg;
pub mod limits;
pub mod mission;
pub mod range;
pub mod reject;
pub mod serial;
pub mod spec;
pub mod sweep;
pub mod wire;
pub mod workspace;
pub mod zone;

pub use frame::{
    Consumables, DrillReading, FirmwareFlags, HolderReport, ImuReading, SensorFrame, Setpoints,
};
pub use kinematics::{BodyPose, ForwardResult, InverseResult, LimitViolation};
pub use leg::{Leg, Side};
pub use spec::{RobotSpec, SpecError};
pub use workspace::{Workspace, WorkspaceError, WorkspaceKind};

/// A point or vector in the tunnel cross-section, metres.
pub type Vec2 = nalgebra::Vector2<f64>;
