//! The campaign file (TOML, `docs/fleet.md` "The campaign file"): which mine, which sites, which
//! robots, which rules; and its validation against the mine's sites into a [`Campaign`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use stinger_plan::DeployerArm;
use stinger_proto::keys::{validate_id, validate_namespace};
use stinger_proto::limits::{MAX_ROBOTS_PER_ROLE, MAX_SITES};

use super::error::invalid;
pub use super::error::CampaignError;

/// Which of the mine's sites to drill.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(untagged)]
pub enum SiteSelection {
    /// `"all"`: every site of the mine, in the mine's order.
    Word(String),
    /// These sites, in this order.
    List(Vec<String>),
}

impl Default for SiteSelection {
    fn default() -> Self {
        SiteSelection::Word("all".into())
    }
}

/// Which Stinger drills which site.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(untagged)]
pub enum AssignRule {
    /// `"auto"`: a free Stinger takes the nearest undrilled site.
    Word(String),
    /// `{ s1 = ["A", "C"], s2 = ["B"] }`: each Stinger drills its sites in this order.
    Explicit(BTreeMap<String, Vec<String>>),
}

impl Default for AssignRule {
    fn default() -> Self {
        AssignRule::Word("auto".into())
    }
}

/// The robots the campaign drives, by id.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct RobotIds {
    /// Stinger agents (at least one).
    pub stingers: Vec<String>,
    /// Deployment robots (at least one).
    pub deployers: Vec<String>,
    /// Support robots (none or more; they serve needs on their own).
    pub support: Vec<String>,
    /// The arm of a deployment robot, by its id (`[robots.arms.d1]`, the fields of
    /// `stinger_plan::DeployerArm`, each absent one the default's); a deployer not named has
    /// the default arm. A simulated fleet starts each deployer with its arm; a campaign
    /// against a running fleet refuses a deployer whose status reports another.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    // A planner type: its schema is left open (the planner crate derives none).
    #[cfg_attr(feature = "schema", schemars(with = "serde_json::Value"))]
    pub arms: BTreeMap<String, DeployerArm>,
}

impl RobotIds {
    /// The arm deployer `id` plans with in this campaign.
    pub fn arm_of(&self, id: &str) -> DeployerArm {
        self.arms.get(id).copied().unwrap_or_default()
    }
}

/// The campaign's rules.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Rules {
    /// `"auto"` or an explicit `stinger -> sites` table.
    pub assign: AssignRule,
    /// The deployment and support robots hold the lane zones they drive through
    /// (`docs/fleet.md`, "Zone leases"): `stingerctl fleet` starts them with `--reserve-zones`;
    /// default false.
    pub reserve_zones: bool,
}

/// The hole drilled at every site, where the campaign overrides the mine's own figures.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct DrillSpec {
    /// Hole depth, millimetres (0 < depth <= 300); absent: each site's own.
    pub depth_mm: Option<f64>,
    /// Axial thrust asked, newtons (0 < thrust <= 5000); absent: each site's own. The campaign
    /// holds it under the plan's thrust capacity.
    pub thrust_n: Option<f64>,
    /// A pattern of holes drilled at every site from one brace: each hole's alignment from the
    /// body's up axis, degrees, positive towards the left (1 to [`MAX_HOLES`] holes, each within
    /// +-[`MAX_HOLE_ALIGN_DEG`]); absent: one hole on the up axis. The planner checks each from
    /// the brace it planned; a hole it refuses is not drilled (the report says why).
    pub holes_deg: Option<Vec<f64>>,
}

/// Most holes a site's pattern may ask for.
pub use crate::deployer::wire::MAX_HOLES;
/// Largest hole alignment a campaign may ask, degrees: the paper's drill's range (each
/// Stinger's planner checks its own).
pub const MAX_HOLE_ALIGN_DEG: f64 = 30.0;

