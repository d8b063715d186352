//! [`Mine`]: the mine file (TOML, `docs/fleet.md` "The mine file"): a tunnel given as
//! cross-sections at stations along its axis (the shared Koutzi format: a shipped Koutzi section
//! by name, a section of a Koutzi-format JSON file, or points inline), the rule between stations
//! (`nearest`), rock friction, gravity, and the drill sites. [`crate::mine_gen::generate`] makes
//! seeded mines of any length.
//!
//! Pure: the only I/O is reading the files [`Mine::load`] is given (the mine file and the JSON
//! files it names, relative to it).

use std::path::Path;

use serde::{Deserialize, Serialize};
use stinger_plan::{DeployerArm, DrillTarget, PlanError, PlanOutcome, PlanRequest, Section};
use stinger_proto::limits::{MAX_MINE_SECTIONS, MAX_SITES};
use stinger_proto::{RobotSpec, Vec2};
use stinger_sim::input::{InputFileError, MAX_CONFIG_FILE_BYTES, MAX_SECTIONS_FILE_BYTES};

use crate::gate::Gate;
use crate::layout::{Layout, LayoutError, LayoutFile};
use crate::traffic::zones::Drift;

/// Why a mine file was refused; the message names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MineError {
    /// Not TOML, or a field of the wrong type, a missing or unknown field.
    #[error("mine file: {0}")]
    Parse(String),
    /// A field's value is not allowed.
    #[error("mine file: {field}: {reason}")]
    Field {
        /// Dotted name of the field (`sections[2].points_m`).
        field: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// A file was refused or could not be read (not a regular file, too large, not text).
    #[error("mine file: {0}")]
    Input(InputFileError),
}

impl From<LayoutError> for MineError {
    fn from(e: LayoutError) -> Self {
        MineError::Field {
            field: e.field,
            reason: e.reason,
        }
    }
}

fn field(field: impl Into<String>, reason: impl Into<String>) -> MineError {
    MineError::Field {
        field: field.into(),
        reason: reason.into(),
    }
}

/// How the section between two stations is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// The section of the nearest station (the lower one on a tie).
    #[default]
    Nearest,
}

/// Where a section's outline comes from, as the file writes it: exactly one of `koutzi`,
/// `file` (with `section`) or `points_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SectionFile {
    /// Station along the tunnel axis, metres from the portal.
    pub station_m: f64,
    /// A shipped Koutzi section by name (`koutzi-x+061.0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub koutzi: Option<String>,
    /// A JSON file in the shared Koutzi format, relative to the mine file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The section of `file` by name (default its first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub section: Option<String>,
    /// The outline inline: closed, counter-clockwise, metres, floor near y = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points_m: Option<Vec<[f64; 2]>>,
    /// A name for logs (default: the Koutzi or file section's, or `station-{station_m}`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

/// A drill site as the file writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SiteFile {
    /// The site's id (unique in the mine).
    pub id: String,
    /// Station along the tunnel axis, metres.
    pub station_m: f64,
    /// Where the drill points (default: along the body's up axis).
    #[serde(default = "up_axis")]
    // A planner type: its schema is left open (the planner crate derives none).
    #[cfg_attr(feature = "schema", schemars(with = "serde_json::Value"))]
    pub target: DrillTarget,
    /// Hole depth, metres (default 0.1).
    #[serde(default = "default_depth")]
    pub depth_m: f64,
    /// Drill thrust the brace must hold, newtons (default 300).
    #[serde(default = "default_thrust")]
    pub thrust_n: f64,
}

fn up_axis() -> DrillTarget {
    DrillTarget::UpAxis
}
fn default_depth() -> f64 {
    stinger_plan::request::DEFAULT_DEPTH_M
}
fn default_thrust() -> f64 {
    stinger_plan::request::DEFAULT_THRUST_N
}
fn default_mu() -> f64 {
    0.6
}
fn default_gravity() -> [f64; 2] {
    [0.0, -9.81]
}

/// The mine file's top level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct MineFile {
    /// The mine's name.
    pub name: String,
    /// Tunnel length, metres (default: the last station or site plus 5 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_m: Option<f64>,
    /// Where the robots start and charge, metres (default 0).
    #[serde(default)]
    pub depot_station_m: f64,
    /// The rule between stations.
    #[serde(default)]
    pub rule: Rule,
    /// Rock friction coefficient (default 0.6).
    #[serde(default = "default_mu")]
    pub friction_mu: f64,
    /// Gravity in the sections' plane, m/s^2 (default `[0, -9.81]`).
    #[serde(default = "default_gravity")]
    pub gravity_mps2: [f64; 2],
    /// The cross-sections, at least one.
    pub sections: Vec<SectionFile>,
    /// The drift's layout: passing bays, the depot's extent, dead ends (default: the depot
    /// the only bay, both ends dead ends; [`crate::layout`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<LayoutFile>,
    /// The drill sites.
    #[serde(default)]
    pub sites: Vec<SiteFile>,
}

