//! [`PlacementMode`] and [`ReachRegion`]: how a scenario file says where the deployment robot
//! places the body (`[placement]`: a fixed pose, or `mode = "plan"` for the bracing planner to
//! choose it within a reach region), and the file layout they are read from.

use serde::{Deserialize, Serialize};
use stinger_proto::BodyPose;

use crate::error::{check_range, ScenarioError};
use crate::tunnel::Tunnel;

/// Who chooses the body's pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlacementMode {
    /// The pose written in the file (`x_m`, `y_m`, `yaw_rad`).
    #[default]
    Fixed,
    /// The bracing planner chooses it; the scenario must be resolved
    /// (`stinger_control::placement::resolve`) before it runs.
    Plan,
}

/// Where the deployment robot can hold the body (section frame, metres, radians): the
/// planner's hold region. Absent, the planner's documented default for the section is used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReachRegion {
    /// Body point x range, across the section.
    pub x_m: [f64; 2],
    /// Body point y range, up.
    pub y_m: [f64; 2],
    /// Yaw range of the body's up axis from world up.
    pub yaw_rad: [f64; 2],
}

impl ReachRegion {
    /// Checks each range: finite, low end first, yaw within +-pi.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let pi = std::f64::consts::PI;
        for (name, r, lo, hi) in [
            ("placement.reach.x_m", self.x_m, -1.0e3, 1.0e3),
            ("placement.reach.y_m", self.y_m, -1.0e3, 1.0e3),
            ("placement.reach.yaw_rad", self.yaw_rad, -pi, pi),
        ] {
            check_range(&format!("{name}[0]"), r[0], lo, hi)?;
            check_range(&format!("{name}[1]"), r[1], r[0], hi)?;
        }
        Ok(())
    }
}

/// The `[placement]` table of a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PlacementFile {
    #[serde(default)]
    pub(crate) mode: PlacementMode,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) x_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) y_m: Option<f64>,
    #[serde(default)]
    pub(crate) yaw_rad: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) reach: Option<ReachRegion>,
}

impl PlacementFile {
    /// The table for a resolved scenario.
    pub(crate) fn of(pose: &BodyPose, mode: PlacementMode, reach: Option<ReachRegion>) -> Self {
        Self {
            mode,
            x_m: Some(pose.x_m),
            y_m: Some(pose.y_m),
            yaw_rad: pose.yaw_rad,
            reach,
        }
    }

    /// The pose: the written one; in plan mode, where none is written, a provisional pose (the
    /// reach region's middle, else the tunnel's bounding-box middle) that the plan replaces.
    pub(crate) fn pose(&self, tunnel: &Tunnel) -> Result<BodyPose, ScenarioError> {
        let provisional = || -> [f64; 2] {
            match &self.reach {
                Some(r) => [0.5 * (r.x_m[0] + r.x_m[1]), 0.5 * (r.y_m[0] + r.y_m[1])],
                None => {
                    let pts = tunnel.points_m();
                    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
                    for p in pts {
                        for k in 0..2 {
                            lo[k] = lo[k].min(p[k]);
                            hi[k] = hi[k].max(p[k]);
                        }
                    }
                    [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])]
                }
            }
        };
        let (x_m, y_m) = match (self.mode, self.x_m, self.y_m) {
            (_, Some(x), Some(y)) => (x, y),
            (PlacementMode::Plan, x, y) => {
                let p = provisional();
                (x.unwrap_or(p[0]), y.unwrap_or(p[1]))
            }
            (PlacementMode::Fixed, x, _) => {
                let missing = if x.is_none() { "x_m" } else { "y_m" };
                return Err(ScenarioError::Parse(format!(
                    "placement.{missing} is required with placement.mode = \"fixed\" (or set mode = \"plan\")"
                )));
            }
        };
        Ok(BodyPose {
            x_m,
            y_m,
            yaw_rad: self.yaw_rad,
        })
    }
}
