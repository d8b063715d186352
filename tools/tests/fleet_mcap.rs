//! `stingerctl fleet --file F --mcap M`: the host fleet launched beside `stingerctl`, the
//! sample campaign run on it, and the whole fleet recorded: read back by PyPI's `mcap`, the file
//! holds every robot's status, each Stinger's events numbered from 0 with none missing, and the
//! campaign's report, once, equal to the one printed. Needs the robot programs built beside
//! `stingerctl` (a workspace build); without them the test says so and skips, in CI it fails.

use std::path::Path;
use std::process::Command;

#[test]
fn a_fleet_campaign_is_recorded_whole() {
    let exe = Path::new(env!("CARGO_BIN_EXE_stingerctl"));
    for program in ["stinger-agent", "deployment-robot", "support-robot"] {
        let p = exe.with_file_name(program);
        if !p.is_file() {
            let why = format!(
                "{} is not built (cargo build --workspace --bins)",
                p.display()
            );
            assert!(!stinger_tests::python::in_ci(), "{why}");
            eprintln!("SKIP fleet --mcap (not in CI): {why}");
            return;
        }
    }
    let dir = std::env::temp_dir().join(format!("stinger-fleet-mcap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sample = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fleet/campaigns/koutzi-sample.toml"
    );
    let out = Command::new(exe)
        .args(["fleet", "--file", sample, "--json", "--mcap", "fleet.mcap"])
        .current_dir(&dir)
        .env_remove("CARGO")
        .output()
        .unwrap();
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{e}: {}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    });
    let Some(python) = stinger_tests::python::python_or_skip("fleet --mcap") else {
        return;
    };
    let skip = ["/scene", "/tf", "/log", "/telemetry", "/status"];
    let channels = stinger_tests::python::read_mcap(&python, &dir.join("fleet.mcap"), &skip)
        .expect("PyPI's mcap reads it");
    for id in ["s1", "s2"] {
        let events = channels[&format!("fleet/stinger/{id}/events")]["data"]
            .as_array()
            .unwrap();
        let seqs: Vec<u64> = events.iter().map(|e| e["seq"].as_u64().unwrap()).collect();
        assert!(seqs.len() > 5, "{id}: {seqs:?}");
        assert_eq!(
            seqs,
            (0..seqs.len() as u64).collect::<Vec<_>>(),
            "{id}: every event from 0, none missing"
        );
        let status = &channels[&format!("fleet/stinger/{id}/status")];
        assert_eq!(status["schema_name"], "stinger.StatusReport");
        assert!(status["count"].as_u64() > Some(0), "{id}");
    }
    for key in ["fleet/deployer/d1/status", "fleet/support/u1/status"] {
        assert!(channels[key]["count"].as_u64() > Some(0), "{key}");
    }
    let report = &channels["fleet/campaign/report"];
    assert_eq!(report["schema_name"], "stinger.CampaignReport");
    assert_eq!(report["count"], 1);
    assert_eq!(
        report["data"][0], printed,
        "the recorded report is the one printed"
    );
    std::fs::remove_dir_all(&dir).ok();
}
