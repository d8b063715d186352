//! Seeded families of irregular cross-sections for property tests and benchmarks: rectangles
//! with sloped floors and roofs, spikes, asymmetric and leaning walls, too wide, too narrow,
//! rough. Pure: the same family and seed give the same polygon (closed, counter-clockwise,
//! metres, x centred, floor's lowest point at y = 0, the Koutzi format).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use stinger_proto::Vec2;

/// A family of generated sections.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// 1.5-1.9 m wide, floor and roof sloped.
    Sloped,
    /// Rock spikes (5-20 cm) on walls and roof.
    Spiky,
    /// One wall nearer the centre line than the other.
    Asymmetric,
    /// Both walls leaning the same way.
    Leaning,
    /// 2.7-3.5 m wide and 2.6-3.2 m high: beyond both legs and the drill.
    TooWide,
    /// 0.9-1.2 m wide.
    TooNarrow,
    /// Strong wall roughness (3-6 cm).
    Rough,
}

impl Family {
    /// Every family.
    pub const ALL: [Family; 7] = [
        Family::Sloped,
        Family::Spiky,
        Family::Asymmetric,
        Family::Leaning,
        Family::TooWide,
        Family::TooNarrow,
        Family::Rough,
    ];
}

/// Shape parameters drawn for one section.
struct Shape {
    left_m: f64,
    right_m: f64,
    height_m: f64,
    floor_slope: f64,
    roof_slope: f64,
    lean_m: f64,
    roughness_m: f64,
    spikes: usize,
}

fn draw(family: Family, rng: &mut ChaCha8Rng) -> Shape {
    let half = rng.gen_range(0.75..0.95);
    let mut s = Shape {
        left_m: half,
        right_m: half,
        height_m: rng.gen_range(1.7..2.1),
        floor_slope: 0.0,
        roof_slope: 0.0,
        lean_m: 0.0,
        roughness_m: 0.01,
        spikes: 0,
    };
    match family {
        Family::Sloped => {
            s.floor_slope = rng.gen_range(-0.15..0.15);
            s.roof_slope = rng.gen_range(-0.2..0.2);
        }
        Family::Spiky => s.spikes = rng.gen_range(3..7),
        Family::Asymmetric => {
            s.left_m = rng.gen_range(0.6..0.8);
            s.right_m = rng.gen_range(0.8..1.1);
            if rng.gen_bool(0.5) {
                std::mem::swap(&mut s.left_m, &mut s.right_m);
            }
        }
        Family::Leaning => {
            s.lean_m = rng.gen_range(0.1..0.4) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
        }
        Family::TooWide => {
            let h = rng.gen_range(1.35..1.75);
            s.left_m = h;
            s.right_m = h;
            s.height_m = rng.gen_range(2.6..3.2);
        }
        Family::TooNarrow => {
            let h = rng.gen_range(0.45..0.6);
            s.left_m = h;
            s.right_m = h;
        }
        Family::Rough => s.roughness_m = rng.gen_range(0.03..0.06),
    }
    s
}

/// Points along a segment from `a` to `b` (b excluded), each pushed off the line by up to
/// `rough` (inwards positive), with spikes of the given heights at random places.
fn side(
    a: Vec2,
    b: Vec2,
    n: usize,
    rough: f64,
    spikes: &[(f64, f64)],
    rng: &mut ChaCha8Rng,
) -> Vec<Vec2> {
    let d = b - a;
    let inward = Vec2::new(-d.y, d.x).normalize();
    let mut out = Vec::with_capacity(n + 3 * spikes.len());
    for k in 0..n {
        let t = k as f64 / n as f64;
        let off = if k == 0 {
            0.0
        } else {
            rng.gen_range(-rough..rough)
        };
        out.push(a + d * t + inward * off);
        let t_next = (k + 1) as f64 / n as f64;
        for &(at, height) in spikes {
            if at > t && at < t_next {
                let w = 0.04 / d.norm();
                out.push(a + d * (at - w));
                out.push(a + d * at + inward * height);
                out.push(a + d * (at + w));
            }
        }
    }
    out
}

/// The section of `family` for `seed`.
pub fn generate(family: Family, seed: u64) -> Vec<Vec2> {
    let mut rng =
        ChaCha8Rng::seed_from_u64(seed ^ (family as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let s = draw(family, &mut rng);
    let floor = |x: f64| s.floor_slope * x;
    let roof = |x: f64| s.height_m + s.roof_slope * x;
    let bl = Vec2::new(-s.left_m, floor(-s.left_m));
    let br = Vec2::new(s.right_m, floor(s.right_m));
    let tr = Vec2::new(s.right_m + s.lean_m, roof(s.right_m));
    let tl = Vec2::new(-s.left_m + s.lean_m, roof(-s.left_m));
    let mut spikes: [Vec<(f64, f64)>; 4] = Default::default();
    for _ in 0..s.spikes {
        let which = rng.gen_range(1..4);
        spikes[which].push((rng.gen_range(0.15..0.85), rng.gen_range(0.05..0.2)));
    }
    let mut pts = Vec::new();
    for (i, (a, b)) in [(bl, br), (br, tr), (tr, tl), (tl, bl)]
        .into_iter()
        .enumerate()
    {
        let n = ((b - a).norm() / 0.12).ceil() as usize;
        pts.extend(side(a, b, n.max(2), s.roughness_m, &spikes[i], &mut rng));
    }
    let min_y = pts.iter().map(|p| p.y).fold(f64::MAX, f64::min);
    let (x0, x1) = pts
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.x), b.max(p.x)));
    let shift = Vec2::new(-0.5 * (x0 + x1), -min_y);
    pts.into_iter().map(|p| p + shift).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Section;

    #[test]
    fn every_family_gives_valid_repeatable_sections() {
        for family in Family::ALL {
            for seed in 0..20 {
                let pts = generate(family, seed);
                assert_eq!(pts, generate(family, seed));
                let s = Section::new(&pts).unwrap_or_else(|e| panic!("{family:?} {seed}: {e}"));
                let (y0, _) = s.y_range();
                assert!(y0.abs() < 1e-12);
            }
        }
        assert_ne!(generate(Family::Rough, 1), generate(Family::Rough, 2));
    }
}
