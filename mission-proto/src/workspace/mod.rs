//! Workspace analysis (paper "Kinematic and Workspace Analysis", Fig. 2): the set of body
//! positions that satisfy every limit for three fixed anchor points.
//!
//! With the hips at the body point, each leg's length limit is an annulus `[l_min, l_max]` around
//! its anchor, and a side joint's `[-90, +90] deg` range says that its anchor lies on its own side
//! of the up axis. Since the up axis runs from the central anchor to the body, that is a half-plane
//! through the central anchor. So the workspace is an intersection of disks, disk complements and
//! half-planes, and its boundary is made of circular arcs and straight segments.
//!
//! The area comes exactly (to rounding) from Green's theorem over those boundary pieces, and the
//! outline by chaining them. Degenerate sets (a point, a curve) are told apart with a tolerance
//! `tol_m`: the set is grown and shrunk by `tol_m`; if the shrunk set is empty but the grown one
//! is not, the grown set's diameter says point (at most [`POINT_DIAMETER_TOLS`] tolerances) or
//! curve.

use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

use crate::{Leg, RobotSpec, Vec2};

mod geometry;

use geometry::{boundary_pieces, diameter, loops, polygon_area, polygon_centroid, Curve, Piece};

/// Default tolerance for telling points and curves from areas: 1 mm.
pub const DEFAULT_TOL_M: f64 = 1e-3;

/// A grown set no wider than this many tolerances counts as a single point.
pub const POINT_DIAMETER_TOLS: f64 = 10.0;

/// What the reachable set looks like.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum WorkspaceKind {
    /// No body position satisfies every limit: the robot cannot brace on these anchors.
    Empty,
    /// A single body position (within the tolerance).
    Point,
    /// A line or arc of positions, no area.
    Curve,
    /// A region with area: the body can be repositioned.
    Area,
}

impl WorkspaceKind {
    /// The lowercase name, as in JSON.
    pub fn name(self) -> &'static str {
        match self {
            WorkspaceKind::Empty => "empty",
            WorkspaceKind::Point => "point",
            WorkspaceKind::Curve => "curve",
            WorkspaceKind::Area => "area",
        }
    }
}

/// Why a workspace could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorkspaceError {
    /// An anchor coordinate is NaN or infinite.
    #[error("anchor {leg}: coordinates must be finite numbers, got ({x}, {y})")]
    NonFiniteAnchor {
        /// Which anchor.
        leg: Leg,
        /// Its x.
        x: f64,
        /// Its y.
        y: f64,
    },
    /// A side anchor coincides with the central anchor: no up axis can separate them.
    #[error("anchor {leg} coincides with the central anchor; side anchors must be apart from it")]
    SideOnCentral {
        /// Which side anchor.
        leg: Leg,
    },
    /// The tolerance is not a small positive length.
    #[error("tolerance tol_m = {0} is out of range; allowed (0, 0.1] m")]
    BadTolerance(f64),
    /// The spec is outside what this exact analysis covers.
    #[error(
        "workspace analysis needs {field} = {needed} (the paper's simplified robot), got {got}"
    )]
    Unsupported {
        /// The spec field.
        field: &'static str,
        /// What the analysis needs.
        needed: &'static str,
        /// What the spec has.
        got: String,
    },
}

/// The reachable set of body positions for three anchors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Workspace {
    /// Empty, point, curve or area.
    pub kind: WorkspaceKind,
    /// Area in m^2 (0 unless `kind` is `Area`).
    pub area_m2: f64,
    /// The largest boundary loop (counter-clockwise); for a point, the point; for a curve, the
    /// thin band of width `2 tol_m` around it; empty when the set is empty.
    pub outline: Vec<[f64; 2]>,
    /// Every boundary loop, for a set in several pieces.
    pub outlines: Vec<Vec<[f64; 2]>>,
    /// A representative body position: the centroid of the (grown, if degenerate) set.
    pub centroid: Option<[f64; 2]>,
    /// The anchors used, central, left, right.
    pub anchors: [[f64; 2]; 3],
    /// The tolerance used for the classification.
    pub tol_m: f64,
}