/// One cross-section of the tunnel at a station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct MineSection {
    /// Station, metres.
    pub station_m: f64,
    /// Its name.
    pub name: String,
    /// The outline (closed, counter-clockwise, metres).
    pub points_m: Vec<[f64; 2]>,
}

/// A drill site.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct DrillSite {
    /// Its id.
    pub id: String,
    /// Station, metres.
    pub station_m: f64,
    /// Where the drill points.
    // A planner type: its schema is left open (the planner crate derives none).
    #[cfg_attr(feature = "schema", schemars(with = "serde_json::Value"))]
    pub target: DrillTarget,
    /// Hole depth, metres.
    pub depth_m: f64,
    /// Thrust the brace must hold, newtons.
    pub thrust_n: f64,
}

/// A validated mine: sections sorted by station, sites with unique ids, every value in range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Mine {
    /// The mine's name.
    pub name: String,
    /// Tunnel length, metres (stations lie in `[0, length_m]`).
    pub length_m: f64,
    /// Where the robots start, metres.
    pub depot_station_m: f64,
    /// The rule between stations.
    pub rule: Rule,
    /// Rock friction coefficient.
    pub friction_mu: f64,
    /// Gravity in the sections' plane.
    pub gravity_mps2: [f64; 2],
    /// Sections by increasing station.
    pub sections: Vec<MineSection>,
    /// The drill sites, in file order.
    pub sites: Vec<DrillSite>,
    /// The drift's layout (bays, depot, dead ends).
    pub layout: Layout,
}

/// The longest tunnel a mine file may describe, metres.
pub const MAX_LENGTH_M: f64 = 100_000.0;

fn in_range(name: &str, v: f64, lo: f64, hi: f64) -> Result<(), MineError> {
    stinger_proto::range::within(v, lo, hi)
        .map_err(|allowed| field(name, format!("{v} is out of range; allowed {allowed}")))
}

/// `what` has at most `limit` entries.
fn at_most(what: &str, n: usize, limit: usize) -> Result<(), MineError> {
    if n > limit {
        return Err(field(
            what,
            format!("has {n} entries; the limit is {limit}"),
        ));
    }
    Ok(())
}

/// A file the mine names, bounded ([`stinger_sim::input`]).
fn read_bounded(path: &Path, limit: u64) -> Result<String, MineError> {
    stinger_sim::input::read_bounded(path, limit).map_err(MineError::Input)
}

/// The outline of a named section of a Koutzi-format JSON text.
fn json_section(
    json: &str,
    name: Option<&str>,
    at: &str,
) -> Result<(String, Vec<[f64; 2]>), MineError> {
    let tunnel = stinger_sim::shapes::from_sections_json(json, name)
        .map_err(|e| field(at, e.to_string()))?;
    Ok((tunnel.name().to_string(), tunnel.points_m().to_vec()))
}

impl Mine {
    /// Reads and validates a mine file; `file` entries are read relative to it, each once,
    /// every file bounded ([`stinger_sim::input`]).
    pub fn load(path: &Path) -> Result<Mine, MineError> {
        let text = read_bounded(path, MAX_CONFIG_FILE_BYTES)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let read: std::cell::RefCell<std::collections::HashMap<String, String>> =
            Default::default();
        Mine::from_toml_str(&text, &|f| {
            if let Some(t) = read.borrow().get(f) {
                return Ok(t.clone());
            }
            let t = read_bounded(&dir.join(f), MAX_SECTIONS_FILE_BYTES)?;
            read.borrow_mut().insert(f.to_string(), t.clone());
            Ok(t)
        })
    }

    /// Parses and validates a mine file's text; `read` gives the text of a named JSON file.
    pub fn from_toml_str(
        text: &str,
        read: &dyn Fn(&str) -> Result<String, MineError>,
    ) -> Result<Mine, MineError> {
        let file: MineFile = toml::from_str(text).map_err(|e| MineError::Parse(e.to_string()))?;
        Mine::from_file(file, read)
    }

