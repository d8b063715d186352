//! The Python mission script (`examples/mission.py`, eclipse-zenoh + msgpack from PyPI) braces
//! and drills a spawned agent. The interpreter is `$STINGER_PYTHON` when set (`.ci/run` makes
//! that venv), else a virtual environment the test makes itself under the target directory
//! (reused by later runs). In CI (`CI` set) a missing python3, venv or package index fails the
//! test with the reason, so CI cannot be green with the Python path never run; on a person's
//! machine the test says why and skips. The second test runs the script in secure mode.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use stinger_tests::python::{in_ci, python};
use stinger_tests::secure::{secure_loopback, SecureFleet};
use stinger_tests::{agent_args, fleet, free_port, loopback, SpawnedAgent};

const AGENT: &str = env!("CARGO_BIN_EXE_stinger-agent-under-test");

/// Runs `examples/mission.py` with `args` to its end; its stdout, after checking that it
/// braced (the holder handed the load over), drilled and ended braced.
async fn run_mission_script(python: std::path::PathBuf, args: Vec<String>) -> String {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/mission.py");
    let out = tokio::task::spawn_blocking(move || {
        Command::new(python)
            .arg(script)
            .args(args)
            .args(["--timeout-s", "60"])
            .output()
    })
    .await
    .unwrap()
    .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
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
    stdout
}

/// The interpreter, or why there is none (a failure in CI, a skip elsewhere: `None`).
fn python_or_skip(test: &str) -> Option<std::path::PathBuf> {
    match python() {
        Ok(p) => Some(p),
        Err(why) if in_ci() => panic!("{test} cannot run in CI: {why}"),
        Err(why) => {
            eprintln!("SKIP {test} (not in CI): {why}");
            None
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_script_braces_and_drills() {
    let Some(python) = python_or_skip("python_mission") else {
        return;
    };
    let port = free_port();
    let _agent = SpawnedAgent::spawn(AGENT, &agent_args("py1", port)).unwrap();
    // The script waits for the robot itself; wait here too so a slow start is not its failure.
    let fleet = fleet(&[port]).await.unwrap();
    fleet
        .wait_for_robot("py1", Duration::from_secs(10))
        .await
        .unwrap();
    let args = ["--id", "py1", "--connect", &loopback(port)];
    run_mission_script(python, args.iter().map(|a| a.to_string()).collect()).await;
}

/// The same script in secure mode: PyPI's eclipse-zenoh speaks secure mode's QUIC link with the
/// mission subject's certificate, password and rights from `stingerctl certs`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_script_braces_and_drills_in_secure_mode() {
    let Some(python) = python_or_skip("python_mission (secure)") else {
        return;
    };
    let certs = SecureFleet::generate("python", &["py1"]).unwrap();
    let port = free_port();
    let agent = stinger_tests::start_agent(&certs.agent_config("py1", port))
        .await
        .unwrap();
    let mission = certs.fleet("mission-ops", port).await.unwrap();
    mission
        .wait_for_robot("py1", Duration::from_secs(10))
        .await
        .unwrap();
    let config = certs.config("mission-ops").display().to_string();
    let args = [
        "--id",
        "py1",
        "--zenoh-config",
        &config,
        "--connect",
        &secure_loopback(port),
    ];
    run_mission_script(python, args.iter().map(|a| a.to_string()).collect()).await;
    agent.shutdown("test over").await.unwrap();
}
