//! [`Tunnel`]: the wall of the cross-section as a closed counter-clockwise polygon, with the
//! geometric queries the contacts need (closest wall point, inside test, ray cast), done by parry.
//!
//! Air is inside the polygon, rock outside: a point outside is in the rock, and its depth is its
//! distance to the wall.

use parry2d_f64::math::{Point, Vector};
use parry2d_f64::query::{Ray, RayCast};
use parry2d_f64::shape::{Polyline, Segment};
use stinger_proto::limits::MAX_SECTION_POINTS;
use stinger_proto::Vec2;

use crate::error::ScenarioError;

/// Where a point stands against the wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallProbe {
    /// Distance to the wall, positive in the air (inside the tunnel), negative in the rock.
    pub clearance_m: f64,
    /// Unit normal of the wall at the closest point, pointing into the tunnel (out of the rock).
    pub normal: Vec2,
    /// The closest point of the wall.
    pub surface_m: Vec2,
}

/// How far a probed point may wander before its candidate segments are gathered again.
const CACHE_RADIUS_M: f64 = 0.005;

/// The few wall segments that can be closest to a point near `at` (a leg tip resting on the
/// rock barely moves, so most steps need only these).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct ProbeCache {
    at: Vec2,
    segments: [u32; 4],
    count: u8,
}

/// A tunnel cross-section: a closed, counter-clockwise polygon in metres (x across, y up).
#[derive(Debug, Clone)]
pub struct Tunnel {
    name: String,
    points_m: Vec<[f64; 2]>,
    polyline: Polyline,
    /// Each segment's unit normal into the tunnel, by segment index (computed once).
    inward: Vec<Vec2>,
}

impl PartialEq for Tunnel {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.points_m == other.points_m
    }
}

