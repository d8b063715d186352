//! Built-in tunnel shapes (rectangle, circle, horseshoe, seeded rough walls) and the JSON
//! cross-section format of `data/koutzi-sections.json` (six sections of the Koutzi mine, CC BY 4.0,
//! see `data/README.md`), which ships inside the crate.
//!
//! Every shape is a closed CCW polygon in metres, x centred, floor at y = 0.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use std::f64::consts::{PI, TAU};

use crate::error::{check_range, ScenarioError};
use crate::tunnel::Tunnel;

/// The Koutzi sections, copied from the shared data set so a clean clone builds alone.
pub const KOUTZI_JSON: &str = include_str!("../data/koutzi-sections.json");

/// A rectangular drift, `width_m` across and `height_m` high.
pub fn rectangle(width_m: f64, height_m: f64) -> Result<Tunnel, ScenarioError> {
    check_range("tunnel.width_m", width_m, 0.2, 50.0)?;
    check_range("tunnel.height_m", height_m, 0.2, 50.0)?;
    let (w, h) = (width_m / 2.0, height_m);
    Tunnel::from_points("rectangle", &[[-w, 0.0], [w, 0.0], [w, h], [-w, h]])
}

/// A circular tunnel of `diameter_m`, as a regular polygon of `segments` sides, resting on y = 0.
pub fn circle(diameter_m: f64, segments: u32) -> Result<Tunnel, ScenarioError> {
    check_range("tunnel.diameter_m", diameter_m, 0.2, 50.0)?;
    check_range("tunnel.segments", f64::from(segments), 8.0, 4096.0)?;
    let r = diameter_m / 2.0;
    let pts: Vec<[f64; 2]> = (0..segments)
        .map(|i| {
            let a = -PI / 2.0 + TAU * f64::from(i) / f64::from(segments);
            [r * a.cos(), r + r * a.sin()]
        })
        .collect();
    Tunnel::from_points("circle", &pts)
}

/// A horseshoe drift: flat floor, vertical walls, a semicircular roof; `height_m` at the crown.
pub fn horseshoe(width_m: f64, height_m: f64) -> Result<Tunnel, ScenarioError> {
    check_range("tunnel.width_m", width_m, 0.2, 50.0)?;
    check_range("tunnel.height_m", height_m, width_m / 2.0 + 0.05, 50.0)?;
    let r = width_m / 2.0;
    let wall = height_m - r;
    let mut pts = vec![[-r, 0.0], [r, 0.0]];
    let n = 32;
    for i in 0..=n {
        let a = PI * f64::from(i) / f64::from(n);
        pts.push([r * a.cos(), wall + r * a.sin()]);
    }
    Tunnel::from_points("horseshoe", &pts)
}

/// An irregular drift: a boxy superellipse whose radius is perturbed by seeded smooth noise of
/// about `roughness_m`, shifted so its lowest point is at y = 0. Star-shaped, so always simple.
pub fn rough(
    width_m: f64,
    height_m: f64,
    roughness_m: f64,
    seed: u64,
) -> Result<Tunnel, ScenarioError> {
    check_range("tunnel.width_m", width_m, 0.5, 50.0)?;
    check_range("tunnel.height_m", height_m, 0.5, 50.0)?;
    check_range(
        "tunnel.roughness_m",
        roughness_m,
        0.0,
        0.1 * width_m.min(height_m),
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let harmonics: Vec<(f64, f64, f64)> = (3..14)
        .map(|k| {
            let amp = roughness_m * rng.gen_range(0.3..1.0) / (f64::from(k) / 3.0);
            (f64::from(k), amp, rng.gen_range(0.0..TAU))
        })
        .collect();
    let (a, b) = (width_m / 2.0, height_m / 2.0);
    let n = 96;
    let mut pts: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let phi = TAU * f64::from(i) / f64::from(n) - PI / 2.0;
            let (s, c) = phi.sin_cos();
            let e = 4.0;
            let r0 = 1.0 / ((c / a).abs().powf(e) + (s / b).abs().powf(e)).powf(1.0 / e);
            let bump: f64 = harmonics
                .iter()
                .map(|(k, amp, ph)| amp * (k * phi + ph).sin())
                .sum::<f64>()
                + roughness_m * 0.3 * rng.gen_range(-1.0..1.0);
            let r = (r0 + bump).max(0.1 * r0);
            [r * c, b + r * s]
        })
        .collect();
    let min_y = pts.iter().map(|p| p[1]).fold(f64::MAX, f64::min);
    for p in &mut pts {
        p[1] -= min_y;
    }
    Tunnel::from_points("rough", &pts)
}

