//! `stingerctl`'s fleet subcommands against an agent in this process: `list`, `status`, a
//! command with `--wait`, a refused command, and the exit codes that say how each ended.

use std::process::Command;

use stinger_agent::config::AgentConfig;

const CTL: &str = env!("CARGO_BIN_EXE_stingerctl");

fn free_port() -> u16 {
    stinger_campaign::free_port().unwrap_or(0)
}

/// Runs stingerctl with the network flags of the test; (exit code, stdout as JSON).
async fn ctl(port: u16, args: &[&str]) -> (i32, serde_json::Value) {
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mut all: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    all.extend([
        "--connect".into(),
        endpoint,
        "--no-scouting".into(),
        "--json".into(),
    ]);
    let out = tokio::task::spawn_blocking(move || Command::new(CTL).args(&all).output())
        .await
        .unwrap()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let json = serde_json::from_str(stdout.trim()).unwrap_or_else(|_| {
        panic!(
            "not JSON: {stdout:?} stderr {:?}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    (out.status.code().unwrap_or(-1), json)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn list_status_and_commands_with_exit_codes() {
    let port = free_port();
    let config = AgentConfig {
        id: "cli1".into(),
        listen: vec![format!("tcp/127.0.0.1:{port}")],
        no_scouting: true,
        time_scale: 40.0,
        ..AgentConfig::default()
    };
    let agent = stinger_agent::cli::serve(&config).await.unwrap();

    let (code, ids) = ctl(port, &["list"]).await;
    assert_eq!((code, ids), (0, serde_json::json!(["cli1"])));

    // Refused: exit code 7 and the refusal's code.
    let (code, reply) = ctl(port, &["drill", "--id", "cli1"]).await;
    assert_eq!(code, 7, "{reply}");
    assert_eq!(reply["code"], "wrong_phase", "{reply}");

    // Followed to its end: exit code 0 and the goal's final state.
    let (code, end) = ctl(port, &["open", "--id", "cli1", "--wait"]).await;
    assert_eq!(code, 0, "{end}");
    assert_eq!(end["state"], "succeeded", "{end}");

    let (code, status) = ctl(port, &["status", "--id", "cli1"]).await;
    assert_eq!(code, 0);
    assert_eq!(status["phase"], "open", "{status}");
    assert_eq!(status["goal"]["verb"], "open", "{status}");

    // Accepted without --wait: exit 0 at once with the goal id.
    let (code, reply) = ctl(port, &["estop", "--id", "cli1"]).await;
    assert_eq!(
        (code, &reply["result"]),
        (0, &serde_json::json!("accepted")),
        "{reply}"
    );
    agent.shutdown("test over").await.unwrap();
}

/// Runs stingerctl with `args` as given; (exit code, stdout, stderr).
async fn ctl_raw(args: Vec<String>) -> (i32, String, String) {
    let out = tokio::task::spawn_blocking(move || Command::new(CTL).args(&args).output())
        .await
        .unwrap()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn secure_mode_from_the_command_line_certs_then_roles() {
    let dir = std::env::temp_dir().join(format!("stinger-cli-certs-{}", std::process::id()));
    let port = free_port();
    let endpoint = format!("quic/127.0.0.1:{port}");
    let s = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let dir_s = dir.display().to_string();
    let (code, out, err) = ctl_raw(s(&[
        "certs",
        "--out",
        &dir_s,
        "--stinger",
        "cli2",
        "--observer",
        "viewer",
        "--mission",
        "ops",
        "--listen",
        &endpoint,
        "--connect",
        &endpoint,
        "--days",
        "2",
    ]))
    .await;
    assert_eq!(code, 0, "{out} {err}");
    let config = |cn: &str| dir.join(cn).join("zenoh.json5");
    assert!(
        out.contains(&config("observer-viewer").display().to_string()),
        "{out}"
    );
    // A second run keeps the CA (its certificates would stop working).
    let (code, _, err) = ctl_raw(s(&["certs", "--out", &dir_s, "--stinger", "cli2"])).await;
    assert_eq!(code, 2);
    assert!(err.contains("--force"), "{err}");

    let agent_config = AgentConfig {
        id: "cli2".into(),
        zenoh_config: Some(config("stinger-cli2")),
        time_scale: 40.0,
        ..AgentConfig::default()
    };
    let agent = stinger_agent::cli::serve(&agent_config).await.unwrap();
    let as_subject = |cn: &str, args: &[&str]| {
        let mut all = s(args);
        all.extend(s(&["--id", "cli2", "--json", "--timeout-s", "2"]));
        all.extend(["--zenoh-config".into(), config(cn).display().to_string()]);
        all
    };
    let (code, out, err) = ctl_raw(as_subject("observer-viewer", &["status"])).await;
    assert_eq!(code, 0, "{out} {err}");
    assert!(out.contains("\"stowed\""), "{out}");
    // The observer's command is heard by nobody: no reply, the tool fails (2), nothing moves.
    let (code, out, err) = ctl_raw(as_subject("observer-viewer", &["open", "--wait"])).await;
    assert_eq!(code, 2, "{out} {err}");
    assert!(err.contains("no reply"), "{err}");
    let (code, out, err) = ctl_raw(as_subject("mission-ops", &["open", "--wait"])).await;
    assert_eq!(code, 0, "{out} {err}");
    assert!(out.contains("succeeded"), "{out}");
    agent.shutdown("test over").await.unwrap();
    std::fs::remove_dir_all(&dir).ok();
}