    /// Validates a parsed mine file.
    pub fn from_file(
        file: MineFile,
        read: &dyn Fn(&str) -> Result<String, MineError>,
    ) -> Result<Mine, MineError> {
        if file.name.trim().is_empty() {
            return Err(field("name", "is empty; give the mine a name"));
        }
        in_range("friction_mu", file.friction_mu, 0.0, 5.0)?;
        in_range("gravity_mps2[0]", file.gravity_mps2[0], -100.0, 100.0)?;
        in_range("gravity_mps2[1]", file.gravity_mps2[1], -100.0, 100.0)?;
        if file.sections.is_empty() {
            return Err(field(
                "sections",
                "is empty; a mine needs at least one section",
            ));
        }
        at_most("sections", file.sections.len(), MAX_MINE_SECTIONS)?;
        at_most("sites", file.sites.len(), MAX_SITES)?;
        let furthest = file
            .sections
            .iter()
            .map(|s| s.station_m)
            .chain(file.sites.iter().map(|s| s.station_m))
            .filter(|s| s.is_finite())
            .fold(file.depot_station_m.max(0.0), f64::max);
        let length_m = file.length_m.unwrap_or(furthest + 5.0);
        in_range("length_m", length_m, 0.0, MAX_LENGTH_M)?;
        in_range("depot_station_m", file.depot_station_m, 0.0, length_m)?;

        let mut sections = Vec::with_capacity(file.sections.len());
        for (i, s) in file.sections.iter().enumerate() {
            let at = |f: &str| format!("sections[{i}].{f}");
            in_range(&at("station_m"), s.station_m, 0.0, length_m)?;
            let given = [s.koutzi.is_some(), s.file.is_some(), s.points_m.is_some()];
            if given.iter().filter(|g| **g).count() != 1 {
                return Err(field(
                    format!("sections[{i}]"),
                    "give exactly one of koutzi, file (with section) or points_m",
                ));
            }
            if s.section.is_some() && s.file.is_none() {
                return Err(field(
                    at("section"),
                    "names a section of `file`, which is absent",
                ));
            }
            let (name, points_m) = if let Some(k) = &s.koutzi {
                json_section(stinger_sim::shapes::KOUTZI_JSON, Some(k), &at("koutzi"))?
            } else if let Some(f) = &s.file {
                json_section(&read(f)?, s.section.as_deref(), &at("file"))?
            } else {
                let pts = s.points_m.clone().unwrap_or_default();
                (format!("station-{}", s.station_m), pts)
            };
            Section::from_pairs(&points_m).map_err(|e| field(at("points_m"), e.to_string()))?;
            sections.push(MineSection {
                station_m: s.station_m,
                name: s.name.clone().unwrap_or(name),
                points_m,
            });
        }
        sections.sort_by(|a, b| a.station_m.total_cmp(&b.station_m));
        if let Some(w) = sections
            .windows(2)
            .find(|w| w[0].station_m == w[1].station_m)
        {
            return Err(field(
                "sections",
                format!(
                    "two sections at station {} m; stations must differ",
                    w[0].station_m
                ),
            ));
        }

        let mut sites: Vec<DrillSite> = Vec::with_capacity(file.sites.len());
        for (i, s) in file.sites.iter().enumerate() {
            let at = |f: &str| format!("sites[{i}].{f}");
            stinger_proto::keys::validate_id(&s.id).map_err(|e| field(at("id"), e.to_string()))?;
            if sites.iter().any(|t| t.id == s.id) {
                return Err(field(
                    at("id"),
                    format!("{:?} is used by another site", s.id),
                ));
            }
            in_range(&at("station_m"), s.station_m, 0.0, length_m)?;
            in_range(&at("depth_m"), s.depth_m, 0.0, 1.0)?;
            in_range(&at("thrust_n"), s.thrust_n, 0.0, 1.0e5)?;
            if let DrillTarget::RockPoint { point_m } = s.target {
                in_range(&at("target.point_m[0]"), point_m[0], -1.0e3, 1.0e3)?;
                in_range(&at("target.point_m[1]"), point_m[1], -1.0e3, 1.0e3)?;
            }
            sites.push(DrillSite {
                id: s.id.clone(),
                station_m: s.station_m,
                target: s.target,
                depth_m: s.depth_m,
                thrust_n: s.thrust_n,
            });
        }
        let layout = match &file.layout {
            Some(l) => Layout::from_file(l, file.depot_station_m, length_m)?,
            None => Layout::default_for(file.depot_station_m, length_m),
        };
        let mine = Mine {
            layout,
            name: file.name,
            length_m,
            depot_station_m: file.depot_station_m,
            rule: file.rule,
            friction_mu: file.friction_mu,
            gravity_mps2: file.gravity_mps2,
            sections,
            sites,
        };
        // A gate's zones are the drift's, known once the layout is.
        crate::gate::resolve(&mine.layout.gates, &mine.drift())?;
        Ok(mine)
    }

    /// The drift as traffic sees it: the layout's refuges and the zones between them.
    pub fn drift(&self) -> Drift {
        Drift::new(&self.layout, self.length_m, self.depot_station_m)
    }

    /// The gates with their zones (`[[layout.gates]]`; checked on load).
    pub fn gates(&self) -> Vec<Gate> {
        crate::gate::resolve(&self.layout.gates, &self.drift()).unwrap_or_default()
    }

