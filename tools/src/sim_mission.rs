//! `stingerctl sim-mission`: run a whole mission headless (controller and simulator in lockstep)
//! and report it: phases with start and duration, leg and bit forces at the end of each phase
//! beside the paper's values, or one JSON object; optionally the time series as CSV and the
//! paper's Figure 5 as an SVG (stacked force plots, force ratio, phases as coloured bands).

use anyhow::{bail, Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use plotters::prelude::*;
use serde_json::json;
use stinger_control::placement;
use stinger_control::runner::{paper_plan, MissionReport, Outcome, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::mission::{Command, DrillArgs, EventKind, GoalOutcome, Phase, Verb};
use stinger_sim::{resolve_scenario, Scenario, DEFAULT_SCENARIO};

/// Arguments of `stingerctl sim-mission`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  stingerctl sim-mission --scenario paper\n  stingerctl sim-mission --scenario paper --json\n  stingerctl sim-mission --scenario koutzi-x+061.0 --csv run.csv --plot fig5.svg\n  stingerctl sim-mission --scenario my-tunnel.toml --release"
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
}

/// The paper's forces at the end of a phase (central, left, right, bit), where this model is
/// comparable: the bracing phases. Its drilling forces (1000/273/261 N, bit 239 N) are not in
/// static balance for a drill coaxial with the central leg (docs/bracing.md).
fn paper_forces(phase: Phase) -> Option<([f64; 3], Option<f64>)> {
    match phase {
        Phase::InitialBracing => Some(([20.0, 10.0, 10.0], None)),
        Phase::HardBracing => Some(([280.0, 140.0, 140.0], None)),
        _ => None,
    }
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
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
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
    let report = Runner::new(backend, controller, plan, options)?.run();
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

/// What became of the hole: asked, reached, and why it stopped short.
#[derive(Debug, Clone, PartialEq)]
pub struct DrillSummary {
    /// Depth the plan asked for.
    pub depth_asked_m: f64,
    /// Deepest depth the drill reported.
    pub depth_reached_m: f64,
    /// The drill goal succeeded.
    pub succeeded: bool,
    /// Why the hole stopped short (a safety halt, or the fault that ended the run).
    pub halt_reason: Option<String>,
}

impl DrillSummary {
    /// Read the hole's fate from the run's events and samples.
    pub fn of(r: &MissionReport, depth_asked_m: f64) -> Self {
        let drill_goal = r.events.iter().find_map(|e| match e.kind {
            EventKind::GoalAccepted {
                goal_id,
                verb: Verb::Drill,
            } => Some(goal_id),
            _ => None,
        });
        let outcome = r.events.iter().find_map(|e| match e.kind {
            EventKind::GoalFinished {
                goal_id, outcome, ..
            } if Some(goal_id) == drill_goal => Some(outcome),
            _ => None,
        });
        let sampled = r
            .samples
            .iter()
            .map(|s| s.drill_depth_m)
            .fold(0.0, f64::max);
        let reported = r
            .events
            .iter()
            .filter_map(|e| match e.kind {
                EventKind::DrillDepthReached { depth_m } => Some(depth_m),
                EventKind::GoalFinished {
                    outcome: GoalOutcome::Halted { depth_m, .. },
                    ..
                } => Some(depth_m),
                _ => None,
            })
            .fold(sampled, f64::max);
        let halt_reason = match outcome {
            Some(GoalOutcome::Succeeded) => None,
            Some(GoalOutcome::Halted { halt, .. }) => Some(halt.to_string()),
            Some(GoalOutcome::Failed { fault }) => Some(fault.to_string()),
            Some(GoalOutcome::Cancelled) => Some("the drill goal was cancelled".into()),
            None => Some(match &r.outcome {
                Outcome::Fault { text, .. } => format!("no hole: {text}"),
                _ => "no hole: the drill never ran".into(),
            }),
        };
        Self {
            depth_asked_m,
            depth_reached_m: reported,
            succeeded: outcome == Some(GoalOutcome::Succeeded),
            halt_reason,
        }
    }

    /// The hole was drilled to its depth.
    pub fn drilled(&self) -> bool {
        self.succeeded
    }
}

fn outcome_words(o: &Outcome, drill: &DrillSummary) -> (String, Option<String>) {
    match o {
        Outcome::Done { .. } if !drill.drilled() => ("halted".into(), drill.halt_reason.clone()),
        Outcome::Done { .. } => ("done".into(), None),
        Outcome::Fault { reason, text } => (reason.name().into(), Some(text.clone())),
        Outcome::Rejected { rejection } => ("rejected".into(), Some(rejection.to_string())),
        Outcome::EStopped => ("estop".into(), None),
        Outcome::TimedOut { phase } => ("timed_out".into(), Some(format!("still in {phase}"))),
    }
}

/// The `--json` object.
pub fn json_report(
    scenario: &Scenario,
    r: &MissionReport,
    drill: &DrillSummary,
) -> serde_json::Value {
    let (outcome, reason) = outcome_words(&r.outcome, drill);
    let phases: Vec<_> = r
        .phases
        .iter()
        .map(|p| {
            json!({
                "name": p.phase.name(),
                "start_s": p.start_s,
                "duration_s": p.duration_s,
                "leg_force_n": {
                    "central": p.leg_force_n[0],
                    "left": p.leg_force_n[1],
                    "right": p.leg_force_n[2],
                },
                "bit_force_n": p.bit_force_n,
            })
        })
        .collect();
    json!({
        "scenario": scenario.name,
        "outcome": outcome,
        "reason": reason,
        "end_time_s": r.end_time_s,
        "phases": phases,
        "drill": {
            "depth_asked_m": drill.depth_asked_m,
            "depth_reached_m": drill.depth_reached_m,
            "halt_reason": drill.halt_reason,
        },
    })
}

/// The human-readable report: outcome, phases, and the force table beside the paper's values.
pub fn human(scenario: &Scenario, r: &MissionReport, drill: &DrillSummary) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let (outcome, reason) = outcome_words(&r.outcome, drill);
    let _ = writeln!(o, "scenario {}: {outcome}", scenario.name);
    if let Some(reason) = reason {
        let _ = writeln!(o, "  {reason}");
    }
    let _ = writeln!(o);
    let _ = writeln!(o, "{:<18} {:>9} {:>10}", "phase", "start s", "duration s");
    for p in &r.phases {
        let _ = writeln!(
            o,
            "{:<18} {:>9.2} {:>10.2}",
            p.phase.name(),
            p.start_s,
            p.duration_s
        );
    }
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "forces at the end of each phase, N (paper's Figure 5 bracing forces in brackets)"
    );
    let _ = writeln!(
        o,
        "{:<18} {:>16} {:>16} {:>16} {:>14}   split %",
        "phase", "central", "left", "right", "bit"
    );
    for p in &r.phases {
        let paper = paper_forces(p.phase);
        let cell = |v: f64, reference: Option<f64>| match reference {
            Some(x) => format!("{v:.0} [{x:.0}]"),
            None => format!("{v:.0}"),
        };
        let legs = p.leg_force_n;
        let total: f64 = legs.iter().map(|f| f.max(0.0)).sum();
        let split = if total > 1.0 {
            format!(
                "{:.0}/{:.0}/{:.0}",
                100.0 * legs[0].max(0.0) / total,
                100.0 * legs[1].max(0.0) / total,
                100.0 * legs[2].max(0.0) / total
            )
        } else {
            "-".into()
        };
        let _ = writeln!(
            o,
            "{:<18} {:>16} {:>16} {:>16} {:>14}   {split}",
            p.phase.name(),
            cell(legs[0], paper.map(|x| x.0[0])),
            cell(legs[1], paper.map(|x| x.0[1])),
            cell(legs[2], paper.map(|x| x.0[2])),
            cell(p.bit_force_n, paper.and_then(|x| x.1)),
        );
    }
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "hole: {:.1} of {:.1} mm{}",
        1000.0 * drill.depth_reached_m,
        1000.0 * drill.depth_asked_m,
        drill
            .halt_reason
            .as_ref()
            .map(|r| format!(" ({r})"))
            .unwrap_or_default()
    );
    o
}