impl Tunnel {
    /// Builds a tunnel from a closed CCW polygon (the closing point may be repeated or not).
    ///
    /// Refuses fewer than three points, non-finite coordinates, repeated consecutive points and
    /// clockwise or degenerate polygons, naming the point.
    pub fn from_points(name: &str, points_m: &[[f64; 2]]) -> Result<Tunnel, ScenarioError> {
        let mut pts: Vec<[f64; 2]> = points_m.to_vec();
        if pts.len() > 3 && pts.first() == pts.last() {
            pts.pop();
        }
        if pts.len() < 3 {
            return Err(ScenarioError::BadTunnel {
                field: "points_m".into(),
                reason: format!("{} points; a polygon needs at least 3", pts.len()),
            });
        }
        if pts.len() > MAX_SECTION_POINTS {
            return Err(ScenarioError::BadTunnel {
                field: "points_m".into(),
                reason: format!("{} points; the limit is {MAX_SECTION_POINTS}", pts.len()),
            });
        }
        for (i, p) in pts.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) || p[0].abs() > 1.0e3 || p[1].abs() > 1.0e3 {
                return Err(ScenarioError::BadTunnel {
                    field: format!("points_m[{i}]"),
                    reason: format!("{p:?} is not a finite coordinate within 1000 m"),
                });
            }
            let q = pts[(i + 1) % pts.len()];
            if (p[0] - q[0]).hypot(p[1] - q[1]) < 1.0e-9 {
                return Err(ScenarioError::BadTunnel {
                    field: format!("points_m[{i}]"),
                    reason: format!("{p:?} repeats the next point"),
                });
            }
        }
        let area = signed_area(&pts);
        if area <= 1.0e-6 {
            return Err(ScenarioError::BadTunnel {
                field: "points_m".into(),
                reason: format!(
                    "signed area {area:.6} m^2; the polygon must be counter-clockwise and not flat"
                ),
            });
        }
        let n = pts.len() as u32;
        let vertices: Vec<Point<f64>> = pts.iter().map(|p| Point::new(p[0], p[1])).collect();
        let indices: Vec<[u32; 2]> = (0..n).map(|i| [i, (i + 1) % n]).collect();
        let polyline = Polyline::new(vertices, Some(indices));
        let inward = polyline
            .segments()
            .map(|s| {
                let d = s.b - s.a;
                Vec2::new(-d.y, d.x) / d.norm().max(1.0e-12)
            })
            .collect();
        Ok(Tunnel {
            name: name.to_string(),
            points_m: pts,
            polyline,
            inward,
        })
    }

    /// The tunnel's name (shape or section name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The wall polygon, counter-clockwise, without a repeated closing point.
    pub fn points_m(&self) -> &[[f64; 2]] {
        &self.points_m
    }

    /// Width and height of the polygon's bounding box.
    pub fn extent_m(&self) -> (f64, f64) {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in &self.points_m {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        (x1 - x0, y1 - y0)
    }

    /// True when the point is in the air, inside the tunnel.
    pub fn contains(&self, p: Vec2) -> bool {
        self.probe(p).clearance_m > 0.0
    }

    /// Closest wall point, signed clearance and wall normal for a point.
    pub fn probe(&self, p: Vec2) -> WallProbe {
        let (proj, (seg, _)) = self
            .polyline
            .project_local_point_assuming_solid_interior_ccw(Point::new(p.x, p.y));
        let surface = Vec2::new(proj.point.x, proj.point.y);
        let seg_normal = self.inward[seg as usize];
        let gap = surface - p;
        let dist = gap.norm();
        let normal = if dist > 1.0e-9 {
            // In the rock the normal points from the point to the wall; in the air, away from it.
            if proj.is_inside {
                -gap / dist
            } else {
                gap / dist
            }
        } else {
            seg_normal
        };
        WallProbe {
            clearance_m: if proj.is_inside { dist } else { -dist },
            normal,
            surface_m: surface,
        }
    }

    /// [`Tunnel::probe`] answered from the candidate segments of `cache` when the point is
    /// still near where they were gathered: any other segment was at least `2 R` farther than
    /// the wall there, so after moving less than `R` it cannot be the closest. Falls back to the
    /// full query (and regathers) otherwise, or when the closest point is a vertex.
    pub(crate) fn probe_cached(&self, p: Vec2, cache: &mut ProbeCache) -> WallProbe {
        if cache.count > 0 && (p - cache.at).norm() < CACHE_RADIUS_M {
            let pt = Point::new(p.x, p.y);
            let mut best: Option<(f64, u32, Point<f64>)> = None;
            let mut on_vertex = false;
            for &i in &cache.segments[..cache.count as usize] {
                let (q, at_end) = closest_on_segment(&self.polyline.segment(i), &pt);
                let d = (q - pt).norm();
                if best.is_none_or(|(bd, _, _)| d < bd) {
                    best = Some((d, i, q));
                    on_vertex = at_end;
                }
            }
            if let (Some((dist, i, q)), false) = (best, on_vertex) {
                let inward = self.inward[i as usize];
                let surface = Vec2::new(q.x, q.y);
                let inside = (p - surface).dot(&inward) >= 0.0;
                let normal = if dist > 1.0e-9 {
                    let g = (surface - p) / dist;
                    if inside {
                        -g
                    } else {
                        g
                    }
                } else {
                    inward
                };
                return WallProbe {
                    clearance_m: if inside { dist } else { -dist },
                    normal,
                    surface_m: surface,
                };
            }
        }
        let probe = self.probe(p);
        self.gather(p, probe.clearance_m.abs(), cache);
        probe
    }

    fn gather(&self, p: Vec2, dist: f64, cache: &mut ProbeCache) {
        let pt = Point::new(p.x, p.y);
        let reach = dist + 2.0 * CACHE_RADIUS_M;
        cache.count = 0;
        cache.at = p;
        for (i, seg) in self.polyline.segments().enumerate() {
            let (q, _) = closest_on_segment(&seg, &pt);
            if (q - pt).norm() <= reach {
                if cache.count as usize == cache.segments.len() {
                    cache.count = 0; // too many near the point: no cache
                    return;
                }
                cache.segments[cache.count as usize] = i as u32;
                cache.count += 1;
            }
        }
    }

    /// Distance from `origin` (in the air) along the unit `dir` to the wall, if within `max_m`.
    pub fn ray_to_wall(&self, origin: Vec2, dir: Vec2, max_m: f64) -> Option<f64> {
        let ray = Ray::new(Point::new(origin.x, origin.y), Vector::new(dir.x, dir.y));
        self.polyline.cast_local_ray(&ray, max_m, false)
    }
}

/// The point of `seg` closest to `p`, and whether it is one of its ends: parry's
/// `Segment::project_local_point_and_get_location`, the same arithmetic in the same order (so
/// the same bits) without its approximate-equality test, which nothing here reads; the hot path
/// of a tip resting on the rock.
fn closest_on_segment(seg: &Segment, p: &Point<f64>) -> (Point<f64>, bool) {
    let ab = seg.b - seg.a;
    let ap = p - seg.a;
    let ab_ap = ab.dot(&ap);
    let sqnab = ab.norm_squared();
    if ab_ap <= 0.0 {
        (seg.a, true)
    } else if ab_ap >= sqnab {
        (seg.b, true)
    } else {
        let u = ab_ap / sqnab;
        (seg.a + ab * u, false)
    }
}

