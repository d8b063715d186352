//! The plane geometry under the workspace analysis: constraint curves (circles and lines, each
//! with its region on the left), their crossings, the boundary pieces of an intersection of
//! regions, their exact area by Green's theorem, and the outline loops they chain into.

use std::f64::consts::TAU;

use crate::Vec2;

/// Longest chord between outline points on an arc.
const ARC_CHORD_M: f64 = 0.004;

/// Half-length of the segment that stands for an infinite line; far beyond any leg.
const LINE_HALF_LENGTH_M: f64 = 1.0e3;

/// A region's boundary curve, oriented with the region on its left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Curve {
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

pub(super) fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

pub(super) fn left_normal(d: Vec2) -> Vec2 {
    Vec2::new(-d.y, d.x)
}

/// Points where two curves cross (tangent points included).
pub(super) fn intersections(a: &Curve, b: &Curve) -> Vec<Vec2> {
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
pub(super) struct Piece {
    curve: Curve,
    t0: f64,
    t1: f64,
}

impl Piece {
    /// Contribution to the signed area, (1/2) integral of (x dy - y dx) along the piece.
    pub(super) fn area_term(&self) -> f64 {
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
pub(super) fn boundary_pieces(curves: &[Curve], s: f64) -> Vec<Piece> {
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
pub(super) fn loops(pieces: &[Piece]) -> Vec<Vec<Vec2>> {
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

pub(super) fn polygon_area(pts: &[Vec2]) -> f64 {
    let n = pts.len();
    (0..n).map(|i| cross(pts[i], pts[(i + 1) % n])).sum::<f64>() * 0.5
}

pub(super) fn polygon_centroid(pts: &[Vec2]) -> Vec2 {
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

pub(super) fn diameter(pts: &[Vec2]) -> f64 {
    let mut best: f64 = 0.0;
    for (i, p) in pts.iter().enumerate() {
        for q in &pts[i + 1..] {
            best = best.max((p - q).norm());
        }
    }
    best
}
