//! Helpers shared by the headless tests (not every test uses every helper).

#![allow(dead_code)]

use stinger_control::placement::Placed;
use stinger_control::runner::{RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::mission::{Command, DrillArgs, FaultReason, Phase};
use stinger_sim::{FaultKind, Scenario};

/// Inject `fault` now; the fault reason and how long it took to be detected, asserting it came
/// within `within_s` and that every motor is stopped.
pub fn detect(r: &mut Runner<SimBackend>, fault: FaultKind, within_s: f64) -> (FaultReason, f64) {
    let t0 = r.time_s();
    r.backend_mut().inject(fault);
    while r.controller().phase() != Phase::Fault {
        r.step();
        assert!(
            r.time_s() - t0 <= within_s,
            "{fault:?} not detected within {within_s} s (phase {})",
            r.controller().phase()
        );
    }
    assert!(r.controller().last_setpoints().is_stopped());
    (r.controller().fault().unwrap(), r.time_s() - t0)
}

/// A runner over the `paper` scenario with `plan`, recording no samples.
pub fn runner(plan: Vec<Command>) -> Runner<SimBackend> {
    let scenario = Scenario::builtin("paper").unwrap();
    let backend = SimBackend::new(&scenario, 1e-3).unwrap();
    let controller = Controller::new(ControllerConfig::default(), scenario.robot.clone()).unwrap();
    let options = RunOptions {
        sample_every: 0,
        ..Default::default()
    };
    Runner::new(backend, controller, plan, options).unwrap()
}

/// A runner that braces `placed` (its planned brace and thrust capacity) and drills a hole of
/// `depth_m` at 1200 N, for up to 1500 s, recording no samples.
pub fn brace_and_drill(placed: &Placed, depth_m: f64) -> Result<Runner<SimBackend>, String> {
    let mut controller =
        Controller::new(ControllerConfig::default(), placed.scenario.robot.clone())
            .map_err(|e| e.to_string())?;
    controller
        .set_thrust_capacity_n(placed.thrust_capacity_n())
        .map_err(|e| e.to_string())?;
    let backend = SimBackend::new(&placed.scenario, 1e-3).map_err(|e| e.to_string())?;
    let commands = vec![
        Command::Brace(placed.brace_args()),
        Command::Drill(DrillArgs {
            depth_m,
            thrust_n: 1200.0,
            align_rad: None,
        }),
    ];
    let options = RunOptions {
        max_time_s: 1500.0,
        sample_every: 0,
        ..Default::default()
    };
    Runner::new(backend, controller, commands, options).map_err(|e| e.to_string())
}

/// A scenario of the tunnel polygon `points` (metres) named `name`, placed in plan mode.
pub fn plan_scenario(name: &str, points: &[[f64; 2]]) -> Scenario {
    let pts: Vec<String> = points
        .iter()
        .map(|p| format!("[{:.6}, {:.6}]", p[0], p[1]))
        .collect();
    let text = format!(
        "name = \"{name}\"\nseed = 1\n\n[tunnel]\nshape = \"polygon\"\npoints_m = [{}]\n\n[placement]\nmode = \"plan\"\n",
        pts.join(", ")
    );
    Scenario::from_toml_str(&text).expect("a generated section is a valid scenario")
}