fn check_spec(spec: &RobotSpec) -> Result<(), WorkspaceError> {
    if !spec.hip_offsets_m.all_zero() {
        return Err(WorkspaceError::Unsupported {
            field: "hip_offsets_m",
            needed: "all zero",
            got: format!("{:?}", spec.hip_offsets_m),
        });
    }
    let j = &spec.side_joints;
    if (j.min_angle_rad + FRAC_PI_2).abs() > 1e-9 || (j.max_angle_rad - FRAC_PI_2).abs() > 1e-9 {
        return Err(WorkspaceError::Unsupported {
            field: "side_joints.min_angle_rad/max_angle_rad",
            needed: "-pi/2 and +pi/2",
            got: format!("{} and {}", j.min_angle_rad, j.max_angle_rad),
        });
    }
    Ok(())
}

/// The constraint curves for the anchors `[central, left, right]`.
fn constraints(spec: &RobotSpec, anchors: [Vec2; 3]) -> Vec<Curve> {
    let (lmin, lmax) = spec.leg_length_range();
    let c = anchors[Leg::Central.index()];
    let mut curves = Vec::with_capacity(8);
    for a in anchors {
        curves.push(Curve::Circle {
            c: a,
            r: lmax,
            ccw: true,
        });
        curves.push(Curve::Circle {
            c: a,
            r: lmin,
            ccw: false,
        });
    }
    // Left: cross(p - c, aL - c) >= 0, i.e. p left of the direction c - aL.
    let wl = (anchors[Leg::Left.index()] - c).normalize();
    curves.push(Curve::Line { q: c, d: -wl });
    // Right: cross(p - c, aR - c) <= 0, i.e. p left of the direction aR - c.
    let wr = (anchors[Leg::Right.index()] - c).normalize();
    curves.push(Curve::Line { q: c, d: wr });
    curves
}

/// The body's workspace for anchors `[central, left, right]` (world frame, metres).
pub fn analyse(
    spec: &RobotSpec,
    anchors: [Vec2; 3],
    tol_m: f64,
) -> Result<Workspace, WorkspaceError> {
    check_spec(spec)?;
    if !(tol_m > 0.0 && tol_m <= 0.1) {
        return Err(WorkspaceError::BadTolerance(tol_m));
    }
    for leg in Leg::ALL {
        let a = anchors[leg.index()];
        if !(a.x.is_finite() && a.y.is_finite()) {
            return Err(WorkspaceError::NonFiniteAnchor {
                leg,
                x: a.x,
                y: a.y,
            });
        }
    }
    for leg in [Leg::Left, Leg::Right] {
        if (anchors[leg.index()] - anchors[Leg::Central.index()]).norm() < 1e-9 {
            return Err(WorkspaceError::SideOnCentral { leg });
        }
    }
    let curves = constraints(spec, anchors);
    let to_arr = |v: &Vec2| [v.x, v.y];
    let anchors_arr = [
        to_arr(&anchors[0]),
        to_arr(&anchors[1]),
        to_arr(&anchors[2]),
    ];
    let empty = |kind| Workspace {
        kind,
        area_m2: 0.0,
        outline: vec![],
        outlines: vec![],
        centroid: None,
        anchors: anchors_arr,
        tol_m,
    };

    let grown = loops(&boundary_pieces(&curves, tol_m));
    if grown.iter().all(|l| l.is_empty()) {
        return Ok(empty(WorkspaceKind::Empty));
    }
    let shrunk = boundary_pieces(&curves, -tol_m);
    let loops_to_arr = |ls: &[Vec<Vec2>]| -> Vec<Vec<[f64; 2]>> {
        ls.iter().map(|l| l.iter().map(to_arr).collect()).collect()
    };
    let largest = |ls: &[Vec<Vec2>]| -> usize {
        (0..ls.len())
            .max_by(|&a, &b| {
                polygon_area(&ls[a])
                    .abs()
                    .total_cmp(&polygon_area(&ls[b]).abs())
            })
            .unwrap_or(0)
    };

    if !shrunk.is_empty() {
        let pieces = boundary_pieces(&curves, 0.0);
        let area: f64 = pieces.iter().map(Piece::area_term).sum();
        let ls = loops(&pieces);
        let big = largest(&ls);
        let centroid = ls.get(big).map(|l| to_arr(&polygon_centroid(l)));
        return Ok(Workspace {
            kind: WorkspaceKind::Area,
            area_m2: area.max(0.0),
            outline: ls
                .get(big)
                .map(|l| l.iter().map(to_arr).collect())
                .unwrap_or_default(),
            outlines: loops_to_arr(&ls),
            centroid,
            anchors: anchors_arr,
            tol_m,
        });
    }
    let all: Vec<Vec2> = grown.iter().flatten().copied().collect();
    let big = largest(&grown);
    let centre = polygon_centroid(&grown[big]);
    if diameter(&all) <= POINT_DIAMETER_TOLS * tol_m {
        Ok(Workspace {
            kind: WorkspaceKind::Point,
            outline: vec![to_arr(&centre)],
            outlines: vec![vec![to_arr(&centre)]],
            centroid: Some(to_arr(&centre)),
            ..empty(WorkspaceKind::Point)
        })
    } else {
        Ok(Workspace {
            kind: WorkspaceKind::Curve,
            outline: grown[big].iter().map(to_arr).collect(),
            outlines: loops_to_arr(&grown),
            centroid: Some(to_arr(&centre)),
            ..empty(WorkspaceKind::Curve)
        })
    }
}

