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
use std::f64::consts::{FRAC_PI_2, TAU};

use crate::{Leg, RobotSpec, Vec2};

/// Default tolerance for telling points and curves from areas: 1 mm.
pub const DEFAULT_TOL_M: f64 = 1e-3;

/// A grown set no wider than this many tolerances counts as a single point.
pub const POINT_DIAMETER_TOLS: f64 = 10.0;

/// Longest chord between outline points on an arc.
const ARC_CHORD_M: f64 = 0.004;

/// Half-length of the segment that stands for an infinite line; far beyond any leg.
const LINE_HALF_LENGTH_M: f64 = 1.0e3;

/// What the reachable set looks like.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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

/// A region's boundary curve, oriented with the region on its left.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Curve {
    /// Circle traversed counter-clockwise (region inside) or clockwise (region outside).
    Circle { c: Vec2, r: f64, ccw: bool },
    /// Line through `q` with unit direction `d`; region on the left.
    Line { q: Vec2, d: Vec2 },
}

impl Curve {
    fn contains(&self, p: Vec2, eps: f64) -> bool {
        match *self {
            Curve::Circle { c, r, ccw: true } => (p - c).norm() <= r + eps,
            Curve::Circle { c, r, ccw: false } => (p - c).norm() >= r - eps,
            Curve::Line { q, d } => cross(d, p - q) >= -eps,
        }
    }

    /// The same constraint grown outward by `s` (shrunk for negative `s`); `None` if it vanishes.
    fn grown(&self, s: f64) -> Option<Curve> {
        match *self {
            Curve::Circle { c, r, ccw: true } => (r + s > 0.0).then_some(Curve::Circle {
                c,
                r: r + s,
                ccw: true,
            }),
            Curve::Circle { c, r, ccw: false } => Some(Curve::Circle {
                c,
                r: (r - s).max(0.0),
                ccw: false,
            }),
            Curve::Line { q, d } => Some(Curve::Line {
                q: q - left_normal(d) * s,
                d,
            }),
        }
    }

    fn point_at(&self, t: f64) -> Vec2 {
        match *self {
            Curve::Circle { c, r, .. } => c + Vec2::new(t.cos(), t.sin()) * r,
            Curve::Line { q, d } => q + d * t,
        }
    }

    /// Parameter of a point known to lie on the curve.
    fn param_of(&self, p: Vec2) -> f64 {
        match *self {
            Curve::Circle { c, .. } => {
                let a = (p.y - c.y).atan2(p.x - c.x);
                if a < 0.0 {
                    a + TAU
                } else {
                    a
                }
            }
            Curve::Line { q, d } => (p - q).dot(&d),
        }
    }

    fn param_range(&self) -> (f64, f64) {
        match self {
            Curve::Circle { .. } => (0.0, TAU),
            Curve::Line { .. } => (-LINE_HALF_LENGTH_M, LINE_HALF_LENGTH_M),
        }
    }

    fn same_as(&self, other: &Curve) -> bool {
        const E: f64 = 1e-12;
        match (self, other) {
            (
                Curve::Circle { c, r, ccw },
                Curve::Circle {
                    c: c2,
                    r: r2,
                    ccw: ccw2,
                },
            ) => ccw == ccw2 && (c - c2).norm() < E && (r - r2).abs() < E,
            (Curve::Line { q, d }, Curve::Line { q: q2, d: d2 }) => {
                (d - d2).norm() < E && cross(*d, q2 - q).abs() < E
            }
            _ => false,
        }
    }
}

fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

fn left_normal(d: Vec2) -> Vec2 {
    Vec2::new(-d.y, d.x)
}

/// Points where two curves cross (tangent points included).
fn intersections(a: &Curve, b: &Curve) -> Vec<Vec2> {
    match (*a, *b) {
        (Curve::Circle { c: c1, r: r1, .. }, Curve::Circle { c: c2, r: r2, .. }) => {
            let d = c2 - c1;
            let dist = d.norm();
            if dist < 1e-15 || dist > r1 + r2 + 1e-12 || dist < (r1 - r2).abs() - 1e-12 {
                return vec![];
            }
            let a_len = (r1 * r1 - r2 * r2 + dist * dist) / (2.0 * dist);
            let h2 = r1 * r1 - a_len * a_len;
            let base = c1 + d * (a_len / dist);
            if h2 <= 0.0 {
                return vec![base];
            }
            let off = left_normal(d / dist) * h2.sqrt();
            vec![base + off, base - off]
        }
        (Curve::Circle { c, r, .. }, Curve::Line { q, d })
        | (Curve::Line { q, d }, Curve::Circle { c, r, .. }) => {
            let t0 = (c - q).dot(&d);
            let foot = q + d * t0;
            let h2 = r * r - (c - foot).norm_squared();
            if h2 < -1e-15 {
                vec![]
            } else if h2 <= 0.0 {
                vec![foot]
            } else {
                let h = h2.sqrt();
                vec![foot + d * h, foot - d * h]
            }
        }
        (Curve::Line { q: q1, d: d1 }, Curve::Line { q: q2, d: d2 }) => {
            let den = cross(d1, d2);
            if den.abs() < 1e-15 {
                return vec![];
            }
            let t = cross(q2 - q1, d2) / den;
            vec![q1 + d1 * t]
        }
    }
}

/// One piece of the region's boundary: part of a curve, between two parameters, region on the left.
#[derive(Debug, Clone, Copy)]
struct Piece {
    curve: Curve,
    t0: f64,
    t1: f64,
}