fn write_csv(path: &Path, r: &MissionReport) -> Result<()> {
    crate::svg::ensure_parent(path)?;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        out,
        "time_s,phase,central_force_n,left_force_n,right_force_n,bit_force_n,central_share,left_share,right_share,central_length_m,left_length_m,right_length_m,left_angle_rad,right_angle_rad,drill_extension_m,drill_depth_m,drill_spin"
    )?;
    for s in &r.samples {
        let shares = shares(s.leg_force_n);
        writeln!(
            out,
            "{:.3},{},{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{}",
            s.time_s,
            s.phase.name(),
            s.leg_force_n[0],
            s.leg_force_n[1],
            s.leg_force_n[2],
            s.bit_force_n,
            shares[0],
            shares[1],
            shares[2],
            s.leg_length_m[0],
            s.leg_length_m[1],
            s.leg_length_m[2],
            s.side_angle_rad[0],
            s.side_angle_rad[1],
            s.drill_extension_m,
            s.drill_depth_m,
            u8::from(s.drill_spin)
        )?;
    }
    out.flush()?;
    Ok(())
}

/// How the load splits among the legs (fractions; zero while no leg pushes).
fn shares(f: [f64; 3]) -> [f64; 3] {
    let pos = f.map(|x| x.max(0.0));
    let total: f64 = pos.iter().sum();
    if total < 5.0 {
        [0.0; 3]
    } else {
        pos.map(|x| x / total)
    }
}