    /// The section at `station_m` by the mine's rule (nearest station; the lower on a tie).
    pub fn section_at(&self, station_m: f64) -> &MineSection {
        match self.rule {
            Rule::Nearest => {
                // Sections are sorted and never empty: the first whose station is past the
                // point, or its predecessor, is the nearest.
                let after = self
                    .sections
                    .partition_point(|s| s.station_m < station_m)
                    .min(self.sections.len() - 1);
                let before = after.saturating_sub(1);
                let (a, b) = (&self.sections[before], &self.sections[after]);
                if (station_m - a.station_m).abs() <= (b.station_m - station_m).abs() {
                    a
                } else {
                    b
                }
            }
        }
    }

    /// The site with id `id`.
    pub fn site(&self, id: &str) -> Option<&DrillSite> {
        self.sites.iter().find(|s| s.id == id)
    }

    /// The ids of every site, in file order (for messages).
    pub fn site_ids(&self) -> Vec<&str> {
        self.sites.iter().map(|s| s.id.as_str()).collect()
    }

    /// The planner's request for a site: its section, the mine's gravity and friction, the
    /// site's drill target, depth and thrust, the planner's default hold region.
    pub fn plan_request(
        &self,
        site: &DrillSite,
        spec: &RobotSpec,
    ) -> Result<PlanRequest, PlanError> {
        let section = Section::from_pairs(&self.section_at(site.station_m).points_m)?;
        let mut req = PlanRequest::new(spec.clone(), section);
        req.gravity_mps2 = Vec2::new(self.gravity_mps2[0], self.gravity_mps2[1]);
        req.mu = self.friction_mu;
        req.drill = site.target;
        req.depth_m = site.depth_m;
        req.thrust_n = site.thrust_n;
        Ok(req)
    }

    /// Plans a site with the planner's default grid and the default deployer arm.
    pub fn plan_site(&self, site: &DrillSite, spec: &RobotSpec) -> Result<PlanOutcome, PlanError> {
        self.plan_site_with(site, spec, &DeployerArm::default())
    }

    /// Plans a site with the planner's default grid, held by `arm`.
    pub fn plan_site_with(
        &self,
        site: &DrillSite,
        spec: &RobotSpec,
        arm: &DeployerArm,
    ) -> Result<PlanOutcome, PlanError> {
        let mut req = self.plan_request(site, spec)?;
        req.set_arm(*arm);
        stinger_plan::plan(&req)
    }

    /// A digest of the mine's contents (its file written back, sections inline, as JSON:
    /// CRC-64/ECMA-182 in hex): two programs agree on a mine when their digests do, wherever
    /// each read it from.
    pub fn digest(&self) -> String {
        const CRC64: crc::Crc<u64> = crc::Crc::<u64>::new(&crc::CRC_64_ECMA_182);
        let json = serde_json::to_vec(&self.to_file()).unwrap_or_default();
        format!("{:016x}", CRC64.checksum(&json))
    }

    /// The mine written back as a mine file (sections inline), e.g. for a generated mine.
    pub fn to_file(&self) -> MineFile {
        // The default layout is not written: a mine without one keeps its file and digest.
        let layout = (self.layout != Layout::default_for(self.depot_station_m, self.length_m))
            .then(|| self.layout.to_file());
        MineFile {
            layout,
            name: self.name.clone(),
            length_m: Some(self.length_m),
            depot_station_m: self.depot_station_m,
            rule: self.rule,
            friction_mu: self.friction_mu,
            gravity_mps2: self.gravity_mps2,
            sections: self
                .sections
                .iter()
                .map(|s| SectionFile {
                    station_m: s.station_m,
                    koutzi: None,
                    file: None,
                    section: None,
                    points_m: Some(s.points_m.clone()),
                    name: Some(s.name.clone()),
                })
                .collect(),
            sites: self
                .sites
                .iter()
                .map(|s| SiteFile {
                    id: s.id.clone(),
                    station_m: s.station_m,
                    target: s.target,
                    depth_m: s.depth_m,
                    thrust_n: s.thrust_n,
                })
                .collect(),
        }
    }
}

/// The sample mine shipped with the project (`fleet/mines/koutzi-sample.toml`): the six Koutzi
/// sections at their stations, five sites (three the planner braces, two it refuses).
pub const KOUTZI_SAMPLE_TOML: &str = include_str!("../mines/koutzi-sample.toml");

/// The shipped sample mine, parsed.
pub fn koutzi_sample() -> Result<Mine, MineError> {
    Mine::from_toml_str(KOUTZI_SAMPLE_TOML, &|f| {
        Err(MineError::Input(InputFileError::Io {
            path: f.to_string(),
            reason: "the sample mine reads no files".into(),
        }))
    })
}
