//! `stinger-record`: recording, replay and a live view of a Stinger fleet, in the formats of
//! the Foxglove ecosystem: MCAP files (JSON messages, JSON schemas generated from the Rust
//! types) and Foxglove's WebSocket protocol. The contract is `docs/recording.md`.
//!
//! Module map:
//! - [`topics`]: what a key carries ([`MessageKind`]) and its schema.
//! - [`file`]: [`McapFile`], the MCAP file written (channels, schemas, counts).
//! - [`listen`](mod@listen): every sample under a namespace, raw (events through the advanced
//!   subscriber).
//! - [`digest`]: [`Digest`], pure: a decoded sample to its channel's message and the scene's.
//! - [`writer`]: [`RecordingWriter`], decoded messages into a file (the digest and the file
//!   together, no Zenoh): the recorder's thread and a headless mission write through it.
//! - [`recorder`]: [`Recorder`], the Zenoh shell that records a namespace.
//! - [`bridge`]: [`Bridge`], a live fleet served to the Foxglove app over its WebSocket protocol.
//! - [`replay`](mod@replay): [`replay()`], a recording published back onto Zenoh with its timing.
//! - [`foxglove`]: Foxglove's well-known schemas (`SceneUpdate`, `FrameTransform`, `Log`).
//! - [`scene`]: [`SceneBuilder`], pure: a robot's status and events to its scene.
//! - [`section`]: [`SectionOutline`], a Stinger's tunnel section and its place in it, drawn.
//! - [`transcode`]: payloads between MessagePack and JSON without a value tree.
//! - [`error`]: [`RecordError`], what every call can fail with.

pub mod bridge;
pub mod digest;
pub mod error;
pub mod file;
pub mod foxglove;
pub mod listen;
pub mod recorder;
pub mod replay;
pub mod scene;
pub mod section;
pub mod topics;
pub mod transcode;
pub mod writer;

pub use bridge::{Bridge, BridgeOptions};
pub use digest::Digest;
pub use error::RecordError;
pub use file::{McapFile, RecordSummary};
pub use recorder::{RecordOptions, Recorder};
pub use replay::{replay, ReplayOptions, ReplayReport};
pub use scene::SceneBuilder;
pub use section::SectionOutline;
pub use topics::MessageKind;
pub use writer::RecordingWriter;