fn phase_colour(p: Phase) -> RGBColor {
    match p {
        Phase::Stowed | Phase::Held | Phase::Open => RGBColor(230, 230, 230),
        Phase::Opening => RGBColor(200, 220, 255),
        Phase::InitialBracing => RGBColor(200, 255, 200),
        Phase::HardBracing => RGBColor(255, 240, 180),
        Phase::HandingOver => RGBColor(235, 250, 215),
        Phase::Braced => RGBColor(220, 245, 245),
        Phase::DrillAligning | Phase::DrillApproaching => RGBColor(240, 210, 255),
        Phase::Drilling => RGBColor(255, 205, 205),
        Phase::DrillRetracting => RGBColor(255, 225, 200),
        Phase::Releasing | Phase::Aborting => RGBColor(215, 215, 240),
        Phase::EStop | Phase::Fault => RGBColor(255, 150, 150),
    }
}

/// Reads one plotted quantity from a sample.
type SampleValue = Box<dyn Fn(&stinger_control::runner::Sample) -> f64>;

/// Draw Figure 5: one panel per leg and the bit, then the force ratio; phases as bands.
pub fn plot(path: &Path, title: &str, r: &MissionReport) -> Result<()> {
    if path.extension().and_then(|e| e.to_str()) != Some("svg") {
        bail!(
            "--plot {}: only SVG output is supported (give a .svg file)",
            path.display()
        );
    }
    let end = r.end_time_s.max(1.0);
    crate::svg::ensure_parent(path)?;
    let root = SVGBackend::new(path, (1000, 1100)).into_drawing_area();
    root.fill(&WHITE)?;
    let (head, body) = root.split_vertically(40);
    head.titled(
        &format!("Stinger sim-mission: {title} (Figure 5)"),
        ("sans-serif", 22),
    )?;
    let panels = body.split_evenly((5, 1));
    let series: [(&str, RGBColor, SampleValue); 4] = [
        (
            "central leg force [N]",
            BLUE,
            Box::new(|s| s.leg_force_n[0]),
        ),
        (
            "left leg force [N]",
            RGBColor(0, 140, 0),
            Box::new(|s| s.leg_force_n[1]),
        ),
        (
            "right leg force [N]",
            RGBColor(200, 120, 0),
            Box::new(|s| s.leg_force_n[2]),
        ),
        ("bit force [N]", RED, Box::new(|s| s.bit_force_n)),
    ];
    for (area, (label, colour, value)) in panels.iter().zip(series.iter()) {
        let top = r.samples.iter().map(value).fold(10.0f64, f64::max) * 1.1;
        let mut chart = ChartBuilder::on(area)
            .margin(6)
            .x_label_area_size(22)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..end, 0.0..top)?;
        chart
            .configure_mesh()
            .y_desc(*label)
            .light_line_style(WHITE)
            .draw()?;
        draw_bands(&mut chart, r, top)?;
        if std::ptr::eq(area, &panels[0]) {
            // Name each band once, on the top panel.
            chart.draw_series(
                r.phases
                    .iter()
                    .filter(|p| p.duration_s > 0.02 * end)
                    .map(|p| {
                        Text::new(
                            p.phase.name().to_string(),
                            (p.start_s + 0.005 * end, top * 0.93),
                            ("sans-serif", 11),
                        )
                    }),
            )?;
        }
        chart.draw_series(LineSeries::new(
            r.samples.iter().map(|s| (s.time_s, value(s))),
            colour,
        ))?;
    }
    let mut chart = ChartBuilder::on(&panels[4])
        .margin(6)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..end, 0.0..100.0)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("force ratio [%]")
        .light_line_style(WHITE)
        .draw()?;
    draw_bands(&mut chart, r, 100.0)?;
    for (i, (name, colour)) in [
        ("central", BLUE),
        ("left", RGBColor(0, 140, 0)),
        ("right", RGBColor(200, 120, 0)),
    ]
    .into_iter()
    .enumerate()
    {
        chart
            .draw_series(LineSeries::new(
                r.samples
                    .iter()
                    .map(|s| (s.time_s, 100.0 * shares(s.leg_force_n)[i])),
                colour,
            ))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_bands(chart: &mut Chart<'_, '_>, r: &MissionReport, top: f64) -> Result<()> {
    chart.draw_series(r.phases.iter().filter(|p| p.duration_s > 0.0).map(|p| {
        Rectangle::new(
            [(p.start_s, 0.0), (p.start_s + p.duration_s, top)],
            phase_colour(p.phase).mix(0.6).filled(),
        )
    }))?;
    Ok(())
}
