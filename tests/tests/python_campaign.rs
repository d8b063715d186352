//! The Python campaign (`examples/campaign.py`, eclipse-zenoh + msgpack) runs a campaign file
//! against a fleet of processes on loopback: two sites drilled, a refused one skipped with the
//! planner's reason, exit code 0. The interpreter as for the Python mission script
//! (`stinger_tests::python`: CI fails without it, a person's machine skips).

use std::path::Path;
use std::process::Command;

use stinger_campaign::launch::Programs;
use stinger_campaign::{start_fleet, LaunchOptions};
use stinger_tests::python::{in_ci, python};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_campaign_drills_and_skips_with_the_planners_reason() {
    let python = match python() {
        Ok(p) => p,
        Err(why) if in_ci() => panic!("python_campaign cannot run in CI: {why}"),
        Err(why) => return eprintln!("SKIP python_campaign (not in CI): {why}"),
    };
    let dir = std::env::temp_dir().join(format!("stinger-py-campaign-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mine = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fleet/mines/koutzi-sample.toml");
    let file = dir.join("campaign.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"py\"\nmine = {:?}\nsites = [\"x061\", \"x050-high-roof\", \"x023\"]\n\
             time_scale = 40\n[robots]\nstingers = [\"s1\"]\ndeployers = [\"d1\"]\n\
             [rules]\nassign = {{ s1 = [\"x061\", \"x050-high-roof\", \"x023\"] }}\n\
             [drill]\ndepth_mm = 10\n",
            mine.canonicalize().unwrap().display().to_string()
        ),
    )
    .unwrap();
    let (campaign, _) = stinger_campaign::load(&file).unwrap();
    let options = LaunchOptions {
        programs: Programs {
            agent: env!("CARGO_BIN_EXE_stinger-agent-under-test").into(),
            deployer: env!("CARGO_BIN_EXE_deployment-robot-under-test").into(),
            support: env!("CARGO_BIN_EXE_support-robot-under-test").into(),
        },
        time_scale: campaign.time_scale,
        robot_logs: false,
        agent_args: vec![],
        secure: None,
    };
    let mut local = start_fleet(&campaign, &options).await.unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/campaign.py");
    let endpoint = local.endpoint.clone();
    let out = tokio::task::spawn_blocking(move || {
        Command::new(python)
            .arg(script)
            .arg("--file")
            .arg(&file)
            .args([
                "--mode",
                "client",
                "--connect",
                &endpoint,
                "--timeout-s",
                "120",
                "--json",
            ])
            .output()
    })
    .await
    .unwrap()
    .unwrap();
    local.procs.stop_all(std::time::Duration::from_secs(5));
    let _ = std::fs::remove_dir_all(&dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "script failed:\n{stdout}\n{stderr}");
    let json = &stdout[stdout.find("\n[").map_or(0, |i| i + 1)..];
    let end = json.rfind(']').map_or(json.len(), |i| i + 1);
    let rows: Vec<serde_json::Value> = serde_json::from_str(&json[..end]).unwrap();
    let outcome = |site: &str| {
        rows.iter()
            .find(|r| r["site"] == site)
            .map(|r| {
                (
                    r["outcome"].as_str().unwrap_or("").to_string(),
                    r["reason"].as_str().unwrap_or("").to_string(),
                )
            })
            .unwrap()
    };
    assert_eq!(outcome("x061").0, "succeeded", "{stdout}");
    assert_eq!(outcome("x023").0, "succeeded", "{stdout}");
    // The high roof: skipped with the planner's reason where it refuses the campaign's hole
    // there, else drilled (the planner's answer, not a fixed expectation).
    let (word, reason) = outcome("x050-high-roof");
    let mine = stinger_fleet::mine::Mine::load(&mine).unwrap();
    let mut roof = mine.site("x050-high-roof").unwrap().clone();
    roof.depth_m = 0.01;
    match mine.plan_site(&roof, &Default::default()).unwrap() {
        stinger_plan::PlanOutcome::Infeasible(_) => {
            assert_eq!(word, "skipped", "{stdout}");
            assert!(
                reason.contains("no brace at site x050-high-roof"),
                "{reason}"
            );
        }
        stinger_plan::PlanOutcome::Feasible(_) => assert_eq!(word, "succeeded", "{stdout}"),
    }
    assert!(stdout.contains("campaign: succeeded"), "{stdout}");
}
