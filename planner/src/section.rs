//! [`Section`]: a validated tunnel cross-section polygon and the geometric queries the planner
//! asks of it (ray casts with contact normals, containment, floor and width).

use stinger_proto::Vec2;

use crate::error::PlanError;

/// A hit within this distance of a second edge counts as a vertex contact (1 mm): a tip that
/// close to a spike's other face bears on the point, not on the face.
pub const VERTEX_TOL_M: f64 = 1e-3;

/// A closed, counter-clockwise cross-section polygon, metres (x across, y up).
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    points: Vec<Vec2>,
}

/// Where a ray meets the rock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance from the ray's origin.
    pub distance_m: f64,
    /// The point on the rock.
    pub point: Vec2,
    /// Index of the edge hit (from point `edge` to point `edge + 1`).
    pub edge: usize,
    /// Unit normal of that edge, pointing into the tunnel.
    pub normal: Vec2,
    /// Set when the hit lies within [`VERTEX_TOL_M`] of another edge (a corner, or a spike's
    /// far face): the nearest vertex of that edge and, of all such edges, the inward normal
    /// that is furthest from the ray's push.
    pub vertex: Option<(usize, Vec2)>,
}

fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Distance from `p` to the segment `a`-`b`.
fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).norm()
}

/// Distance between the segments `a`-`b` and `p`-`q` (0 where they cross): in the plane the
/// nearest points of two segments that do not cross include an end of one of them.
fn segment_distance(a: Vec2, b: Vec2, p: Vec2, q: Vec2) -> f64 {
    let (d1, d2) = (cross(b - a, p - a), cross(b - a, q - a));
    let (d3, d4) = (cross(q - p, a - p), cross(q - p, b - p));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    point_segment_distance(a, p, q)
        .min(point_segment_distance(b, p, q))
        .min(point_segment_distance(p, a, b))
        .min(point_segment_distance(q, a, b))
}

