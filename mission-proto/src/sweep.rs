//! Tunnel-size sweep: workspace area against the size of a circular cross-section, for a fixed
//! deployment layout. It shows the paper's claim: too narrow, no workspace; too large, the legs
//! must fully extend and the workspace shrinks to a point; in between, an area.

use serde::{Deserialize, Serialize};

use crate::workspace::{analyse, anchors_for, WorkspaceError};
use crate::{RobotSpec, Vec2, WorkspaceKind};

/// Where the deployment robot puts the body, and how the side legs open, at every size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SweepLayout {
    /// Side leg angle above horizontal, both sides.
    pub side_angle_rad: f64,
    /// Smallest tunnel diameter of the sweep.
    pub min_diameter_m: f64,
    /// Largest tunnel diameter of the sweep.
    pub max_diameter_m: f64,
    /// Number of sizes.
    pub steps: usize,
}

impl Default for SweepLayout {
    fn default() -> Self {
        Self {
            side_angle_rad: 30f64.to_radians(),
            min_diameter_m: 1.0,
            max_diameter_m: 2.5,
            steps: 31,
        }
    }
}

/// One tunnel size of the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SweepRow {
    /// Tunnel diameter.
    pub diameter_m: f64,
    /// What the workspace looks like.
    pub kind: WorkspaceKind,
    /// Workspace area.
    pub area_m2: f64,
}

/// The anchors in a circular tunnel of `diameter_m`, body at its centre, central anchor at the
/// floor (the origin), side anchors where the opened side legs meet the wall.
pub fn circular_tunnel_anchors(diameter_m: f64, side_angle_rad: f64) -> [Vec2; 3] {
    let r = 0.5 * diameter_m;
    anchors_for(Vec2::new(0.0, r), [r; 3], [side_angle_rad; 2])
}

/// Runs the sweep: the workspace of each tunnel size.
pub fn sweep(spec: &RobotSpec, layout: &SweepLayout) -> Result<Vec<SweepRow>, WorkspaceError> {
    let n = layout.steps.max(2);
    (0..n)
        .map(|k| {
            let d = layout.min_diameter_m
                + (layout.max_diameter_m - layout.min_diameter_m) * k as f64 / (n - 1) as f64;
            let ws = analyse(
                spec,
                circular_tunnel_anchors(d, layout.side_angle_rad),
                crate::workspace::DEFAULT_TOL_M,
            )?;
            Ok(SweepRow {
                diameter_m: d,
                kind: ws.kind,
                area_m2: ws.area_m2,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn narrow_is_empty_large_is_a_point_between_is_an_area() {
        let spec = RobotSpec::default();
        let row = |d: f64| {
            let ws = analyse(&spec, circular_tunnel_anchors(d, 30f64.to_radians()), 1e-3).unwrap();
            ws.kind
        };
        assert_eq!(row(1.0), WorkspaceKind::Empty, "too narrow");
        assert_eq!(row(1.75), WorkspaceKind::Area, "in between");
        assert_eq!(row(2.25), WorkspaceKind::Point, "legs fully extended");
        assert_eq!(row(2.6), WorkspaceKind::Empty, "beyond the legs' reach");
        let rows = sweep(&spec, &SweepLayout::default()).unwrap();
        let areas: Vec<_> = rows
            .iter()
            .filter(|r| r.kind == WorkspaceKind::Area)
            .collect();
        assert!(areas.len() >= 5, "{rows:?}");
    }
}