/// The campaign file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    /// A name for reports.
    #[serde(default = "default_name")]
    pub name: String,
    /// The mine file, relative to the campaign file.
    pub mine: PathBuf,
    /// `"all"` or a list of site ids.
    #[serde(default)]
    pub sites: SiteSelection,
    /// The fleet namespace.
    #[serde(default = "default_namespace")]
    pub namespace: String,
    /// The robots.
    pub robots: RobotIds,
    /// The rules.
    #[serde(default)]
    pub rules: Rules,
    /// The hole.
    #[serde(default)]
    pub drill: DrillSpec,
    /// How many times faster than real time the simulated fleet runs (`stingerctl fleet`; a
    /// campaign against a running fleet takes the fleet's own). 0.01 to 1000.
    #[serde(default = "default_time_scale")]
    pub time_scale: f64,
    /// Seconds of the robot's own clock (its status' `time_s`) one goal of a site may take
    /// before the site is failed as timed out (`stinger_campaign::deadline`).
    #[serde(default = "default_site_timeout_s")]
    pub site_timeout_s: f64,
}

fn default_name() -> String {
    "campaign".into()
}
fn default_namespace() -> String {
    stinger_proto::keys::DEFAULT_NAMESPACE.into()
}
fn default_time_scale() -> f64 {
    50.0
}
fn default_site_timeout_s() -> f64 {
    1800.0
}

/// A drill site as the campaign needs it from the mine: its id, where it is, the hole.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SiteRef {
    /// The site's id.
    pub id: String,
    /// Where along the tunnel it is, metres.
    pub station_m: f64,
    /// Hole depth, metres (the mine's, or the campaign's override).
    pub depth_m: f64,
    /// Drill thrust, newtons (the mine's, or the campaign's override).
    pub thrust_n: f64,
    /// The pattern's holes, their alignments in radians (the campaign's `drill.holes_deg`);
    /// empty: one hole on the up axis.
    #[serde(default)]
    pub holes_rad: Vec<f64>,
}

/// How the sites are shared out, validated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "mode", content = "sites")]
pub enum Assignment {
    /// A free Stinger takes the nearest undrilled site.
    Auto,
    /// Each Stinger drills these sites, in this order.
    Explicit(BTreeMap<String, Vec<String>>),
}

/// A campaign checked against its mine: every name known, every site drilled by one Stinger.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Campaign {
    /// The name.
    pub name: String,
    /// The mine file, resolved against the campaign file's folder.
    pub mine: PathBuf,
    /// The fleet namespace.
    pub namespace: String,
    /// The sites to drill, in the order given (or the mine's).
    pub sites: Vec<SiteRef>,
    /// The robots.
    pub robots: RobotIds,
    /// How the sites are shared out.
    pub assignment: Assignment,
    /// The hole.
    pub drill: DrillSpec,
    /// The time scale of a simulated fleet.
    pub time_scale: f64,
    /// The longest one goal of a site may take, seconds of the robot's own clock.
    pub site_timeout_s: f64,
    /// The digest of the mine it was checked against ([`crate::mine::Mine::digest`]), where
    /// it was: the campaign refuses a deployer whose mine has another.
    pub mine_digest: Option<String>,
    /// The mine's drift (its zones and refuges), where it was checked against one: the
    /// report's robot tracks name their places by it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift: Option<crate::traffic::zones::Drift>,
    /// The deployment and support robots reserve their lane zones (`rules.reserve_zones`).
    #[serde(default)]
    pub reserve_zones: bool,
}

impl CampaignFile {
    /// Parses TOML text (`path` is only for messages).
    pub fn from_toml_str(text: &str, path: &str) -> Result<Self, CampaignError> {
        toml::from_str(text).map_err(|e| CampaignError::File {
            path: path.into(),
            detail: e.to_string(),
        })
    }

    /// Reads (a regular file, at most `MAX_CONFIG_FILE_BYTES`) and parses a file.
    pub fn from_file(path: &Path) -> Result<Self, CampaignError> {
        let shown = path.display().to_string();
        let text =
            stinger_sim::input::read_bounded(path, stinger_sim::input::MAX_CONFIG_FILE_BYTES)
                .map_err(|e| CampaignError::File {
                    path: shown.clone(),
                    detail: e.to_string(),
                })?;
        Self::from_toml_str(&text, &shown)
    }

