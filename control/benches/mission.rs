//! A whole headless paper mission (controller plus simulator at 1 kHz, brace then drill to the
//! safety halt), and the controller's own step cost against the simulator's over the same run.
//!
//! - `mission/paper`: the whole mission through the `Runner`; real-time factor = simulated
//!   time (printed once) / measured time.
//! - `replay/controller`: the recorded run's frames fed to a fresh controller (commands issued
//!   as the runner does), no simulator.
//! - `replay/simulator`: a fresh simulator stepped with the recorded setpoints, no controller.
//!   The ratio controller / simulator is the figure to compare across runs.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use stinger_control::controller::Input;
use stinger_control::runner::{paper_plan, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::mission::Phase;
use stinger_proto::{SensorFrame, Setpoints};
use stinger_sim::{Scenario, Simulator};

fn options() -> RunOptions {
    RunOptions {
        sample_every: 0,
        ..Default::default()
    }
}

fn controller(s: &Scenario) -> Controller {
    Controller::new(ControllerConfig::default(), s.robot.clone()).unwrap()
}

fn record(s: &Scenario) -> (Vec<SensorFrame>, Vec<Setpoints>, f64) {
    let backend = SimBackend::new(s, 1e-3).unwrap();
    let runner = Runner::new(backend, controller(s), paper_plan(), options()).unwrap();
    let mut frames = Vec::new();
    let mut setpoints = Vec::new();
    let report = runner.run_with(&mut |v| {
        if let Some(f) = v.frame {
            frames.push(*f);
            setpoints.push(*v.setpoints);
        }
    });
    (frames, setpoints, report.end_time_s)
}

fn bench(c: &mut Criterion) {
    let s = Scenario::builtin("paper").unwrap();
    let (frames, setpoints, sim_time_s) = record(&s);
    eprintln!(
        "paper mission: {sim_time_s:.1} s simulated, {} steps",
        frames.len()
    );
    let mut g = c.benchmark_group("mission");
    g.sample_size(10);
    g.bench_function("paper", |b| {
        b.iter(|| {
            let backend = SimBackend::new(&s, 1e-3).unwrap();
            let runner = Runner::new(backend, controller(&s), paper_plan(), options()).unwrap();
            black_box(runner.run().steps)
        })
    });
    g.finish();

    let mut g = c.benchmark_group("replay");
    g.sample_size(10);
    g.bench_function("controller", |b| {
        b.iter(|| {
            let mut ctl = controller(&s);
            let mut plan = paper_plan().into_iter();
            let mut out = Setpoints::STOP;
            for f in &frames {
                let at_rest = matches!(ctl.phase(), Phase::Stowed | Phase::Braced)
                    && ctl.status().goal.is_none();
                if at_rest {
                    if let Some(cmd) = plan.next() {
                        let _ = ctl.command(f.time_s, cmd);
                    }
                }
                out = ctl.step(f.time_s, Input::Frame(f));
                ctl.drain_events().for_each(drop);
            }
            black_box(out)
        })
    });
    g.bench_function("simulator", |b| {
        b.iter(|| {
            let mut sim = Simulator::new(&s).unwrap();
            let mut last = *sim.frame();
            let mut sp = Setpoints::STOP;
            for next in &setpoints {
                last = sim.step(&sp, 1e-3);
                sp = *next;
            }
            black_box(last)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
