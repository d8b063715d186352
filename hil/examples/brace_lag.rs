//! Measures the force path's lag on the firmware: the paper's brace over [`RigLink`] in AVR
//! time, every telemetry frame beside the simulated force, and the forces at the end of each
//! bracing phase. `cargo run --release -p stinger-hil --example brace_lag`.

use stinger_control::controller::{Controller, ControllerConfig};
use stinger_control::runner::{RunOptions, Runner};
use stinger_hil::link::RigLink;
use stinger_hil::{elf, Rig};
use stinger_proto::mission::{Command, Phase};

fn main() -> anyhow::Result<()> {
    let elf = elf::build()?;
    let scenario = stinger_sim::resolve_scenario("paper").map_err(anyhow::Error::msg)?;
    if std::env::args().any(|a| a == "--sim") {
        let sim = stinger_control::sim_backend::SimBackend::new(&scenario, 1e-3)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let controller = Controller::new(ControllerConfig::default(), scenario.robot.clone())?;
        let r = Runner::new(
            sim,
            controller,
            vec![Command::Brace(Default::default())],
            RunOptions::default(),
        )?
        .run();
        for p in &r.phases {
            println!("sim: end of {:?}: {:.1?} N", p.phase, p.leg_force_n);
        }
        for e in &r.events {
            println!("{:.3} {:?}", e.time_s, e.kind);
        }
        return Ok(());
    }
    // `--offset-ms N`: boot N ms before the agent connects (another sampling phase).
    let args: Vec<String> = std::env::args().collect();
    let offset: u64 = args
        .iter()
        .position(|a| a == "--offset-ms")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let mut rig = Rig::new(&elf, &scenario)?;
    rig.run_ms(offset)?;
    // `--lag-s S`: declare another force lag than the serial backend's.
    let lag: Option<f64> = args
        .iter()
        .position(|a| a == "--lag-s")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok());
    let mut link = RigLink::new(rig).record_trace();
    if let Some(lag) = lag {
        link = link.declare_force_lag(lag);
    }
    let controller = Controller::new(ControllerConfig::default(), scenario.robot.clone())?;
    let options = RunOptions {
        max_time_s: 120.0,
        ..RunOptions::default()
    };
    let mut runner = Runner::new(
        link,
        controller,
        vec![Command::Brace(Default::default())],
        options,
    )?;
    let t = std::time::Instant::now();
    while runner.step().is_none() {}
    let wall = t.elapsed().as_secs_f64();
    let link = runner.backend();
    let truth = link.truth();
    let trace = link.trace();
    // Age of each reading: how long ago the simulated force had the reported value, while the
    // force rises (initial bracing's first contact).
    let mut ages = Vec::new();
    for s in trace {
        for leg in 0..3 {
            let r = s.reported_n[leg];
            if !(3.0..30.0).contains(&r) {
                continue;
            }
            let now = truth.iter().position(|(ms, _)| *ms == s.at_ms);
            let Some(now) = now else { continue };
            // Only while the force rises fast (a first contact), where a reading's age shows.
            if now < 20 || truth[now].1[leg] - truth[now - 20].1[leg] < 2.0 {
                continue;
            }
            if let Some(back) = (0..now).rev().find(|i| truth[*i].1[leg] <= r) {
                ages.push((
                    leg,
                    s.at_ms,
                    (s.at_ms - truth[back].0) as f64,
                    r,
                    truth[now].1[leg],
                ));
            }
        }
    }
    if std::env::args().any(|a| a == "--series") {
        for s in trace
            .iter()
            .filter(|s| (16000..32000).contains(&s.at_ms) && s.at_ms % 50 < 5)
        {
            println!(
                "{} ms reported {:.1?} truth {:.1?}",
                s.at_ms, s.reported_n, s.truth_n
            );
        }
    }
    let mean = ages.iter().map(|a| a.2).sum::<f64>() / ages.len().max(1) as f64;
    println!(
        "mean age of a rising reading {mean:.1} ms over {} readings",
        ages.len()
    );
    let report = runner.into_report();
    for p in &report.phases {
        if matches!(p.phase, Phase::InitialBracing | Phase::HardBracing) {
            println!("end of {:?}: {:.1?} N", p.phase, p.leg_force_n);
        }
    }
    for e in &report.events {
        println!("{:.3} {:?}", e.time_s, e.kind);
    }
    println!("outcome {:?}; {:.1} s of wall time", report.outcome, wall);
    Ok(())
}