    /// The mine file's path, relative to the folder of the campaign file at `file`.
    pub fn mine_path(&self, file: &Path) -> PathBuf {
        match file.parent() {
            Some(dir) if self.mine.is_relative() => dir.join(&self.mine),
            _ => self.mine.clone(),
        }
    }

    /// The robots' ids: at least one Stinger and one deployer, each id valid and once, at most
    /// `MAX_ROBOTS_PER_ROLE` a role, and the deployers' arms.
    fn check_robots(&self) -> Result<(), CampaignError> {
        let r = &self.robots;
        if r.stingers.is_empty() {
            return Err(invalid("robots.stingers", "[]", "at least one Stinger id"));
        }
        if r.deployers.is_empty() {
            return Err(invalid(
                "robots.deployers",
                "[]",
                "at least one deployment robot id",
            ));
        }
        let mut seen = BTreeSet::new();
        for (field, ids) in [
            ("robots.stingers", &r.stingers),
            ("robots.deployers", &r.deployers),
            ("robots.support", &r.support),
        ] {
            if ids.len() > MAX_ROBOTS_PER_ROLE {
                return Err(invalid(
                    field,
                    format!("{} ids", ids.len()),
                    format!("at most {MAX_ROBOTS_PER_ROLE}"),
                ));
            }
            for id in ids {
                validate_id(id).map_err(|e| invalid(field, id, e.to_string()))?;
                if !seen.insert((field, id.clone())) {
                    return Err(invalid(field, id, "each id once"));
                }
            }
        }
        super::arms::check(&r.arms, &r.deployers)?;
        Ok(())
    }