#[derive(Deserialize)]
struct SectionsFile {
    sections: Vec<Section>,
}

#[derive(Deserialize)]
struct Section {
    name: String,
    points_m: Vec<[f64; 2]>,
}

/// The section names in a cross-section JSON text.
pub fn section_names(json: &str) -> Result<Vec<String>, ScenarioError> {
    let file: SectionsFile =
        serde_json::from_str(json).map_err(|e| ScenarioError::Parse(e.to_string()))?;
    Ok(file.sections.into_iter().map(|s| s.name).collect())
}

/// One section of a cross-section JSON text (the first one when `section` is `None`).
pub fn from_sections_json(json: &str, section: Option<&str>) -> Result<Tunnel, ScenarioError> {
    let file: SectionsFile =
        serde_json::from_str(json).map_err(|e| ScenarioError::Parse(e.to_string()))?;
    let known = || {
        file.sections
            .iter()
            .map(|s| s.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let found = match section {
        None => file.sections.first(),
        Some(name) => file.sections.iter().find(|s| s.name == name),
    };
    match found {
        Some(s) => Tunnel::from_points(&s.name, &s.points_m),
        None => Err(ScenarioError::UnknownName {
            field: "tunnel.section".into(),
            value: section.unwrap_or("").to_string(),
            known: known(),
        }),
    }
}

/// The names of the shipped Koutzi sections.
pub fn koutzi_names() -> Vec<String> {
    section_names(KOUTZI_JSON).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use stinger_proto::Vec2;

    #[test]
    fn shapes_have_their_size_and_floor_at_zero() {
        for (t, w, h) in [
            (rectangle(2.0, 1.8).unwrap(), 2.0, 1.8),
            (circle(2.0, 64).unwrap(), 2.0, 2.0),
            (horseshoe(1.8, 2.0).unwrap(), 1.8, 2.0),
        ] {
            let (ew, eh) = t.extent_m();
            assert!(
                (ew - w).abs() < 1e-3 && (eh - h).abs() < 1e-3,
                "{}",
                t.name()
            );
            assert!(t.contains(Vec2::new(0.0, h / 2.0)));
            let min_y = t.points_m().iter().map(|p| p[1]).fold(f64::MAX, f64::min);
            assert!(min_y.abs() < 1e-12);
        }
    }

    #[test]
    fn rough_walls_depend_on_the_seed_only() {
        let a = rough(2.0, 2.0, 0.05, 1).unwrap();
        assert_eq!(a, rough(2.0, 2.0, 0.05, 1).unwrap());
        assert_ne!(a.points_m(), rough(2.0, 2.0, 0.05, 2).unwrap().points_m());
        let e = rough(2.0, 2.0, 0.5, 1).unwrap_err();
        assert!(e.to_string().contains("tunnel.roughness_m"), "{e}");
    }

    #[test]
    fn all_six_koutzi_sections_load() {
        let names = koutzi_names();
        assert_eq!(names.len(), 6);
        for n in &names {
            let t = from_sections_json(KOUTZI_JSON, Some(n)).unwrap();
            let (w, h) = t.extent_m();
            assert!(w > 1.0 && h > 1.5, "{n}: {w} x {h}");
        }
        let e = from_sections_json(KOUTZI_JSON, Some("koutzi-nowhere")).unwrap_err();
        assert!(e.to_string().contains("koutzi-x+005.5"), "{e}");
    }
}
