//! What a refusal's nearest change is, as data: the change to the request that would brace and
//! the list of them in words (`nearest` searches for them). A leaf module, so the outcome can
//! carry one without depending on the search.

use serde::{Deserialize, Serialize};
use stinger_proto::BodyPose;

/// One change to the request that would brace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Change {
    /// Hold the body at this pose, `beyond_m` outside the deployer's region.
    Hold {
        /// The braced pose.
        pose: BodyPose,
        /// How far outside the region (its box, the arm's reach, its yaws: a yaw counted as
        /// the distance it moves a tip at the legs' longest length) it lies.
        beyond_m: f64,
    },
    /// An arm reaching this far from shoulder to body point (the same pose as `Hold`).
    ArmReach {
        /// The reach needed.
        reach_m: f64,
    },
    /// A hole no deeper than this.
    ShorterHole {
        /// The deepest hole that braces, less a millimetre.
        depth_m: f64,
    },
    /// A station this far along the tunnel.
    Station {
        /// Offset along the tunnel.
        offset_m: f64,
    },
}

impl std::fmt::Display for Change {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Change::Hold { pose, beyond_m } => write!(
                f,
                "hold the body at ({:.2}, {:.2}) m, yaw {:.0} deg, {beyond_m:.2} m beyond the deployer's region",
                pose.x_m,
                pose.y_m,
                pose.yaw_rad.to_degrees()
            ),
            Change::ArmReach { reach_m } => write!(f, "an arm reaching {reach_m:.2} m"),
            Change::ShorterHole { depth_m } => write!(f, "a hole of at most {depth_m:.3} m"),
            Change::Station { offset_m } => write!(f, "the station {offset_m:+.2} m along the tunnel"),
        }
    }
}

/// The changes found, nearest first, in words.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Nearest {
    /// The changes.
    pub changes: Vec<Change>,
    /// The same in words.
    pub message: String,
}
