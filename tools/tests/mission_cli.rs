//! `stingerctl mission`, the README's first command, end to end: the agent started beside
//! `stingerctl`, a mission over Zenoh, its outputs where it was told to write them, and its
//! recording (`--mcap`) read by PyPI's `mcap`: every event the agent published, numbered from 0,
//! and the section the agent stood in. Needs `stinger-agent` built beside `stingerctl` (a
//! workspace build); without it the test says so and skips, and in CI it fails.

use std::path::Path;
use std::process::Command;

#[test]
fn a_mission_over_zenoh_writes_its_outputs_and_its_recording() {
    let exe = Path::new(env!("CARGO_BIN_EXE_stingerctl"));
    let agent = exe.with_file_name("stinger-agent");
    if !agent.is_file() {
        let why = format!(
            "{} is not built (cargo build --workspace --bins)",
            agent.display()
        );
        assert!(!stinger_tests::python::in_ci(), "{why}");
        eprintln!("SKIP mission (not in CI): {why}");
        return;
    }
    let dir = std::env::temp_dir().join(format!("stinger-mission-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(exe)
        .args(["mission", "--depth-mm", "10", "--json"])
        .args([
            "--csv",
            "forces.csv",
            "--plot",
            "forces.svg",
            "--mcap",
            "m.mcap",
        ])
        .current_dir(&dir)
        // Run by cargo, `mission` would build the agent first (the README's `cargo run`); here
        // it is the one built beside `stingerctl`.
        .env_remove("CARGO")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["outcome"], "succeeded", "{report}");
    for f in [
        "forces.csv",
        "forces.svg",
        "m.mcap",
        "out/mission-agent.log",
    ] {
        assert!(dir.join(f).is_file(), "{f} not written");
    }
    let Some(python) = stinger_tests::python::python_or_skip("mission --mcap") else {
        return;
    };
    let channels = stinger_tests::python::read_mcap(&python, &dir.join("m.mcap"), &["/scene"])
        .expect("PyPI's mcap reads it");
    let events = channels["fleet/stinger/s1/events"]["data"]
        .as_array()
        .unwrap();
    let seqs: Vec<u64> = events.iter().map(|e| e["seq"].as_u64().unwrap()).collect();
    assert_eq!(seqs, (0..seqs.len() as u64).collect::<Vec<_>>());
    let kinds: Vec<&str> = events
        .iter()
        .map(|e| e["event"]["kind"].as_str().unwrap_or_default())
        .collect();
    assert_eq!(kinds.first(), Some(&"started"), "{kinds:?}");
    assert_eq!(kinds.last(), Some(&"stopping"), "{kinds:?}");
    // The section the agent stands in (the default scenario), and the body placed in it.
    let section = &channels["fleet/stinger/s1/section"]["data"][0];
    assert_eq!(section["name"], "paper", "{section}");
    assert!(section["outline_m"].as_array().unwrap().len() >= 3);
    let tf = channels["fleet/stinger/s1/tf"]["data"].as_array().unwrap();
    let last = &tf[tf.len() - 1]["translation"];
    assert_eq!(last["x"], section["body_x_m"], "{last}");
    assert_eq!(last["y"], section["body_y_m"], "{last}");
    std::fs::remove_dir_all(&dir).ok();
}