    /// The numbers: the drill's overrides, the time scale and time-out, the holes' pattern.
    fn check_numbers(&self) -> Result<(), CampaignError> {
        let overrides = [
            ("drill.depth_mm", self.drill.depth_mm, 0.0, 300.0),
            ("drill.thrust_n", self.drill.thrust_n, 0.0, 5000.0),
        ];
        for (field, value, lo, hi) in overrides
            .into_iter()
            .filter_map(|(f, v, lo, hi)| v.map(|v| (f, v, lo, hi)))
            .chain([
                ("time_scale", self.time_scale, 0.01, 1000.0),
                ("site_timeout_s", self.site_timeout_s, 0.0, 1.0e6),
            ])
        {
            if !(value.is_finite() && value > lo && value <= hi) {
                return Err(invalid(
                    field,
                    value.to_string(),
                    format!("allowed ({lo}, {hi}]"),
                ));
            }
        }
        if let Some(holes) = &self.drill.holes_deg {
            if holes.is_empty() || holes.len() > MAX_HOLES {
                return Err(invalid(
                    "drill.holes_deg",
                    format!("{} holes", holes.len()),
                    format!("allowed 1 to {MAX_HOLES} holes"),
                ));
            }
            for (i, a) in holes.iter().enumerate() {
                if !(a.is_finite() && a.abs() <= MAX_HOLE_ALIGN_DEG) {
                    return Err(invalid(
                        format!("drill.holes_deg[{i}]"),
                        a.to_string(),
                        format!("allowed -{MAX_HOLE_ALIGN_DEG} ..= {MAX_HOLE_ALIGN_DEG}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The sites chosen, in order, each with the campaign's hole.
    fn chosen_sites(&self, mine_sites: &[SiteRef]) -> Result<Vec<SiteRef>, CampaignError> {
        let known: Vec<&str> = mine_sites.iter().map(|s| s.id.as_str()).collect();
        let find = |field: &str, id: &str| -> Result<SiteRef, CampaignError> {
            mine_sites
                .iter()
                .find(|s| s.id == id)
                .cloned()
                .ok_or_else(|| {
                    invalid(
                        field,
                        id,
                        format!("a site of the mine: {}", known.join(", ")),
                    )
                })
        };
        let drill = self.drill.clone();
        let holes_rad: Vec<f64> = drill
            .holes_deg
            .iter()
            .flatten()
            .map(|d| d.to_radians())
            .collect();
        let with_drill = |mut s: SiteRef| {
            s.holes_rad = holes_rad.clone();
            if let Some(d) = drill.depth_mm {
                s.depth_m = d / 1000.0;
            }
            if let Some(t) = drill.thrust_n {
                s.thrust_n = t;
            }
            s
        };
        let sites: Vec<SiteRef> = match &self.sites {
            SiteSelection::Word(w) if w == "all" => {
                mine_sites.iter().cloned().map(with_drill).collect()
            }
            SiteSelection::Word(w) => {
                return Err(invalid("sites", w, "\"all\" or a list of site ids"))
            }
            SiteSelection::List(ids) if ids.len() > MAX_SITES => {
                return Err(invalid(
                    "sites",
                    format!("{} ids", ids.len()),
                    format!("at most {MAX_SITES}"),
                ))
            }
            SiteSelection::List(ids) => {
                let mut out = Vec::new();
                for id in ids {
                    if out.iter().any(|s: &SiteRef| &s.id == id) {
                        return Err(invalid("sites", id, "each site once"));
                    }
                    out.push(with_drill(find("sites", id)?));
                }
                out
            }
        };
        if sites.is_empty() {
            return Err(invalid("sites", "[]", "at least one site"));
        }
        Ok(sites)
    }

    /// Which Stinger drills which of `sites`.
    fn assignment(&self, sites: &[SiteRef]) -> Result<Assignment, CampaignError> {
        let r = &self.robots;
        Ok(match &self.rules.assign {
            AssignRule::Word(w) if w == "auto" => Assignment::Auto,
            AssignRule::Word(w) => {
                return Err(invalid(
                    "rules.assign",
                    w,
                    "\"auto\" or a table of stinger = [sites]",
                ))
            }
            AssignRule::Explicit(table) => {
                let mut owner: BTreeMap<&str, &str> = BTreeMap::new();
                for (stinger, list) in table {
                    let field = format!("rules.assign.{stinger}");
                    if !r.stingers.contains(stinger) {
                        return Err(invalid(
                            field,
                            stinger,
                            format!("a Stinger of robots.stingers: {}", r.stingers.join(", ")),
                        ));
                    }
                    for site in list {
                        if !sites.iter().any(|s| &s.id == site) {
                            let chosen: Vec<&str> = sites.iter().map(|s| s.id.as_str()).collect();
                            return Err(invalid(
                                field,
                                site,
                                format!("a site of the campaign: {}", chosen.join(", ")),
                            ));
                        }
                        if let Some(other) = owner.insert(site, stinger) {
                            return Err(invalid(
                                field,
                                site,
                                format!("one Stinger per site (already {other}'s)"),
                            ));
                        }
                    }
                }
                if let Some(lone) = sites.iter().find(|s| !owner.contains_key(s.id.as_str())) {
                    return Err(invalid(
                        "rules.assign",
                        &lone.id,
                        "every site of the campaign given to a Stinger (or assign = \"auto\")",
                    ));
                }
                Assignment::Explicit(table.clone())
            }
        })
    }

    /// Checks the file against the mine's sites (`mine_sites`, in the mine's order) and resolves
    /// the mine's path against `file`'s folder.
    pub fn resolve(&self, file: &Path, mine_sites: &[SiteRef]) -> Result<Campaign, CampaignError> {
        validate_namespace(&self.namespace)
            .map_err(|e| invalid("namespace", &self.namespace, e.to_string()))?;
        self.check_robots()?;
        self.check_numbers()?;
        let sites = self.chosen_sites(mine_sites)?;
        let assignment = self.assignment(&sites)?;
        let r = &self.robots;
        Ok(Campaign {
            name: self.name.clone(),
            mine: self.mine_path(file),
            namespace: self.namespace.clone(),
            sites,
            robots: r.clone(),
            assignment,
            drill: self.drill.clone(),
            time_scale: self.time_scale,
            site_timeout_s: self.site_timeout_s,
            mine_digest: None,
            drift: None,
            reserve_zones: self.rules.reserve_zones,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests;
