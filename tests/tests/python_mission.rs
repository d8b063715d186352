//! The Python mission script (`examples/mission.py`, eclipse-zenoh + msgpack from PyPI) braces
//! and drills a spawned agent. The interpreter is `$STINGER_PYTHON` when set (`.ci/run` makes
//! that venv), else a virtual environment the test makes itself under the target directory
//! (reused by later runs). In CI (`CI` set) a missing python3, venv or package index fails the
//! test with the reason, so CI cannot be green with the Python path never run; on a person's
//! machine the test says why and skips.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use stinger_tests::{agent_args, fleet, free_port, loopback, SpawnedAgent};

const AGENT: &str = env!("CARGO_BIN_EXE_stinger-agent-under-test");
/// What the script needs; `.ci/run` installs the same list (keep them together).
const PACKAGES: [&str; 2] = ["eclipse-zenoh==1.10.2", "msgpack"];
/// The interpreter to use, set by `.ci/run`.
const PYTHON_ENV: &str = "STINGER_PYTHON";

/// True under a CI runner (`CI` set to anything but empty, `0` or `false`).
fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !matches!(v.trim(), "" | "0" | "false"))
}

/// Checks that an interpreter can import what the script needs.
fn can_import(python: &Path) -> Result<PathBuf, String> {
    let out = Command::new(python)
        .args(["-c", "import zenoh, msgpack"])
        .output()
        .map_err(|e| format!("{} does not run ({e})", python.display()))?;
    if !out.status.success() {
        return Err(format!(
            "{} cannot import zenoh and msgpack: {}",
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
fn python() -> Result<PathBuf, String> {
    match std::env::var_os(PYTHON_ENV) {
        Some(p) => can_import(Path::new(&p)).map_err(|e| format!("{PYTHON_ENV}: {e}")),
        None => own_venv().and_then(|p| can_import(&p)),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_script_braces_and_drills() {
    let python = match python() {
        Ok(p) => p,
        Err(why) if in_ci() => panic!("python_mission cannot run in CI: {why}"),
        Err(why) => return eprintln!("SKIP python_mission (not in CI): {why}"),
    };
    let port = free_port();
    let _agent = SpawnedAgent::spawn(AGENT, &agent_args("py1", port)).unwrap();
    // The script waits for the robot itself; wait here too so a slow start is not its failure.
    let fleet = fleet(&[port]).await.unwrap();
    fleet
        .wait_for_robot("py1", Duration::from_secs(10))
        .await
        .unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/mission.py");
    let out = tokio::task::spawn_blocking(move || {
        Command::new(python)
            .arg(script)
            .args([
                "--id",
                "py1",
                "--connect",
                &loopback(port),
                "--timeout-s",
                "60",
            ])
            .output()
    })
    .await
    .unwrap()
    .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "script failed:\n{stdout}\n{stderr}");
    assert!(stdout.contains("brace: goal 1 succeeded"), "{stdout}");
    // The brace ends once the holder has handed the load over (docs/bracing.md).
    assert!(stdout.contains("handing_over -> braced"), "{stdout}");
    let drill = stdout
        .lines()
        .find(|l| l.starts_with("drill: goal 2"))
        .unwrap_or_default();
    assert!(
        drill.contains("succeeded") || drill.contains("halted"),
        "{stdout}"
    );
    assert!(stdout.contains("result: phase braced"), "{stdout}");
}
