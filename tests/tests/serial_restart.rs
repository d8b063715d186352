//! A restart that knows where the legs are: the agent program on the serial backend is killed
//! (`kill -9`) during hard bracing and started again over the same firmware, the emulator's or
//! the real one in simavr (`stinger-hil`). It must start from the sensed state (not `stowed`,
//! forces and lengths reported) and `release` must take the robot home.

use std::time::{Duration, Instant};

use stinger_proto::mission::{BraceArgs, Phase};
use stinger_proto::wire::GoalState;
use stinger_proto::RobotSpec;
use stinger_tests::{free_port, loopback, robot_on, Emulator, SpawnedAgent};

const AGENT: &str = env!("CARGO_BIN_EXE_stinger-agent-under-test");
const EMULATOR: &str = env!("CARGO_BIN_EXE_stinger-firmware-emu-under-test");
const HIL: &str = env!("CARGO_BIN_EXE_stinger-hil-under-test");

fn serial_agent_args(id: &str, port: u16, tty: &str) -> Vec<String> {
    [
        "--id",
        id,
        "--listen",
        &loopback(port),
        "--no-scouting",
        "--backend",
        "serial",
        "--port",
        tty,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killed_during_hard_bracing_the_restarted_agent_holds_and_releases() {
    // Real time, as the firmware's case beside it (same wall time, in parallel): the agent's
    // loop runs on wall time, and at 5x the emulator's 200 ms watchdog was 40 ms of wall time,
    // which a loaded machine's scheduler can withhold from the agent (seen once in 20 runs at
    // load average 32).
    let emu = Emulator::spawn_with(
        EMULATOR,
        &["--scenario", "paper", "--time-scale", "1", "--no-pace"],
    );
    restart_holds_and_releases(emu).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn on_the_firmware_in_simavr_the_restarted_agent_holds_and_releases() {
    let Some(elf) = stinger_hil::elf::for_test() else {
        return;
    };
    let elf = elf.to_string_lossy().to_string();
    // Real time: the agent's clock assumes the robot's runs at least at wall speed.
    let hil = Emulator::spawn_with(HIL, &["--elf", &elf, "--scenario", "paper"]);
    restart_holds_and_releases(hil).await;
}

async fn restart_holds_and_releases(emu: Emulator) {
    let port = free_port();
    let mut first = SpawnedAgent::spawn(AGENT, &serial_agent_args("k1", port, &emu.path)).unwrap();
    let robot = robot_on(&[port], "k1", Duration::from_secs(15))
        .await
        .unwrap();
    robot.brace(BraceArgs::default()).await.unwrap();
    let started = Instant::now();
    loop {
        assert!(
            started.elapsed() < Duration::from_secs(150),
            "never reached hard bracing"
        );
        let s = robot.status().await.unwrap();
        if s.phase == Phase::HardBracing && s.forces.leg_force_n.iter().all(|f| *f > 20.0) {
            break;
        }
        assert!(!s.phase.is_stopped_until_reset(), "{:?}", s.faults);
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    // SIGKILL: no shutdown, no STOP; the firmware's watchdog stops the motors.
    first.child.kill().unwrap();
    first.child.wait().unwrap();
    drop(robot);

    let port = free_port();
    let _second = SpawnedAgent::spawn(AGENT, &serial_agent_args("k1", port, &emu.path)).unwrap();
    let robot = robot_on(&[port], "k1", Duration::from_secs(15))
        .await
        .unwrap();
    // The first status after the first frame (the loop's placeholder says not connected).
    let up = Instant::now();
    let s = loop {
        let s = robot.status().await.unwrap();
        if s.link.connected {
            break s;
        }
        assert!(up.elapsed() < Duration::from_secs(10), "no frame: {s:?}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    let min_len = RobotSpec::default().legs.min_length_m;
    assert_ne!(s.phase, Phase::Stowed, "stowed with legs out: {s:?}");
    assert!(
        matches!(s.phase, Phase::Held | Phase::Braced),
        "{:?} {:?}",
        s.phase,
        s.faults
    );
    assert!(
        s.joints.leg_length_m.iter().all(|l| *l > min_len + 0.05),
        "lengths reported: {:?}",
        s.joints.leg_length_m
    );
    assert!(
        s.forces.leg_force_n.iter().all(|f| *f > 10.0),
        "forces reported: {:?}",
        s.forces.leg_force_n
    );
    let g = robot.release().await.unwrap();
    let r = robot.wait_goal(g, Duration::from_secs(60)).await.unwrap();
    assert_eq!(r.state, GoalState::Succeeded, "{r:?}");
    assert_eq!(robot.status().await.unwrap().phase, Phase::Stowed);
}
