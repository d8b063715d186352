//! Reading a scenario file and the tunnel JSON it names (relative to the scenario file; both
//! bounded by [`crate::input`]), and [`resolve_scenario`], the one lookup of a scenario every program's
//! `--scenario` goes through. The stepping core never touches files.

use std::path::Path;

use crate::error::ScenarioError;
use crate::input::{MAX_CONFIG_FILE_BYTES, MAX_SECTIONS_FILE_BYTES};
use crate::scenario::Scenario;

/// A scenario file or the section file it names, bounded by [`crate::input`].
fn read(path: &Path, limit: u64) -> Result<String, ScenarioError> {
    Ok(crate::input::read_bounded(path, limit)?)
}

/// Reads a scenario TOML file; a `tunnel.file` in it is read relative to the file's folder.
pub fn load_scenario(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = read(path, MAX_CONFIG_FILE_BYTES)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    Scenario::from_toml_with(&text, &|f| read(&dir.join(f), MAX_SECTIONS_FILE_BYTES))
}

/// Reads one section of a cross-section JSON file (the first when `section` is `None`).
pub fn load_tunnel(path: &Path, section: Option<&str>) -> Result<crate::Tunnel, ScenarioError> {
    crate::shapes::from_sections_json(&read(path, MAX_SECTIONS_FILE_BYTES)?, section)
}

/// The built-in scenario a program runs when none is named.
pub const DEFAULT_SCENARIO: &str = "paper";

/// The scenario a `--scenario` value names: an existing file wins (so a file called `paper` in
/// the working folder is read, not shadowed), else a built-in name, else an error that lists the
/// built-ins and says there is no such file.
pub fn resolve_scenario(name_or_path: &str) -> Result<Scenario, ScenarioError> {
    let path = Path::new(name_or_path);
    if path.is_file() {
        return load_scenario(path);
    }
    Scenario::builtin(name_or_path).map_err(|e| match e {
        ScenarioError::UnknownName { value, known, .. } => {
            ScenarioError::NotFound { name: value, known }
        }
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_wins_over_a_builtin_name_and_misses_name_both() {
        let dir = std::env::temp_dir().join(format!("stinger-resolve-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let paper = Scenario::builtin("paper").unwrap();
        let mut text = paper.to_toml_string().unwrap();
        text = text.replacen("name = \"paper\"", "name = \"from-file\"", 1);
        let file = dir.join("circle");
        std::fs::write(&file, text).unwrap();
        let from_file = resolve_scenario(file.to_str().unwrap()).unwrap();
        assert_eq!(from_file.name, "from-file");
        assert_eq!(resolve_scenario("circle").unwrap().name, "circle");
        assert_eq!(resolve_scenario(DEFAULT_SCENARIO).unwrap().name, "paper");
        let missing = dir.join("nope.toml");
        let e = resolve_scenario(missing.to_str().unwrap()).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("nope.toml"), "{text}");
        assert!(text.contains("no such file"), "{text}");
        assert!(
            text.contains("paper") && text.contains("horseshoe"),
            "{text}"
        );
        // A directory is not a scenario file.
        assert!(matches!(
            resolve_scenario(dir.to_str().unwrap()),
            Err(ScenarioError::NotFound { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
