//! `stingerctl sim-mission`: run a whole mission headless (controller and simulator in lockstep)
//! and report it: phases with start and duration, leg and bit forces at the end of each phase
//! beside the paper's values, or one JSON object; optionally the time series as CSV and the
//! paper's Figure 5 as an SVG (stacked force plots, force ratio, phases as coloured bands).
//!
//! One job per file: this one runs the mission; [`report`] says what happened (text and JSON),
//! [`plot`] writes the time series (CSV) and draws it (SVG), [`record`](mod@record) writes the
//! run as an MCAP recording.

mod plot;
pub mod record;
mod report;

pub use plot::plot;
use plot::write_csv;
pub use report::{human, json_report, DrillSummary};

use anyhow::{bail, Context, Result};
use std::path::PathBuf;
use std::process::ExitCode;

use stinger_control::placement;
use stinger_control::runner::{paper_plan, Outcome, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::mission::{Command, DrillArgs};
use stinger_sim::{resolve_scenario, Scenario, DEFAULT_SCENARIO};

/// Arguments of `stingerctl sim-mission`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  stingerctl sim-mission --scenario paper\n  stingerctl sim-mission --scenario paper --json\n  stingerctl sim-mission --scenario koutzi-x+061.0 --csv run.csv --plot fig5.svg\n  stingerctl sim-mission --scenario paper --mcap out/paper.mcap\n  stingerctl sim-mission --scenario my-tunnel.toml --release"
)]
pub struct Args {
    /// A built-in scenario name (paper, rectangle, circle, horseshoe, rough, koutzi-...) or a
    /// scenario TOML file.
    #[arg(long, default_value = DEFAULT_SCENARIO, value_name = "NAME_OR_FILE")]
    pub scenario: String,
    /// Override the scenario's `[placement] mode`: `plan` lets the bracing planner place the
    /// body and choose the side angles (also for a built-in scenario).
    #[arg(long, value_enum, value_name = "MODE")]
    pub place: Option<crate::mission_plan::Place>,
    /// Override the scenario's random seed (sensor noise).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Controller configuration TOML (thresholds, speeds, time-outs); default: the paper's.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Drill depth, millimetres.
    #[arg(long, default_value_t = 100.0)]
    pub depth_mm: f64,
    /// Drill thrust, newtons.
    #[arg(long, default_value_t = 1200.0)]
    pub thrust_n: f64,
    /// Release (retract and fold) after drilling, back to stowed.
    #[arg(long)]
    pub release: bool,
    /// Give up after this much simulated time, seconds (a hole at the thrust the brace allows
    /// may take several minutes).
    #[arg(long, default_value_t = 1500.0)]
    pub max_time_s: f64,
    /// Print one JSON object (outcome, phases, forces) instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Write the time series (100 Hz) to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Draw the paper's Figure 5 to this SVG file.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write the run as an MCAP recording (the channels of a recorded `stingerctl mission`:
    /// status, telemetry, events, the scene and the section; docs/recording.md).
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
}

fn load(args: &Args) -> Result<Scenario> {
    let mut scenario = resolve_scenario(&args.scenario)?;
    if let Some(place) = args.place {
        scenario.placement_mode = place.into();
    }
    Ok(match args.seed {
        Some(seed) => scenario.with_seed(seed),
        None => scenario,
    })
}

/// Run the subcommand: exit code 0 when the mission is done, 1 when it ends otherwise.
pub fn run(args: Args) -> Result<ExitCode> {
    if !(args.depth_mm > 0.0 && args.depth_mm.is_finite()) {
        bail!("--depth-mm {} is out of range: allowed > 0", args.depth_mm);
    }
    if !(args.max_time_s > 0.0 && args.max_time_s.is_finite()) {
        bail!(
            "--max-time-s {} is out of range: allowed > 0",
            args.max_time_s
        );
    }
    let depth_m = args.depth_mm / 1000.0;
    let asked = load(&args)?;
    let placed = match placement::resolve_for_depth(&asked, depth_m) {
        Ok(p) => p,
        Err(e) => {
            let Some(v) = crate::mission_plan::refused_report(&asked.name, depth_m, &e) else {
                return Err(e.into());
            };
            let text = if args.json {
                serde_json::to_string_pretty(&v)? + "\n"
            } else {
                format!("scenario {}: refused\n  {e}\n", asked.name)
            };
            crate::workspace_cmd::print_stdout(&text);
            return Ok(ExitCode::from(1));
        }
    };
    let scenario = &placed.scenario;
    let config = match &args.config {
        Some(path) => {
            let text =
                stinger_sim::input::read_bounded(path, stinger_sim::input::MAX_CONFIG_FILE_BYTES)
                    .with_context(|| format!("reading controller config {}", path.display()))?;
            ControllerConfig::from_toml_str(&text, &scenario.robot)?
        }
        None => ControllerConfig::default(),
    };
    let mut controller = Controller::new(config, scenario.robot.clone())?;
    controller.set_thrust_capacity_n(placed.thrust_capacity_n())?;
    let backend = SimBackend::new(scenario, 1e-3)?;
    let mut plan = paper_plan();
    if let Some(Command::Brace(b)) = plan.get_mut(0) {
        *b = placed.brace_args();
    }
    if let Some(Command::Drill(d)) = plan.get_mut(1) {
        *d = DrillArgs {
            depth_m,
            thrust_n: args.thrust_n,
            align_rad: None,
        };
    }
    if args.release {
        plan.push(Command::Release);
    }
    let options = RunOptions {
        max_time_s: args.max_time_s,
        ..Default::default()
    };
    let runner = Runner::new(backend, controller, plan, options)?;
    let report = match &args.mcap {
        Some(path) => {
            let (report, summary) = record::run_recorded(runner, path, scenario)
                .with_context(|| format!("recording {}", path.display()))?;
            crate::record_cmd::print_summary(path, &summary);
            report
        }
        None => runner.run(),
    };
    let drill = DrillSummary::of(&report, depth_m);
    let text = if args.json {
        let mut v = json_report(scenario, &report, &drill);
        if let Some(o) = v.as_object_mut() {
            o.insert("plan".into(), crate::mission_plan::plan_json(&placed));
        }
        serde_json::to_string_pretty(&v)? + "\n"
    } else {
        let line = crate::mission_plan::plan_line(&placed).unwrap_or_default();
        human(scenario, &report, &drill) + &line + if line.is_empty() { "" } else { "\n" }
    };
    crate::workspace_cmd::print_stdout(&text);
    if let Some(path) = &args.csv {
        write_csv(path, &report).with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        plot(path, &scenario.name, &report)
            .with_context(|| format!("drawing {}", path.display()))?;
    }
    Ok(match report.outcome {
        Outcome::Done { .. } if drill.drilled() => ExitCode::SUCCESS,
        _ => ExitCode::from(1),
    })
}
