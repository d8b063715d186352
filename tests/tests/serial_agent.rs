//! `stinger-agent --backend serial` over Zenoh: the agent drives the firmware emulator through a
//! pseudo-terminal and a mission script brace, drill and release it over the network.

use std::time::Duration;

use stinger_agent::config::BackendKind;
use stinger_proto::mission::{BraceArgs, DrillArgs, Phase};
use stinger_proto::wire::GoalState;
use stinger_tests::{agent_config, free_port, robot_on, start_agent, Emulator};

const EMULATOR: &str = env!("CARGO_BIN_EXE_stinger-firmware-emu-under-test");

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn serial_agent_completes_the_mission_over_zenoh() {
    let emu = Emulator::spawn(EMULATOR, &[]);
    let port = free_port();
    let config = stinger_agent::config::AgentConfig {
        backend: BackendKind::Serial,
        port: Some(emu.path.clone()),
        time_scale: 1.0,
        ..agent_config("s1", port, &[])
    };
    let agent = start_agent(&config).await.unwrap();
    let robot = robot_on(&[port], "s1", Duration::from_secs(10))
        .await
        .unwrap();

    let g = robot.brace(BraceArgs::default()).await.unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(60)).await.unwrap();
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    // Status already shows what the goal's result event said.
    let braced = robot.status().await.unwrap();
    assert_eq!(braced.phase, Phase::Braced);
    assert_eq!(braced.link.backend, "serial");
    assert!(braced.link.connected);
    assert!(
        braced.link.counters.frames > 1000,
        "{:?}",
        braced.link.counters
    );

    let g = robot
        .drill(DrillArgs {
            depth_m: 0.05,
            thrust_n: 600.0,
            align_rad: None,
        })
        .await
        .unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(90)).await.unwrap();
    assert!(
        matches!(r.state, GoalState::Succeeded | GoalState::Halted),
        "{r:?}"
    );
    assert_eq!(robot.status().await.unwrap().phase, Phase::Braced);

    let g = robot.release().await.unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(60)).await.unwrap();
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    let last = agent.shutdown("test over").await.unwrap();
    assert_eq!(last.phase, Phase::Stowed);
    assert_eq!(
        last.link.counters.bad_frames, 0,
        "a clean link: {:?}",
        last.link.counters
    );
}

#[test]
fn serial_backend_flags_are_checked() {
    let mut c = stinger_agent::config::AgentConfig {
        backend: BackendKind::Serial,
        ..Default::default()
    };
    let err = c.validate().unwrap_err().to_string();
    assert!(err.contains("port"), "{err}");
    c.port = Some("/dev/ttyACM0".into());
    c.time_scale = 5.0;
    let err = c.validate().unwrap_err().to_string();
    assert!(err.contains("time_scale"), "{err}");
    c.time_scale = 1.0;
    c.baud = 7;
    let err = c.validate().unwrap_err().to_string();
    assert!(
        err.contains("baud") && err.contains("[1200, 4000000]"),
        "{err}"
    );
}