impl Piece {
    /// Contribution to the signed area, (1/2) integral of (x dy - y dx) along the piece.
    fn area_term(&self) -> f64 {
        match self.curve {
            Curve::Circle { c, r, ccw } => {
                let (t0, t1) = (self.t0, self.t1);
                let term = 0.5
                    * (r * r * (t1 - t0)
                        + r * (c.x * (t1.sin() - t0.sin()) - c.y * (t1.cos() - t0.cos())));
                if ccw {
                    term
                } else {
                    -term
                }
            }
            Curve::Line { .. } => {
                let (a, b) = (self.start(), self.end());
                0.5 * cross(a, b)
            }
        }
    }

    /// Start point in the direction of traversal (region on the left).
    fn start(&self) -> Vec2 {
        match self.curve {
            Curve::Circle { ccw: false, .. } => self.curve.point_at(self.t1),
            _ => self.curve.point_at(self.t0),
        }
    }

    fn end(&self) -> Vec2 {
        match self.curve {
            Curve::Circle { ccw: false, .. } => self.curve.point_at(self.t0),
            _ => self.curve.point_at(self.t1),
        }
    }

    /// Points along the piece in traversal order, the end point excluded.
    fn sample(&self, out: &mut Vec<Vec2>) {
        match self.curve {
            Curve::Circle { r, ccw, .. } => {
                let n = (((self.t1 - self.t0) * r / ARC_CHORD_M).ceil() as usize).clamp(1, 4096);
                for k in 0..n {
                    let f = k as f64 / n as f64;
                    let t = if ccw {
                        self.t0 + (self.t1 - self.t0) * f
                    } else {
                        self.t1 - (self.t1 - self.t0) * f
                    };
                    out.push(self.curve.point_at(t));
                }
            }
            Curve::Line { .. } => out.push(self.start()),
        }
    }
}

/// The boundary pieces of the intersection of `curves` (each grown by `s`).
fn boundary_pieces(curves: &[Curve], s: f64) -> Vec<Piece> {
    let mut grown: Vec<Curve> = Vec::with_capacity(curves.len());
    for c in curves {
        match c.grown(s) {
            Some(g) => {
                if !grown.iter().any(|h| h.same_as(&g)) {
                    grown.push(g);
                }
            }
            None => return vec![],
        }
    }
    let mut pieces = Vec::new();
    for (i, curve) in grown.iter().enumerate() {
        if let Curve::Circle { r, .. } = curve {
            if *r <= 0.0 {
                continue;
            }
        }
        let (lo, hi) = curve.param_range();
        let mut ts = vec![lo, hi];
        for (j, other) in grown.iter().enumerate() {
            if i != j {
                for p in intersections(curve, other) {
                    let t = curve.param_of(p);
                    if t > lo && t < hi {
                        ts.push(t);
                    }
                }
            }
        }
        ts.sort_by(f64::total_cmp);
        for w in ts.windows(2) {
            let (t0, t1) = (w[0], w[1]);
            if t1 - t0 <= 1e-14 {
                continue;
            }
            let mid = curve.point_at(0.5 * (t0 + t1));
            let inside = grown
                .iter()
                .enumerate()
                .all(|(j, o)| j == i || o.contains(mid, 1e-12));
            if inside {
                pieces.push(Piece {
                    curve: *curve,
                    t0,
                    t1,
                });
            }
        }
    }
    // A full circle split at 0 and 2 pi, or pieces that meet, chain in `loops`.
    pieces
}

/// Chains pieces into closed loops by matching each end to the nearest start.
fn loops(pieces: &[Piece]) -> Vec<Vec<Vec2>> {
    let mut used = vec![false; pieces.len()];
    let mut out = Vec::new();
    for first in 0..pieces.len() {
        if used[first] {
            continue;
        }
        used[first] = true;
        let mut pts = Vec::new();
        pieces[first].sample(&mut pts);
        let start = pieces[first].start();
        let mut end = pieces[first].end();
        loop {
            if (end - start).norm() < 1e-7 && !pts.is_empty() {
                break;
            }
            let next = (0..pieces.len()).filter(|&k| !used[k]).min_by(|&a, &b| {
                (pieces[a].start() - end)
                    .norm()
                    .total_cmp(&(pieces[b].start() - end).norm())
            });
            match next {
                Some(k) if (pieces[k].start() - end).norm() < 1e-6 => {
                    used[k] = true;
                    pieces[k].sample(&mut pts);
                    end = pieces[k].end();
                }
                _ => break,
            }
        }
        out.push(pts);
    }
    out
}

fn polygon_area(pts: &[Vec2]) -> f64 {
    let n = pts.len();
    (0..n).map(|i| cross(pts[i], pts[(i + 1) % n])).sum::<f64>() * 0.5
}

fn polygon_centroid(pts: &[Vec2]) -> Vec2 {
    let n = pts.len();
    let a = polygon_area(pts);
    if a.abs() < 1e-15 {
        return pts.iter().sum::<Vec2>() / n.max(1) as f64;
    }
    let mut c = Vec2::zeros();
    for i in 0..n {
        let (p, q) = (pts[i], pts[(i + 1) % n]);
        c += (p + q) * cross(p, q);
    }
    c / (6.0 * a)
}

fn diameter(pts: &[Vec2]) -> f64 {
    let mut best: f64 = 0.0;
    for (i, p) in pts.iter().enumerate() {
        for q in &pts[i + 1..] {
            best = best.max((p - q).norm());
        }
    }
    best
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
