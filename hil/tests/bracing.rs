//! The paper's brace on the firmware, in AVR time: the agent's controller over [`RigLink`]
//! (protocol v1 straight to the firmware in simavr, the serial backend's sensor traits) braces
//! the paper scenario, and the forces after initial and hard bracing are the paper's within
//! 10 % (20/10/10 N, 280/140/140 N), as over the simulator. The firmware's load cells convert
//! at 80 Hz, so without the controller's lag-paced contact this ends 30/14/16 N.

use stinger_control::controller::{Controller, ControllerConfig};
use stinger_control::runner::{Outcome, RunOptions, Runner};
use stinger_hil::link::{HostDelay, RigLink};
use stinger_hil::{elf, Rig};
use stinger_proto::mission::{Command, Phase};

fn within(measured: [f64; 3], paper: [f64; 3]) -> bool {
    measured
        .iter()
        .zip(paper)
        .all(|(m, p)| (m - p).abs() <= 0.1 * p)
}

#[test]
fn the_paper_brace_on_the_firmware_holds_the_papers_forces() {
    let Some(elf) = elf::for_test() else { return };
    let scenario = stinger_sim::resolve_scenario("paper").expect("paper scenario");
    let link = RigLink::new(Rig::new(&elf, &scenario).expect("the firmware boots"));
    brace_within_the_papers_forces(link, &scenario);
}

/// As over the pseudo-terminal on a busy host: each frame to the firmware 1-15 ms late, the
/// firmware's bytes reaching the agent in 5 ms runs.
#[test]
fn the_paper_brace_holds_the_papers_forces_behind_a_slow_host() {
    let Some(elf) = elf::for_test() else { return };
    let scenario = stinger_sim::resolve_scenario("paper").expect("paper scenario");
    for seed in [1, 2] {
        let link = RigLink::new(Rig::new(&elf, &scenario).expect("the firmware boots"))
            .with_host_delay(HostDelay {
                min_ms: 1,
                max_ms: 15,
                chunk_ms: 5,
                seed,
            });
        brace_within_the_papers_forces(link, &scenario);
    }
}

fn brace_within_the_papers_forces(link: RigLink, scenario: &stinger_sim::scenario::Scenario) {
    let controller =
        Controller::new(ControllerConfig::default(), scenario.robot.clone()).expect("config");
    let options = RunOptions {
        max_time_s: 120.0,
        ..RunOptions::default()
    };
    let plan = vec![Command::Brace(Default::default())];
    let report = Runner::new(link, controller, plan, options)
        .expect("link up")
        .run();
    assert_eq!(
        report.outcome,
        Outcome::Done {
            phase: Phase::Braced
        },
        "{:?}",
        report.events
    );
    let end_of = |phase| {
        report
            .phases
            .iter()
            .find(|p| p.phase == phase)
            .map(|p| p.leg_force_n)
            .expect("phase ran")
    };
    let initial = end_of(Phase::InitialBracing);
    let hard = end_of(Phase::HardBracing);
    eprintln!("after initial bracing {initial:.1?} N, after hard bracing {hard:.1?} N");
    assert!(
        within(initial, [20.0, 10.0, 10.0]),
        "initial bracing {initial:.1?} N"
    );
    assert!(
        within(hard, [280.0, 140.0, 140.0]),
        "hard bracing {hard:.1?} N"
    );
}
