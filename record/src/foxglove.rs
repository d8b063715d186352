//! Foxglove's well-known schemas (`foxglove.SceneUpdate`, `foxglove.FrameTransform`,
//! `foxglove.Log`) as Rust types, in their JSON form: the fields the scene uses, with the names
//! and layout of Foxglove's schemas, so the app draws them. Their JSON schemas come from these
//! types (`schemars`), as the robots' own do.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The frame everything is placed in: the tunnel, x across, y up, z along its axis.
pub const WORLD_FRAME: &str = "tunnel";

/// A time: seconds and nanoseconds since the Unix epoch.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct Time {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds within the second.
    pub nsec: u32,
}

impl Time {
    /// The time of a log time in nanoseconds since the epoch.
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000) as u32,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A point or vector in 3-D, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct Vector3 {
    /// x: across the tunnel.
    pub x: f64,
    /// y: up.
    pub y: f64,
    /// z: along the tunnel.
    pub z: f64,
}

/// A rotation as a unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// The rotation that turns +x onto the direction of `(dx, dy)` in the section's plane
    /// (about the tunnel's axis, z).
    pub fn x_towards(dx: f64, dy: f64) -> Self {
        let half = dy.atan2(dx) / 2.0;
        Self {
            x: 0.0,
            y: 0.0,
            z: half.sin(),
            w: half.cos(),
        }
    }
}

/// A position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Pose {
    /// Where.
    pub position: Vector3,
    /// Which way.
    pub orientation: Quaternion,
}

impl Pose {
    /// At `position`, not rotated.
    pub fn at(x: f64, y: f64, z: f64) -> Self {
        Self {
            position: Vector3 { x, y, z },
            orientation: Quaternion::IDENTITY,
        }
    }
}

/// A colour, 0 to 1 each.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Opacity.
    pub a: f64,
}

/// A line strip, loop or list (`type` 0, 1, 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LinePrimitive {
    /// 0 line strip, 1 line loop, 2 line list.
    #[serde(rename = "type")]
    pub kind: u8,
    /// Origin of the points.
    pub pose: Pose,
    /// Thickness, metres.
    pub thickness: f64,
    /// Thickness in pixels instead.
    pub scale_invariant: bool,
    /// The points.
    pub points: Vec<Vector3>,
    /// The colour.
    pub color: Color,
    /// Per-point colours (none: `color`).
    pub colors: Vec<Color>,
    /// Indices into `points` (none: in order).
    pub indices: Vec<u32>,
}

/// An arrow along its pose's +x.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ArrowPrimitive {
    /// Tail and direction.
    pub pose: Pose,
    /// Shaft length, metres.
    pub shaft_length: f64,
    /// Shaft diameter.
    pub shaft_diameter: f64,
    /// Head length.
    pub head_length: f64,
    /// Head diameter.
    pub head_diameter: f64,
    /// The colour.
    pub color: Color,
}

/// A box or sphere (`CubePrimitive`, `SpherePrimitive`: the same fields).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SolidPrimitive {
    /// Centre.
    pub pose: Pose,
    /// Size along each axis, metres.
    pub size: Vector3,
    /// The colour.
    pub color: Color,
}

/// A text label.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TextPrimitive {
    /// Where.
    pub pose: Pose,
    /// Always face the camera.
    pub billboard: bool,
    /// Size.
    pub font_size: f64,
    /// Size in pixels.
    pub scale_invariant: bool,
    /// The colour.
    pub color: Color,
    /// The text.
    pub text: String,
}

/// A key and value of an entity's metadata.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// One thing in the scene, replaced whole by the next entity of the same id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SceneEntity {
    /// When.
    pub timestamp: Time,
    /// The frame its primitives are in.
    pub frame_id: String,
    /// Its id (the robot's part).
    pub id: String,
    /// How long it lasts (zero: until replaced).
    pub lifetime: Time,
    /// Move with its frame.
    pub frame_locked: bool,
    /// Facts about it.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Boxes.
    pub cubes: Vec<SolidPrimitive>,
    /// Spheres.
    pub spheres: Vec<SolidPrimitive>,
    /// Cylinders (none drawn).
    pub cylinders: Vec<serde_json::Value>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangles (none drawn).
    pub triangles: Vec<serde_json::Value>,
    /// Labels.
    pub texts: Vec<TextPrimitive>,
    /// Models (none drawn).
    pub models: Vec<serde_json::Value>,
}

impl SceneEntity {
    /// An empty entity `id` in frame `frame_id` at `timestamp`.
    pub fn new(id: &str, frame_id: &str, timestamp: Time) -> Self {
        Self {
            timestamp,
            frame_id: frame_id.to_string(),
            id: id.to_string(),
            lifetime: Time::default(),
            frame_locked: true,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }
}

/// `foxglove.SceneUpdate`: entities to add or replace (deletions are never sent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SceneUpdate {
    /// Entities removed (none).
    pub deletions: Vec<serde_json::Value>,
    /// Entities added or replaced.
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.FrameTransform`: where a child frame is in its parent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct FrameTransform {
    /// When.
    pub timestamp: Time,
    /// The parent frame.
    pub parent_frame_id: String,
    /// The child frame.
    pub child_frame_id: String,
    /// The child's origin in the parent.
    pub translation: Vector3,
    /// The child's rotation in the parent.
    pub rotation: Quaternion,
}

/// `foxglove.Log`: a line of the robot's log (its events, in words).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Log {
    /// When.
    pub timestamp: Time,
    /// 1 debug, 2 info, 3 warning, 4 error, 5 fatal.
    pub level: u8,
    /// The text.
    pub message: String,
    /// Who (the robot's key).
    pub name: String,
    /// Source file (empty).
    pub file: String,
    /// Source line (0).
    pub line: u32,
}
