//! The Python interpreter of the Python script tests (`examples/*.py`, eclipse-zenoh + msgpack
//! from PyPI; `mcap`, the independent reader of recordings): `$STINGER_PYTHON` when set (`.ci/run` makes that venv), else a virtual
//! environment made under the target directory (reused by later runs). In CI (`CI` set) a
//! missing python3, venv or package index fails the tests with the reason; on a person's machine
//! they say why and skip.

use std::path::{Path, PathBuf};
use std::process::Command;

/// What the script needs; `.ci/run` installs the same list (keep them together).
pub const PACKAGES: [&str; 3] = ["eclipse-zenoh==1.10.2", "msgpack", "mcap==1.6.0"];
/// The interpreter to use, set by `.ci/run`.
pub const PYTHON_ENV: &str = "STINGER_PYTHON";

/// True under a CI runner (`CI` set to anything but empty, `0` or `false`).
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !matches!(v.trim(), "" | "0" | "false"))
}

/// Checks that an interpreter can import what the script needs.
fn can_import(python: &Path) -> Result<PathBuf, String> {
    let out = Command::new(python)
        .args(["-c", "import zenoh, msgpack, mcap"])
        .output()
        .map_err(|e| format!("{} does not run ({e})", python.display()))?;
    if !out.status.success() {
        return Err(format!(
            "{} cannot import zenoh, msgpack and mcap: {}",
            python.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(python.to_path_buf())
}

/// A venv with the packages under the target directory, or why there is none.
fn own_venv() -> Result<PathBuf, String> {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"));
    let dir = target.join("py-venv");
    let python = dir.join("bin/python");
    let ready = dir.join(".installed");
    let wanted = PACKAGES.join(" ");
    let installed = std::fs::read_to_string(&ready).unwrap_or_default();
    if installed.trim() == wanted && python.exists() {
        return Ok(python);
    }
    let made = Command::new("python3")
        .args(["-m", "venv"])
        .arg(&dir)
        .status()
        .map_err(|e| format!("no python3 ({e})"))?;
    if !made.success() {
        return Err("python3 -m venv failed (is python3-venv installed?)".into());
    }
    let pip = Command::new(&python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
        ])
        .args(PACKAGES)
        .status()
        .map_err(|e| format!("pip did not run ({e})"))?;
    if !pip.success() {
        return Err(format!("pip install {wanted} failed (no package index?)"));
    }
    std::fs::write(&ready, wanted + "\n").map_err(|e| e.to_string())?;
    Ok(python)
}

/// The interpreter: the one CI set up, else our own venv.
pub fn python() -> Result<PathBuf, String> {
    match std::env::var_os(PYTHON_ENV) {
        Some(p) => can_import(Path::new(&p)).map_err(|e| format!("{PYTHON_ENV}: {e}")),
        None => own_venv().and_then(|p| can_import(&p)),
    }
}

/// What PyPI's `mcap` package (an independent reader of what `stinger-record` writes,
/// `tests/scripts/read_mcap.py`) reads of `file` with `python`: the channels by topic, each with
/// its schema, counts and (topics not ending in one of `skip`) every message's log time and
/// JSON data.
pub fn read_mcap(
    python: &Path,
    file: &Path,
    skip: &[&str],
) -> Result<serde_json::Map<String, serde_json::Value>, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/read_mcap.py");
    let out = Command::new(python)
        .arg(script)
        .arg(file)
        .arg("--data")
        .arg(format!("--skip={}", skip.join(",")))
        .output()
        .map_err(|e| format!("python did not run: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "read_mcap.py {}: {}",
            file.display(),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("read_mcap.py printed no JSON: {e}"))?;
    v["channels"]
        .as_object()
        .cloned()
        .ok_or_else(|| "read_mcap.py printed no channels".to_string())
}

/// The interpreter for a test named `test`: `None` (after saying why) where it cannot run
/// here; in CI a missing interpreter fails the test instead.
pub fn python_or_skip(test: &str) -> Option<PathBuf> {
    match python() {
        Ok(p) => Some(p),
        Err(why) if in_ci() => panic!("{test} cannot run in CI: {why}"),
        Err(why) => {
            eprintln!("SKIP {test} (not in CI): {why}");
            None
        }
    }
}