impl Section {
    /// Validates a polygon: at least three distinct finite points, counter-clockwise, with area;
    /// a repeated closing point is dropped.
    pub fn new(points: &[Vec2]) -> Result<Section, PlanError> {
        let limit = stinger_proto::limits::MAX_SECTION_POINTS;
        if points.len() > limit {
            return Err(PlanError::BadSection(format!(
                "has {} points; the limit is {limit}",
                points.len()
            )));
        }
        let mut pts: Vec<Vec2> = Vec::with_capacity(points.len());
        for (i, p) in points.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(PlanError::BadSection(format!(
                    "point {i} = ({}, {}) must be finite",
                    p.x, p.y
                )));
            }
            if pts.last().is_none_or(|q| (q - p).norm() > 1e-9) {
                pts.push(*p);
            }
        }
        while pts.len() > 1 && (pts[0] - pts[pts.len() - 1]).norm() <= 1e-9 {
            pts.pop();
        }
        if pts.len() < 3 {
            return Err(PlanError::BadSection(format!(
                "has {} distinct points; needs at least 3",
                pts.len()
            )));
        }
        let s = Section { points: pts };
        let area = s.signed_area_m2();
        if area <= 1e-6 {
            return Err(PlanError::BadSection(format!(
                "has signed area {area:.6} m^2; it must be counter-clockwise with area"
            )));
        }
        Ok(s)
    }

    /// Builds a section from `[x, y]` pairs (the Koutzi JSON format).
    pub fn from_pairs(points: &[[f64; 2]]) -> Result<Section, PlanError> {
        let v: Vec<Vec2> = points.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        Section::new(&v)
    }

    /// The polygon's points (not repeated at the end).
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// Edge `i` as its two end points.
    pub fn edge(&self, i: usize) -> (Vec2, Vec2) {
        let n = self.points.len();
        (self.points[i % n], self.points[(i + 1) % n])
    }

    /// Signed area (positive when counter-clockwise).
    pub fn signed_area_m2(&self) -> f64 {
        let n = self.points.len();
        0.5 * (0..n)
            .map(|i| cross(self.points[i], self.points[(i + 1) % n]))
            .sum::<f64>()
    }

    /// Smallest and largest x.
    pub fn x_range(&self) -> (f64, f64) {
        self.points
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.x), b.max(p.x)))
    }

    /// Smallest and largest y.
    pub fn y_range(&self) -> (f64, f64) {
        self.points
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.y), b.max(p.y)))
    }

    /// True when `p` is strictly inside the polygon (even-odd rule).
    pub fn contains(&self, p: Vec2) -> bool {
        let n = self.points.len();
        let mut inside = false;
        for i in 0..n {
            let (a, b) = (self.points[i], self.points[(i + 1) % n]);
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if p.x < x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Distance from `p` to the nearest point of the boundary.
    pub fn distance_to_boundary(&self, p: Vec2) -> f64 {
        (0..self.points.len())
            .map(|i| {
                let (a, b) = self.edge(i);
                let ab = b - a;
                let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                (a + ab * t - p).norm()
            })
            .fold(f64::MAX, f64::min)
    }

    /// Distance from the segment `a`-`b` to the nearest point of the boundary (0 where it
    /// crosses it).
    pub fn segment_clearance(&self, a: Vec2, b: Vec2) -> f64 {
        (0..self.points.len())
            .map(|i| {
                let (p, q) = self.edge(i);
                segment_distance(a, b, p, q)
            })
            .fold(f64::MAX, f64::min)
    }

    /// Inward unit normal of edge `i` (left of the edge for a counter-clockwise polygon).
    pub fn inward_normal(&self, i: usize) -> Vec2 {
        let (a, b) = self.edge(i);
        let d = (b - a).normalize();
        Vec2::new(-d.y, d.x)
    }

    /// The first rock along a ray from `origin` (inside) in unit direction `dir`, up to `max_m`.
    pub fn ray(&self, origin: Vec2, dir: Vec2, max_m: f64) -> Option<RayHit> {
        let n = self.points.len();
        let mut best: Option<(f64, usize)> = None;
        for i in 0..n {
            let (a, b) = (self.points[i], self.points[(i + 1) % n]);
            let e = b - a;
            let den = cross(dir, e);
            if den.abs() < 1e-15 {
                continue;
            }
            let w = a - origin;
            let t = cross(w, e) / den;
            let s = cross(w, dir) / den;
            if t > 1e-9
                && t <= max_m
                && (-1e-12..=1.0 + 1e-12).contains(&s)
                && best.is_none_or(|(bt, _)| t < bt)
            {
                best = Some((t, i));
            }
        }
        let (t, i) = best?;
        let point = origin + dir * t;
        // Every other edge within the tolerance, not just the two that share the hit edge's
        // ends: at an acute spike the far face is under 1 mm away well before the vertex.
        let mut vertex: Option<(usize, Vec2, f64)> = None;
        for j in (0..n).filter(|&j| j != i) {
            let (a, b) = self.edge(j);
            let ab = b - a;
            let u = ((point - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
            if (a + ab * u - point).norm() > VERTEX_TOL_M {
                continue;
            }
            let normal = self.inward_normal(j);
            let off = (-dir).dot(&normal);
            if vertex.is_none_or(|(_, _, worst)| off < worst) {
                let nearest = if (point - a).norm() <= (point - b).norm() {
                    j
                } else {
                    (j + 1) % n
                };
                vertex = Some((nearest, normal, off));
            }
        }
        let vertex = vertex.map(|(v, normal, _)| (v, normal));
        Some(RayHit {
            distance_m: t,
            point,
            edge: i,
            normal: self.inward_normal(i),
            vertex,
        })
    }

    /// The lowest rock below `x` (the floor), if a vertical line at `x` meets the polygon.
    pub fn floor_below(&self, x: f64) -> Option<f64> {
        let n = self.points.len();
        let mut lowest: Option<f64> = None;
        for i in 0..n {
            let (a, b) = (self.points[i], self.points[(i + 1) % n]);
            if (a.x <= x && x <= b.x) || (b.x <= x && x <= a.x) {
                let y = if (b.x - a.x).abs() < 1e-12 {
                    a.y.min(b.y)
                } else {
                    a.y + (x - a.x) / (b.x - a.x) * (b.y - a.y)
                };
                lowest = Some(lowest.map_or(y, |l: f64| l.min(y)));
            }
        }
        lowest
    }

    /// Width across at height `y` through `x` (from wall to wall, horizontally), if inside.
    pub fn width_at(&self, x: f64, y: f64) -> Option<f64> {
        let p = Vec2::new(x, y);
        if !self.contains(p) {
            return None;
        }
        let far = 1.0e3;
        let l = self.ray(p, Vec2::new(-1.0, 0.0), far)?.distance_m;
        let r = self.ray(p, Vec2::new(1.0, 0.0), far)?.distance_m;
        Some(l + r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Section {
        Section::from_pairs(&[[-1.0, 0.0], [1.0, 0.0], [1.0, 2.0], [-1.0, 2.0]]).unwrap()
    }

    #[test]
    fn a_hit_near_a_spikes_far_face_is_a_vertex_contact() {
        // A spike 10 mm wide at its base, 200 mm tall, off the right wall at y = 1: a ray that
        // meets its lower face 5 mm from the point is under 1 mm from the upper face.
        let s = Section::from_pairs(&[
            [-1.0, 0.0],
            [1.0, 0.0],
            [1.0, 0.995],
            [0.8, 1.0],
            [1.0, 1.005],
            [1.0, 2.0],
            [-1.0, 2.0],
        ])
        .unwrap();
        let lower = s.inward_normal(2);
        let upper = s.inward_normal(3);
        let at = Vec2::new(0.805, 1.0 - 0.005 * 0.005 / 0.2);
        let dir = Vec2::new(0.3, 1.0).normalize();
        let h = s.ray(at - dir * 0.5, dir, 5.0).unwrap();
        assert_eq!(h.edge, 2);
        assert!((h.point - at).norm() < 1e-9 && (h.point - Vec2::new(0.8, 1.0)).norm() > 4e-3);
        let (v, other) = h.vertex.expect("the far face is under 1 mm away");
        assert_eq!(v, 3);
        assert!((other - upper).norm() < 1e-12 && (other - lower).norm() > 0.1);
    }

    #[test]
    fn ray_hits_the_nearest_edge_with_its_inward_normal() {
        let s = square();
        let h = s
            .ray(Vec2::new(0.2, 1.0), Vec2::new(0.0, -1.0), 5.0)
            .unwrap();
        assert!((h.distance_m - 1.0).abs() < 1e-12);
        assert!((h.normal - Vec2::new(0.0, 1.0)).norm() < 1e-12);
        assert!(h.vertex.is_none());
        let h = s
            .ray(Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0).normalize(), 5.0)
            .unwrap();
        let (v, other) = h.vertex.expect("corner hit");
        assert_eq!(v, 2);
        let wall = Vec2::new(-1.0, 0.0);
        let roof = Vec2::new(0.0, -1.0);
        let pair = [h.normal, other];
        assert!(pair.iter().any(|n| (n - wall).norm() < 1e-12), "{pair:?}");
        assert!(pair.iter().any(|n| (n - roof).norm() < 1e-12), "{pair:?}");
        assert!(s
            .ray(Vec2::new(0.0, 1.0), Vec2::new(1.0, 0.0), 0.5)
            .is_none());
    }

    #[test]
    fn clockwise_and_degenerate_polygons_are_refused() {
        let cw = Section::from_pairs(&[[-1.0, 0.0], [-1.0, 2.0], [1.0, 2.0], [1.0, 0.0]]);
        assert!(matches!(cw, Err(PlanError::BadSection(m)) if m.contains("counter-clockwise")));
        assert!(Section::from_pairs(&[[0.0, 0.0], [1.0, 0.0]]).is_err());
        assert!(Section::from_pairs(&[[0.0, 0.0], [1.0, f64::NAN], [0.0, 1.0]]).is_err());
    }

    /// A circle of `n` points, radius 2 m, its floor near y = 0.
    fn circle(n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64 - std::f64::consts::FRAC_PI_2;
                [2.0 * a.cos(), 2.0 + 2.0 * a.sin()]
            })
            .collect()
    }

    #[test]
    fn a_polygon_over_the_point_limit_is_refused_naming_the_limit_and_one_at_it_is_taken() {
        let limit = stinger_proto::limits::MAX_SECTION_POINTS;
        assert!(Section::from_pairs(&circle(limit)).is_ok());
        let e = Section::from_pairs(&circle(limit + 1)).unwrap_err();
        assert!(
            matches!(&e, PlanError::BadSection(m) if m.contains(&limit.to_string())),
            "{e}"
        );
    }

    #[test]
    fn floor_width_and_containment() {
        let s = square();
        assert_eq!(s.floor_below(0.3), Some(0.0));
        assert!((s.width_at(0.0, 1.0).unwrap() - 2.0).abs() < 1e-12);
        assert!(s.contains(Vec2::new(0.0, 1.0)));
        assert!(!s.contains(Vec2::new(0.0, 3.0)));
        assert!((s.distance_to_boundary(Vec2::new(0.5, 1.0)) - 0.5).abs() < 1e-12);
    }
}
