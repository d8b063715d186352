//! The crate's only file I/O: reading a scenario file and the tunnel JSON it names (relative to
//! the scenario file). The stepping core never touches files.

use std::path::Path;

use crate::error::ScenarioError;
use crate::scenario::Scenario;

fn read(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

/// Reads a scenario TOML file; a `tunnel.file` in it is read relative to the file's folder.
pub fn load_scenario(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = read(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    Scenario::from_toml_with(&text, &|f| read(&dir.join(f)))
}

/// Reads one section of a cross-section JSON file (the first when `section` is `None`).
pub fn load_tunnel(path: &Path, section: Option<&str>) -> Result<crate::Tunnel, ScenarioError> {
    crate::shapes::from_sections_json(&read(path)?, section)
}
