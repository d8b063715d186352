//! Brace and drill a Stinger over Zenoh with the typed Rust client, and print the result.
//!
//! ```text
//! cargo run -p stinger-client --example mission -- tcp/127.0.0.1:7447 s1
//! # secure mode (docs/security.md): a mission subject's configuration from `stingerctl certs`
//! cargo run -p stinger-client --example mission -- quic/127.0.0.1:7447 s1 certs/mission-ops/zenoh.json5
//! ```
//! (an agent to talk to: `cargo run -p stinger-agent -- --listen tcp/127.0.0.1:7447 --time-scale 20`)

use std::time::Duration;

use stinger_client::{Fleet, Mode, ZenohOptions};
use stinger_proto::mission::{BraceArgs, DrillArgs, Phase};
use stinger_proto::wire::GoalState;

#[tokio::main(flavor = "multi_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let endpoint = args.next().unwrap_or_else(|| "tcp/127.0.0.1:7447".into());
    let id = args.next().unwrap_or_else(|| "s1".into());

    let options = match args.next() {
        // The subject's configuration carries TLS, its password and the access-control policy.
        Some(config) => ZenohOptions {
            mode: Mode::Client,
            config_file: Some(config.into()),
            ..ZenohOptions::loopback(Mode::Client, vec![], vec![endpoint])
        },
        None => ZenohOptions::loopback(Mode::Peer, vec![], vec![endpoint]),
    };
    let fleet = Fleet::connect(&options, "fleet").await?;
    let robot = fleet.wait_for_robot(&id, Duration::from_secs(10)).await?;
    let phase = robot.status().await?.phase;
    println!("{id} is {phase}");

    if phase != Phase::Braced {
        let goal = robot.brace(BraceArgs::default()).await?;
        let braced = robot.wait_goal(goal, Duration::from_secs(300)).await?;
        println!("brace: {} ({})", braced.state.name(), braced.message);
        if braced.state != GoalState::Succeeded {
            return Err("bracing did not succeed".into());
        }
    }

    let goal = robot
        .drill(DrillArgs {
            depth_m: 0.05,
            thrust_n: 1200.0,
            align_rad: None,
        })
        .await?;
    let drilled = robot.wait_goal(goal, Duration::from_secs(300)).await?;
    println!("drill: {} ({})", drilled.state.name(), drilled.message);

    let s = robot.status().await?;
    let [c, l, r] = s.forces.leg_force_n;
    println!(
        "result: phase {}, depth {:.1} mm, legs C {c:.0} L {l:.0} R {r:.0} N, bit {:.0} N",
        s.phase,
        s.drill_depth_m * 1000.0,
        s.forces.bit_force_n
    );
    Ok(())
}
