//! `stingerctl sim-mission` end to end: JSON outcome and forces, CSV and SVG outputs, bad input.

use std::process::Command;

fn stingerctl() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stingerctl"))
}

#[test]
fn paper_mission_json_csv_and_plot() {
    let dir = std::env::temp_dir().join(format!("stinger-sim-mission-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("run.csv");
    let svg = dir.join("fig5.svg");
    let out = stingerctl()
        .args(["sim-mission", "--scenario", "paper", "--json", "--csv"])
        .arg(&csv)
        .arg("--plot")
        .arg(&svg)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outcome"], "succeeded");
    let phases = v["phases"].as_array().unwrap();
    let hard = phases
        .iter()
        .find(|p| p["name"] == "hard_bracing")
        .expect("hard bracing phase");
    let central = hard["leg_force_n"]["central"].as_f64().unwrap();
    let left = hard["leg_force_n"]["left"].as_f64().unwrap();
    assert!(
        (250.0..310.0).contains(&central) && (130.0..155.0).contains(&left),
        "{hard}"
    );
    assert!(phases.iter().any(|p| p["name"] == "drilling"));
    let drill = &v["drill"];
    assert_eq!(drill["depth_asked_m"].as_f64(), Some(0.1), "{drill}");
    assert!(drill["depth_reached_m"].as_f64().unwrap() >= 0.1, "{drill}");
    assert!(drill["halt_reason"].is_null(), "{drill}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("time_s,phase,central_force_n"));
    assert!(lines.count() > 1000, "time series too short");
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.contains("<svg") && plot.contains("force ratio"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_hole_not_drilled_is_not_done() {
    let dir = std::env::temp_dir().join(format!("stinger-sim-halt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("controller.toml");
    // A brace that cannot take the thrust the rock needs (force margin 0.9: ceiling 100 N).
    std::fs::write(&config, "drill_leg_margin = 0.9\n").unwrap();
    let out = stingerctl()
        .args(["sim-mission", "--scenario", "paper", "--json", "--config"])
        .arg(&config)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outcome"], "halted", "{v}");
    let drill = &v["drill"];
    assert!(drill["depth_reached_m"].as_f64().unwrap() < 0.1, "{drill}");
    assert!(
        drill["halt_reason"]
            .as_str()
            .unwrap()
            .contains("did not advance"),
        "{drill}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn human_output_shows_phases_and_paper_values() {
    let out = stingerctl()
        .args(["sim-mission", "--scenario", "paper"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("initial_bracing") && text.contains("[280]"),
        "{text}"
    );
}

#[test]
fn unknown_scenario_and_bad_numbers_are_refused() {
    let out = stingerctl()
        .args(["sim-mission", "--scenario", "no-such-tunnel"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no-such-tunnel") && err.contains("paper"),
        "{err}"
    );
    let out = stingerctl()
        .args(["sim-mission", "--depth-mm=-3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--depth-mm"));
}

#[test]
fn a_planned_mission_reports_its_plan_and_an_infeasible_one_is_refused() {
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sim-backend/scenarios/koutzi-plan.toml"
    );
    let out = stingerctl()
        .args(["sim-mission", "--scenario", example, "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let plan = &v["plan"];
    assert_eq!(plan["feasible"], true, "{plan}");
    let sides = plan["side_angles_rad"].as_array().unwrap();
    assert_eq!(sides.len(), 2);
    assert!(plan["thrust_capacity_n"].as_f64().unwrap() > 0.0, "{plan}");
    assert!(plan["pose"]["y_m"].is_number() && plan["margins"].is_object());
    assert!(v["phases"].as_array().unwrap().len() > 3);
    // A drift 5 m wide: no brace spans it; nothing moves.
    let dir = std::env::temp_dir().join(format!("stinger-sim-wide-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let wide = dir.join("wide.toml");
    std::fs::write(
        &wide,
        "name = \"wide\"\n[tunnel]\nshape = \"rectangle\"\nwidth_m = 5.0\nheight_m = 2.5\n[placement]\nmode = \"plan\"\n",
    )
    .unwrap();
    let out = stingerctl()
        .args([
            "sim-mission",
            "--scenario",
            wide.to_str().unwrap(),
            "--place",
            "plan",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outcome"], "refused", "{v}");
    assert_eq!(v["plan"]["feasible"], false);
    let reason = v["reason"].as_str().unwrap();
    assert!(!reason.is_empty());
    assert_eq!(v["plan"]["reason"], reason);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(v["phases"].as_array().unwrap().is_empty());
    // A fixed placement has no plan.
    let out = stingerctl()
        .args([
            "sim-mission",
            "--scenario",
            "paper",
            "--json",
            "--depth-mm",
            "5",
        ])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["plan"].is_null(), "{}", v["plan"]);
}

#[test]
fn a_headless_mission_is_recorded_as_the_agent_publishes_it() {
    let dir = std::env::temp_dir().join(format!("stinger-sim-mcap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("paper.mcap");
    let out = stingerctl()
        .args([
            "sim-mission",
            "--scenario",
            "paper",
            "--depth-mm",
            "5",
            "--json",
        ])
        .arg("--mcap")
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let Some(python) = stinger_tests::python::python_or_skip("sim-mission --mcap") else {
        return;
    };
    let channels = stinger_tests::python::read_mcap(&python, &file, &["/scene", "/tf", "/log"])
        .expect("PyPI's mcap reads the file");
    // Telemetry: a sample every 4 steps (the agent's 250 Hz at 1 kHz), by the robot's own
    // clock 4 ms apart, none missing from the first step to the last.
    let telemetry = &channels["fleet/stinger/s1/telemetry"];
    assert_eq!(telemetry["schema_name"], "stinger.TelemetrySample");
    let samples = telemetry["data"].as_array().unwrap();
    let steps: Vec<u64> = samples
        .iter()
        .map(|s| s["step"].as_u64().unwrap())
        .collect();
    assert_eq!(steps[0], 4);
    assert!(steps.windows(2).all(|w| w[1] - w[0] == 4), "a sample lost");
    let total_steps = report["steps"].as_u64().unwrap();
    assert_eq!(steps.len() as u64, total_steps / 4, "{total_steps} steps");
    let times: Vec<f64> = samples
        .iter()
        .map(|s| s["frame"]["time_s"].as_f64().unwrap())
        .collect();
    assert!(
        times
            .windows(2)
            .all(|w| ((w[1] - w[0]) - 0.004).abs() < 1e-9),
        "not 250 Hz of the robot's clock"
    );
    // The file's times are the mission's: 4 ms apart too, so replay keeps the pace.
    let logged = telemetry["log_time_ns"].as_array().unwrap();
    let span_ns = logged[logged.len() - 1].as_u64().unwrap() - logged[0].as_u64().unwrap();
    let span_s = times[times.len() - 1] - times[0];
    assert!(
        (span_ns as f64 / 1e9 - span_s).abs() < 1e-6,
        "{span_ns} ns for {span_s} s"
    );
    // Every event, numbered from 0 with none missing, the last the mission's last.
    let events = &channels["fleet/stinger/s1/events"];
    assert_eq!(events["schema_name"], "stinger.EventMessage");
    let seqs: Vec<u64> = events["data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["seq"].as_u64().unwrap())
        .collect();
    assert_eq!(seqs, (0..seqs.len() as u64).collect::<Vec<_>>());
    assert!(seqs.len() > 10, "{seqs:?}");
    // The status at 10 Hz, ending braced with the hole drilled.
    let status = channels["fleet/stinger/s1/status"]["data"]
        .as_array()
        .unwrap();
    assert_eq!(status.len() as u64, total_steps / 100);
    let last = &status[status.len() - 1];
    assert!(last["drill_depth_m"].as_f64().unwrap() >= 0.005, "{last}");
    // The section, with its schema, drawn as a wall in the scene.
    let section = &channels["fleet/stinger/s1/section"];
    assert_eq!(section["schema_name"], "stinger.SectionOutline");
    assert!(section["data"][0]["outline_m"].as_array().unwrap().len() >= 3);
    assert_eq!(
        channels["fleet/stinger/s1/wall"]["schema_name"],
        "foxglove.SceneUpdate"
    );
    assert_eq!(channels["fleet/stinger/s1/wall"]["count"], 1);
    assert_eq!(
        channels["fleet/stinger/s1/scene"]["count"].as_u64(),
        Some(status.len() as u64)
    );
    std::fs::remove_dir_all(&dir).ok();
}
