//! The Python mission script (`examples/mission.py`, eclipse-zenoh + msgpack from PyPI) braces
//! and drills a spawned agent. The interpreter is `$STINGER_PYTHON` when set (`.ci/run` makes
//! that venv), else a virtual environment the test makes itself under the target directory
//! (reused by later runs). In CI (`CI` set) a missing python3, venv or package index fails the
//! test with the reason, so CI cannot be green with the Python path never run; on a person's
//! machine the test says why and skips.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use stinger_tests::python::{in_ci, python};
use stinger_tests::{agent_args, fleet, free_port, loopback, SpawnedAgent};

const AGENT: &str = env!("CARGO_BIN_EXE_stinger-agent-under-test");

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
