//! [`generate`]: seeded mines of any length for tests and benchmarks, from the planner's seeded
//! irregular section families (`stinger_plan::sections`). Pure: the same seed, site count and
//! length give the same mine.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stinger_plan::sections::{self, Family};
use stinger_plan::DrillTarget;

use crate::layout::{BayFile, Layout, LayoutFile, DEFAULT_DEPOT_LENGTH_M};
use crate::mine::{DrillSite, Mine, MineError, MineSection, Rule};

/// Spacing of the generated sections along the tunnel, metres.
pub const GENERATED_SECTION_SPACING_M: f64 = 5.0;
/// The generated depot's station; the first site lies beyond it.
pub const GENERATED_DEPOT_M: f64 = 0.0;
/// Length of a generated passing bay, metres.
pub const GENERATED_BAY_LENGTH_M: f64 = 4.0;
/// Spacing of generated passing bays, metres (wider on drifts past 25 km, so no mine has
/// more than [`crate::layout::MAX_BAYS`]); the first at 12.5 m. Bays lie halfway between
/// sections (12.5 m past a multiple of 25 m), so no generated site is in a bay.
pub const GENERATED_BAY_SPACING_M: f64 = 25.0;
/// Hole depth of generated sites (short holes keep tests quick).
pub const GENERATED_DEPTH_M: f64 = 0.01;

/// Families drawn for generated sections: mostly ones a brace is found in, with the too wide
/// and too narrow ones as rarer refusals.
const FAMILIES: [(Family, u32); 7] = [
    (Family::Sloped, 4),
    (Family::Spiky, 2),
    (Family::Asymmetric, 3),
    (Family::Leaning, 3),
    (Family::Rough, 4),
    (Family::TooWide, 1),
    (Family::TooNarrow, 1),
];

fn family_name(f: Family) -> &'static str {
    match f {
        Family::Sloped => "sloped",
        Family::Spiky => "spiky",
        Family::Asymmetric => "asymmetric",
        Family::Leaning => "leaning",
        Family::TooWide => "too-wide",
        Family::TooNarrow => "too-narrow",
        Family::Rough => "rough",
    }
}

fn draw_family(rng: &mut ChaCha8Rng) -> Family {
    let total: u32 = FAMILIES.iter().map(|(_, w)| w).sum();
    let mut pick = rng.gen_range(0..total);
    for (f, w) in FAMILIES {
        if pick < w {
            return f;
        }
        pick -= w;
    }
    Family::Sloped
}

/// The generated layout: a bay every [`GENERATED_BAY_SPACING_M`] (or more), the depot's
/// default extent, both ends dead ends.
fn generated_bays(length_m: f64) -> LayoutFile {
    let spacing = GENERATED_BAY_SPACING_M
        * (length_m / (GENERATED_BAY_SPACING_M * 1000.0))
            .ceil()
            .max(1.0);
    let half = GENERATED_BAY_LENGTH_M / 2.0;
    let bays = (0..)
        .map(|k| GENERATED_BAY_SPACING_M / 2.0 + k as f64 * spacing)
        .take_while(|s| *s + half <= length_m)
        .map(|station_m| BayFile {
            station_m,
            length_m: GENERATED_BAY_LENGTH_M,
            capacity: 1,
            name: None,
        })
        .collect();
    LayoutFile {
        depot_length_m: DEFAULT_DEPOT_LENGTH_M,
        dead_ends: vec![
            crate::layout::DriftEnd::Portal,
            crate::layout::DriftEnd::Face,
        ],
        bays,
        gates: Vec::new(),
    }
}

/// A mine `length_m` long (at least 10 m) with a section every 5 m (and at its end) and `sites` drill sites at
/// section stations beyond the depot (spread evenly, each on its own station while there are
/// stations enough), 10 mm holes at the default thrust, a passing bay every 25 m.
pub fn generate(seed: u64, sites: usize, length_m: f64) -> Result<Mine, MineError> {
    if !(length_m.is_finite() && (10.0..=crate::mine::MAX_LENGTH_M).contains(&length_m)) {
        return Err(MineError::Field {
            field: "length_m".into(),
            reason: format!(
                "{length_m} is out of range; allowed [10, {}]",
                crate::mine::MAX_LENGTH_M
            ),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6d69_6e65);
    // A section every 5 m and one at the far end.
    let count = (length_m / GENERATED_SECTION_SPACING_M - 1e-9).ceil() as usize + 1;
    let sections: Vec<MineSection> = (0..count)
        .map(|i| {
            let family = draw_family(&mut rng);
            let section_seed: u64 = rng.gen();
            let points_m = sections::generate(family, section_seed)
                .into_iter()
                .map(|p| [p.x, p.y])
                .collect();
            MineSection {
                station_m: (i as f64 * GENERATED_SECTION_SPACING_M).min(length_m),
                name: format!("{}-{section_seed:016x}", family_name(family)),
                points_m,
            }
        })
        .collect();
    // Stations past the depot; sites spread over them evenly.
    let stations: Vec<f64> = sections
        .iter()
        .map(|s| s.station_m)
        .filter(|s| *s > GENERATED_DEPOT_M)
        .collect();
    let sites = (0..sites)
        .map(|i| {
            let k = if stations.is_empty() {
                0
            } else {
                (i * stations.len() / sites.max(1)).min(stations.len() - 1)
            };
            DrillSite {
                id: format!("site-{i:03}"),
                station_m: stations.get(k).copied().unwrap_or(length_m),
                target: DrillTarget::UpAxis,
                depth_m: GENERATED_DEPTH_M,
                thrust_n: stinger_plan::request::DEFAULT_THRUST_N,
            }
        })
        .collect();
    let layout = Layout::from_file(&generated_bays(length_m), GENERATED_DEPOT_M, length_m)?;
    let mine = Mine {
        layout,
        name: format!("generated-{seed}-{length_m}m"),
        length_m,
        depot_station_m: GENERATED_DEPOT_M,
        rule: Rule::Nearest,
        friction_mu: 0.6,
        gravity_mps2: [0.0, -9.81],
        sections,
        sites,
    };
    // Through the file's own validation, so a generated mine is one a file could give.
    Mine::from_file(mine.to_file(), &|f| {
        Err(MineError::Input(stinger_sim::input::InputFileError::Io {
            path: f.to_string(),
            reason: "a generated mine reads no files".into(),
        }))
    })
}
