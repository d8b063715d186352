//! Leg and side-joint names, and the array indices they stand for.

use serde::{Deserialize, Serialize};

/// One of the three prismatic legs ("stingers").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Leg {
    /// The leg rigid to the body, on the drill's axis.
    Central = 0,
    /// The side leg on the left of the up axis.
    Left = 1,
    /// The side leg on the right of the up axis.
    Right = 2,
}

impl Leg {
    /// All legs in array order.
    pub const ALL: [Leg; 3] = [Leg::Central, Leg::Left, Leg::Right];

    /// Index into `[_; 3]` leg arrays.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The lowercase name used in messages and files.
    pub const fn name(self) -> &'static str {
        match self {
            Leg::Central => "central",
            Leg::Left => "left",
            Leg::Right => "right",
        }
    }

    /// The side joint this leg rotates on, if it has one.
    pub const fn side(self) -> Option<Side> {
        match self {
            Leg::Central => None,
            Leg::Left => Some(Side::Left),
            Leg::Right => Some(Side::Right),
        }
    }
}

impl std::fmt::Display for Leg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One of the two side legs' revolute joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The left side joint.
    Left = 0,
    /// The right side joint.
    Right = 1,
}

impl Side {
    /// Both sides in array order.
    pub const ALL: [Side; 2] = [Side::Left, Side::Right];

    /// Index into `[_; 2]` side arrays.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The leg mounted on this joint.
    pub const fn leg(self) -> Leg {
        match self {
            Side::Left => Leg::Left,
            Side::Right => Leg::Right,
        }
    }

    /// +1 for right, -1 for left: the sign of the outward horizontal in the body frame.
    pub const fn outward_sign(self) -> f64 {
        match self {
            Side::Left => -1.0,
            Side::Right => 1.0,
        }
    }

    /// The lowercase name used in messages and files.
    pub const fn name(self) -> &'static str {
        self.leg().name()
    }
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
