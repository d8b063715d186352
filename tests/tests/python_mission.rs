//! The Python mission script (`examples/mission.py`, eclipse-zenoh + msgpack from PyPI) braces
//! and drills a spawned agent. The test makes its own virtual environment (kept under the
//! target directory, reused by later runs); without python3, venv or the package index it
//! prints why it skips instead of failing.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use stinger_tests::{agent_args, fleet, free_port, loopback, SpawnedAgent};

const AGENT: &str = env!("CARGO_BIN_EXE_stinger-agent-under-test");
const PACKAGES: [&str; 2] = ["eclipse-zenoh==1.10.2", "msgpack"];

fn skip(why: &str) {
    eprintln!("SKIP python_mission: {why}");
}

/// A venv with the packages, or why there is none.
fn venv() -> Result<PathBuf, String> {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"));
    let dir = target.join("py-venv-zenoh-1.10.2");
    let python = dir.join("bin/python");
    let ready = dir.join(".installed");
    if ready.exists() && python.exists() {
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
        return Err(format!(
            "pip install {} failed (no package index?)",
            PACKAGES.join(" ")
        ));
    }
    std::fs::write(&ready, PACKAGES.join("\n")).map_err(|e| e.to_string())?;
    Ok(python)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_script_braces_and_drills() {
    let python = match venv() {
        Ok(p) => p,
        Err(why) => return skip(&why),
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