fn signed_area(pts: &[[f64; 2]]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry2d_f64::query::PointQueryWithLocation;

    fn square() -> Tunnel {
        Tunnel::from_points("sq", &[[-1.0, 0.0], [1.0, 0.0], [1.0, 2.0], [-1.0, 2.0]]).unwrap()
    }

    #[test]
    fn probe_gives_signed_clearance_and_inward_normal() {
        let t = square();
        let p = t.probe(Vec2::new(0.0, 0.5));
        assert!((p.clearance_m - 0.5).abs() < 1e-12);
        assert!((p.normal - Vec2::new(0.0, 1.0)).norm() < 1e-12);
        let p = t.probe(Vec2::new(0.0, -0.01));
        assert!((p.clearance_m + 0.01).abs() < 1e-12);
        assert!(
            (p.normal - Vec2::new(0.0, 1.0)).norm() < 1e-12,
            "{:?}",
            p.normal
        );
        let p = t.probe(Vec2::new(1.02, 1.0));
        assert!((p.normal - Vec2::new(-1.0, 0.0)).norm() < 1e-12);
        assert!(!t.contains(Vec2::new(1.02, 1.0)) && t.contains(Vec2::new(0.9, 1.0)));
    }

    #[test]
    fn cached_probe_agrees_with_the_full_query() {
        let t = crate::shapes::rough(2.0, 2.0, 0.05, 3).unwrap();
        let mut cache = ProbeCache::default();
        let mut p = Vec2::new(0.3, 0.02);
        for k in 0..2000 {
            // A point wandering along and through the floor, a few mm per step.
            p += Vec2::new(0.0007, if k % 50 < 25 { 0.0004 } else { -0.0004 });
            let a = t.probe_cached(p, &mut cache);
            let b = t.probe(p);
            assert!(
                (a.clearance_m - b.clearance_m).abs() < 1e-12,
                "{k}: {a:?} {b:?}"
            );
            assert!((a.normal - b.normal).norm() < 1e-9, "{k}: {a:?} {b:?}");
        }
    }

    #[test]
    fn the_segment_projection_is_parrys_bit_for_bit() {
        let t = crate::shapes::rough(2.0, 2.0, 0.05, 3).unwrap();
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            let v = ((x >> 3) % 1_000_003) as f64 / 1_000_003.0;
            let p = Point::new(2.4 * u - 1.2, 2.4 * v - 0.2);
            for seg in t.polyline.segments() {
                let (proj, loc) = seg.project_local_point_and_get_location(&p, false);
                let (q, at_end) = closest_on_segment(&seg, &p);
                assert_eq!(
                    (q.x.to_bits(), q.y.to_bits()),
                    (proj.point.x.to_bits(), proj.point.y.to_bits())
                );
                assert_eq!(
                    at_end,
                    matches!(loc, parry2d_f64::shape::SegmentPointLocation::OnVertex(_))
                );
            }
        }
    }

    #[test]
    fn ray_hits_the_ceiling() {
        let t = square();
        let d = t.ray_to_wall(Vec2::new(0.0, 0.5), Vec2::new(0.0, 1.0), 10.0);
        assert!((d.unwrap() - 1.5).abs() < 1e-12);
    }

    #[test]
    fn bad_polygons_are_refused_with_the_reason() {
        let cw = [[-1.0, 0.0], [-1.0, 2.0], [1.0, 2.0], [1.0, 0.0]];
        let e = Tunnel::from_points("cw", &cw).unwrap_err();
        assert!(e.to_string().contains("counter-clockwise"), "{e}");
        let e = Tunnel::from_points("two", &[[0.0, 0.0], [1.0, 0.0]]).unwrap_err();
        assert!(e.to_string().contains("at least 3"), "{e}");
        let e = Tunnel::from_points("nan", &[[0.0, 0.0], [1.0, 0.0], [f64::NAN, 1.0]]).unwrap_err();
        assert!(e.to_string().contains("points_m[2]"), "{e}");
        let e = Tunnel::from_points("dup", &[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
            .unwrap_err();
        assert!(e.to_string().contains("points_m[1]"), "{e}");
        let many: Vec<[f64; 2]> = (0..=MAX_SECTION_POINTS)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / (MAX_SECTION_POINTS + 1) as f64;
                [2.0 * a.cos(), 2.0 + 2.0 * a.sin()]
            })
            .collect();
        let e = Tunnel::from_points("many", &many).unwrap_err();
        assert!(
            e.to_string().contains(&MAX_SECTION_POINTS.to_string()),
            "{e}"
        );
        assert!(Tunnel::from_points("enough", &many[..MAX_SECTION_POINTS]).is_ok());
    }
}