/// Anchors for a body at `body` with legs of the given lengths and side angles (yaw 0).
pub fn anchors_for(body: Vec2, leg_lengths_m: [f64; 3], side_angles_rad: [f64; 2]) -> [Vec2; 3] {
    let [lc, ll, lr] = leg_lengths_m;
    let [tl, tr] = side_angles_rad;
    [
        body + Vec2::new(0.0, -lc),
        body + Vec2::new(-tl.cos(), tl.sin()) * ll,
        body + Vec2::new(tr.cos(), tr.sin()) * lr,
    ]
}

/// One panel of the paper's Figure 2.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperCase {
    /// Panel letter, `a` to `f`.
    pub panel: char,
    /// The caption of the panel, from the paper.
    pub caption: &'static str,
    /// Anchors central, left, right (central at the origin).
    pub anchors: [Vec2; 3],
    /// The kind the paper shows.
    pub expected: WorkspaceKind,
}

/// The six deployment cases of the paper's Figure 2, for the paper's robot.
pub fn paper_cases(spec: &RobotSpec) -> Vec<PaperCase> {
    let (lmin, lmax) = spec.leg_length_range();
    let mid = 0.5 * (lmin + lmax);
    let d30 = 30f64.to_radians();
    // The central anchor is the frame's origin, so the body sits at (0, central length).
    let case = |lengths: [f64; 3], angles: [f64; 2]| {
        anchors_for(Vec2::new(0.0, lengths[0]), lengths, angles)
    };
    vec![
        PaperCase {
            panel: 'a',
            caption: "(a) Stingers at minimum extension: a single reachable point.",
            anchors: case([lmin; 3], [d30, d30]),
            expected: WorkspaceKind::Point,
        },
        PaperCase {
            panel: 'b',
            caption: "(b) Stingers at maximum extension: a single reachable point.",
            anchors: case([lmax; 3], [d30, d30]),
            expected: WorkspaceKind::Point,
        },
        PaperCase {
            panel: 'c',
            caption: "(c) Stingers at intermediate extension: a continuous reachable area.",
            anchors: case([mid; 3], [d30, d30]),
            expected: WorkspaceKind::Area,
        },
        PaperCase {
            panel: 'd',
            caption: "(d) Short central, long side stingers, nearly horizontal: a reachable area.",
            anchors: case([0.75, 1.0, 1.0], [10f64.to_radians(), 10f64.to_radians()]),
            expected: WorkspaceKind::Area,
        },
        PaperCase {
            panel: 'e',
            caption: "(e) Asymmetric intermediate extensions: a reachable area.",
            anchors: case([0.9, 0.75, 1.0], [45f64.to_radians(), 0.0]),
            expected: WorkspaceKind::Area,
        },
        PaperCase {
            panel: 'f',
            caption: "(f) Side stingers rotated by 180 deg (both at +90 deg): a line along the central stinger's axis.",
            anchors: case([mid, mid, mid], [FRAC_PI_2, FRAC_PI_2]),
            expected: WorkspaceKind::Curve,
        },
    ]
}

/// True when `p` satisfies every limit for `anchors` (the inverse-kinematics predicate).
pub fn reachable(spec: &RobotSpec, p: Vec2, anchors: [Vec2; 3]) -> bool {
    crate::kinematics::inverse(spec, p, anchors).is_reachable()
}
