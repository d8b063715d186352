//! [`TunnelSource`]: how a scenario file names its tunnel (a built-in shape, a polygon, a shipped
//! Koutzi section, or a section of a JSON file), and building the [`Tunnel`] from it.

use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;
use crate::shapes;
use crate::tunnel::Tunnel;

/// How a scenario file describes its tunnel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum TunnelSource {
    /// A rectangular drift.
    Rectangle {
        /// Width across.
        width_m: f64,
        /// Height.
        height_m: f64,
    },
    /// A circular tunnel.
    Circle {
        /// Diameter.
        diameter_m: f64,
        /// Polygon sides (default 64).
        #[serde(default)]
        segments: Option<u32>,
    },
    /// Flat floor, vertical walls, semicircular roof.
    Horseshoe {
        /// Width across.
        width_m: f64,
        /// Height at the crown.
        height_m: f64,
    },
    /// Seeded irregular walls.
    Rough {
        /// Width across.
        width_m: f64,
        /// Height.
        height_m: f64,
        /// Size of the wall's bumps.
        roughness_m: f64,
        /// Seed of the walls (independent of the scenario's noise seed).
        #[serde(default)]
        wall_seed: u64,
    },
    /// A polygon written in the file.
    Polygon {
        /// Closed CCW polygon, metres.
        points_m: Vec<[f64; 2]>,
    },
    /// One of the shipped Koutzi mine sections, by name.
    Koutzi {
        /// Section name, e.g. `koutzi-x+005.5`.
        section: String,
    },
    /// A section of a cross-section JSON file (read by `load_scenario`, relative to the scenario).
    File {
        /// Path of the JSON file.
        file: String,
        /// Section name (default: the first).
        #[serde(default)]
        section: Option<String>,
    },
}

impl TunnelSource {
    /// Builds the tunnel; `read` supplies the text of a named file (only `load` passes one).
    pub(crate) fn build(
        &self,
        read: &dyn Fn(&str) -> Result<String, ScenarioError>,
    ) -> Result<Tunnel, ScenarioError> {
        match self {
            TunnelSource::Rectangle { width_m, height_m } => shapes::rectangle(*width_m, *height_m),
            TunnelSource::Circle {
                diameter_m,
                segments,
            } => shapes::circle(*diameter_m, segments.unwrap_or(64)),
            TunnelSource::Horseshoe { width_m, height_m } => shapes::horseshoe(*width_m, *height_m),
            TunnelSource::Rough {
                width_m,
                height_m,
                roughness_m,
                wall_seed,
            } => shapes::rough(*width_m, *height_m, *roughness_m, *wall_seed),
            TunnelSource::Polygon { points_m } => Tunnel::from_points("polygon", points_m),
            TunnelSource::Koutzi { section } => {
                shapes::from_sections_json(shapes::KOUTZI_JSON, Some(section))
            }
            TunnelSource::File { file, section } => {
                shapes::from_sections_json(&read(file)?, section.as_deref())
            }
        }
    }
}
