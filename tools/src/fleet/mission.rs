//! `stingerctl mission`: the full mission over the network. Starts the `stinger-agent` program
//! on the simulator (its own process and Zenoh session, listening on loopback; built first when
//! run by `cargo run`) and drives it from this program's session through open, brace, drill and release, printing each phase as it happens;
//! then prints the forces per phase beside the paper's, writes the force series, and says how the
//! mission ended: each goal's outcome as the robot reported it (succeeded, halted with the reason,
//! failed, cancelled). The exit code is 0 only when every goal succeeded.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use serde::Serialize;
use stinger_client::ClientError;
use stinger_client::{Mode, ZenohOptions};
use stinger_proto::mission::{BraceArgs, Event, EventKind, GoalOutcome, OpenArgs, Phase};
use stinger_proto::wire::{EventBody, GoalState, GoalStatus, TelemetrySample};

use super::net::{block_on, exit_for, EXIT_REJECTED};

mod forces;
use forces::{as_report, force_rows, write_csv};
pub use forces::{paper_rows, print_table, ForceRow};

/// The agent's serial link time-out on the firmware in simavr, ms (a real robot's: 100).
const HIL_LINK_TIMEOUT_MS: u32 = 500;

/// Where the mission's agent writes its log (under `out/`, ignored by git).
const AGENT_LOG: &str = "out/mission-agent.log";

/// `stingerctl mission`.
#[derive(clap::Args, Debug)]
pub struct MissionArgs {
    /// The simulator runs this many times faster than real time.
    #[arg(long, default_value_t = 20.0)]
    pub time_scale: f64,
    /// The simulator's scenario (built-in name or file).
    #[arg(long, default_value = stinger_sim::DEFAULT_SCENARIO)]
    pub scenario: String,
    /// Hole depth, millimetres.
    #[arg(long, default_value_t = 50.0)]
    pub depth_mm: f64,
    /// Axial thrust on the bit, newtons (held within what the brace can take).
    #[arg(long, default_value_t = 1200.0)]
    pub thrust_n: f64,
    /// Where to write the force series (CSV: time, phase, leg and bit forces).
    #[arg(long, default_value = "out/mission-forces.csv")]
    pub csv: PathBuf,
    /// Where to write the force plot (SVG, the layout of the paper's Figure 5, drawn by
    /// `sim-mission`'s plotter).
    #[arg(long, default_value = "out/mission-forces.svg")]
    pub plot: PathBuf,
    /// Print the table as JSON instead (the progress lines then go to standard error).
    #[arg(long)]
    pub json: bool,
    /// What the agent drives: the simulator, or the firmware (firmware/) in simavr in the loop
    /// with the simulator, over the agent's serial backend.
    #[arg(long, value_enum, default_value_t = MissionBackend::Sim)]
    pub backend: MissionBackend,
    /// With `--backend firmware`: AVR time runs this many times faster than wall time.
    #[arg(long, default_value_t = 1.0)]
    pub firmware_time_scale: f64,
    /// Record the mission (the robot's status, telemetry, events and scene) into this MCAP
    /// file (docs/recording.md).
    #[arg(long)]
    pub mcap: Option<PathBuf>,
}

/// What `stingerctl mission` runs the agent on.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionBackend {
    /// The simulator in the agent.
    Sim,
    /// The firmware in simavr, over a pseudo-terminal.
    Firmware,
}

/// How one step of the mission ended.
#[derive(Debug, Clone, Serialize)]
pub struct StepResult {
    /// The verb's name.
    pub step: &'static str,
    /// The goal as the robot reported its end; `None` when the command was refused.
    pub goal: Option<GoalStatus>,
    /// The refusal, when the command was refused.
    pub rejected: Option<String>,
}

impl StepResult {
    fn succeeded(&self) -> bool {
        self.goal
            .as_ref()
            .is_some_and(|g| g.state == GoalState::Succeeded)
    }

    /// The step in words: its state and why.
    pub fn words(&self) -> String {
        match (&self.goal, &self.rejected) {
            (Some(g), _) => match g.outcome {
                Some(GoalOutcome::Succeeded) | None => g.state.name().to_string(),
                Some(_) => g.message.clone(),
            },
            (None, Some(r)) => format!("rejected ({r})"),
            (None, None) => "not run".into(),
        }
    }
}

/// The mission's outcome in words and its exit code: success only when every step succeeded;
/// otherwise the first step that did not, with its reason, and that step's exit code.
pub fn verdict(steps: &[StepResult]) -> (String, ExitCode) {
    match steps.iter().find(|s| !s.succeeded()) {
        None if !steps.is_empty() => ("succeeded".into(), ExitCode::SUCCESS),
        None => ("nothing run".into(), ExitCode::from(EXIT_REJECTED)),
        Some(s) => {
            let code = match &s.goal {
                Some(g) => exit_for(g.state),
                None => ExitCode::from(EXIT_REJECTED),
            };
            (format!("{}: {}", s.step, s.words()), code)
        }
    }
}

/// Runs `mission`.
pub fn run(args: MissionArgs) -> anyhow::Result<ExitCode> {
    block_on(mission(args))
}

async fn mission(args: MissionArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let port = stinger_campaign::free_port()?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    anyhow::ensure!(
        args.time_scale.is_finite() && (0.01..=1000.0).contains(&args.time_scale),
        "--time-scale {} is out of range; allowed [0.01, 1000]",
        args.time_scale
    );
    let firmware = match args.backend {
        MissionBackend::Sim => None,
        MissionBackend::Firmware => Some(super::firmware_rig::FirmwareRig::start(
            &args.scenario,
            args.firmware_time_scale,
        )?),
    };
    let mut agent = start_agent(&args, &endpoint, firmware.as_ref())?;
    let options = ZenohOptions::loopback(Mode::Peer, vec![], vec![endpoint]);
    let fleet = stinger_client::Fleet::connect(&options, "fleet").await?;
    let mcap = match &args.mcap {
        Some(path) => {
            let recorder = crate::record_cmd::start(fleet.session(), "fleet", path).await?;
            add_section(&recorder, &args.scenario);
            Some(recorder)
        }
        None => None,
    };
    let robot = fleet.wait_for_robot("s1", Duration::from_secs(30)).await?;
    let printer = print_phases(robot.events().await?, Progress::for_args(&args));
    let recorder = record_telemetry(robot.telemetry(4096).await?);

    let steps = run_plan(&robot, mission_plan(&args), Progress::for_args(&args)).await?;
    let (outcome, exit) = verdict(&steps);
    // Let the last events and samples arrive, then stop the agent (its last event ends the
    // printer).
    tokio::time::sleep(Duration::from_millis(200)).await;
    let stopped = tokio::task::spawn_blocking(move || agent.stop(Duration::from_secs(10))).await?;
    if !stopped {
        eprintln!("warning: the agent did not stop within 10 s of SIGINT and was killed");
    }
    if let Some(f) = firmware {
        super::firmware_rig::print_stats(&f.stop()?);
    }
    if let (Some(recorder), Some(path)) = (mcap, &args.mcap) {
        crate::record_cmd::print_summary(path, &recorder.stop().await?);
    }
    let (at_end_of, controller_events) =
        tokio::time::timeout(Duration::from_secs(5), printer).await??;
    drop(robot);
    drop(fleet);
    let samples = tokio::time::timeout(Duration::from_secs(5), recorder)
        .await
        .unwrap_or(Ok(Vec::new()))
        .unwrap_or_default();

    let rows = force_rows(&at_end_of, &samples);
    if args.json {
        let report = serde_json::json!({
            "outcome": outcome,
            "succeeded": steps.iter().all(StepResult::succeeded) && !steps.is_empty(),
            "goals": steps,
            "forces": rows,
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&rows);
    }
    write_csv(&args.csv, &samples)?;
    let report = as_report(&samples, controller_events);
    crate::sim_mission::plot(&args.plot, "full mission over Zenoh", &report)?;
    Progress::for_args(&args).line(format_args!(
        "\nforce series ({} samples) written to {} and plotted in {}; mission took {:.1} s of wall clock",
        samples.len(),
        args.csv.display(),
        args.plot.display(),
        started.elapsed().as_secs_f64()
    ));
    if !args.json {
        println!("mission: {outcome}");
    }
    Ok(exit)
}

/// Starts the `stinger-agent` program as robot `s1`, listening on `endpoint`: on the simulator,
/// or on the firmware's pseudo-terminal (whose clock then paces it).
fn start_agent(
    args: &MissionArgs,
    endpoint: &str,
    firmware: Option<&super::firmware_rig::FirmwareRig>,
) -> anyhow::Result<stinger_campaign::launch::Proc> {
    let program = stinger_campaign::launch::program_built("stinger-agent", "stinger-agent")?;
    // On serial the firmware's clock paces the agent.
    let time_scale = if firmware.is_some() {
        1.0
    } else {
        args.time_scale
    };
    let mut agent_args: Vec<String> = [
        "--id",
        "s1",
        "--listen",
        endpoint,
        "--no-scouting",
        "--time-scale",
        &time_scale.to_string(),
        "--scenario",
        &args.scenario,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if let Some(f) = firmware {
        agent_args.extend([
            "--backend".into(),
            "serial".into(),
            "--port".into(),
            f.path.clone(),
            // The simulated firmware shares this machine: a busy one stalled the rig's thread
            // 100 ms (never the firmware's clock, which stalls with it). The firmware's own
            // 200 ms watchdog, in AVR time, still stops every motor if the agent goes quiet.
            "--link-timeout-ms".into(),
            HIL_LINK_TIMEOUT_MS.to_string(),
        ]);
    }
    let agent = stinger_campaign::launch::Proc::spawn_logging(
        "stinger/s1",
        &program,
        &agent_args,
        Path::new(AGENT_LOG),
    )?;
    let progress = Progress::for_args(args);
    match firmware {
        Some(f) => progress.line(format_args!(
            "agent s1 on the firmware over {} ({} scenario), listening on {endpoint}; its log: {AGENT_LOG}",
            f.path, args.scenario
        )),
        None => progress.line(format_args!(
            "agent s1 on the simulator ({} scenario, {}x real time), listening on {endpoint}; its log: {AGENT_LOG}",
            args.scenario, args.time_scale
        )),
    }
    Ok(agent)
}

/// Where the mission's progress lines go: standard output, or standard error under `--json`
/// (whose standard output is the one JSON object).
#[derive(Debug, Clone, Copy)]
struct Progress {
    to_stderr: bool,
}

impl Progress {
    fn for_args(args: &MissionArgs) -> Self {
        Self {
            to_stderr: args.json,
        }
    }

    fn line(self, text: std::fmt::Arguments<'_>) {
        if self.to_stderr {
            eprintln!("{text}");
        } else {
            println!("{text}");
        }
    }
}

/// What the phase printer hands back: the leg forces as each phase ended, and the controller's
/// events as received.
type PhaseLog = (Vec<(Phase, [f64; 3])>, Vec<Event>);

/// Prints the phases and the notable events as they happen (until the agent says it stops)
/// and keeps the forces at the end of each phase.
fn print_phases(
    mut events: stinger_client::EventStream,
    progress: Progress,
) -> tokio::task::JoinHandle<PhaseLog> {
    tokio::spawn(async move {
        let mut at_end_of = Vec::new();
        let mut controller_events = Vec::new();
        loop {
            let e = match events.next().await {
                Ok(e) => e,
                Err(ClientError::EventsMissed { count }) => {
                    eprintln!("warning: {count} event(s) lost");
                    continue;
                }
                Err(_) => break,
            };
            if let EventBody::Controller(kind) = e.event {
                controller_events.push(Event {
                    time_s: e.time_s,
                    seq: controller_events.len() as u64,
                    kind,
                });
            }
            match e.event {
                EventBody::Controller(EventKind::PhaseChanged { from, to }) => {
                    progress.line(format_args!(
                        "[{:>7.2} s] {:<17} -> {}",
                        e.time_s,
                        from.name(),
                        to.name()
                    ));
                    at_end_of.push((from, e.leg_force_n));
                }
                EventBody::Controller(
                    k @ (EventKind::LegContact { .. }
                    | EventKind::LegHardBraced { .. }
                    | EventKind::DrillContact { .. }
                    | EventKind::SafetyHalt { .. }
                    | EventKind::DrillDepthReached { .. }
                    | EventKind::Fault { .. }),
                ) => {
                    let _ = k;
                    progress.line(format_args!("[{:>7.2} s]   {}", e.time_s, e.text));
                }
                EventBody::Agent(stinger_proto::wire::AgentEvent::Stopping { .. }) => break,
                _ => {}
            }
        }
        (at_end_of, controller_events)
    })
}

/// Keeps every telemetry sample until the stream ends.
fn record_telemetry(
    mut telemetry: stinger_client::TelemetryStream,
) -> tokio::task::JoinHandle<Vec<TelemetrySample>> {
    tokio::spawn(async move {
        let mut samples: Vec<TelemetrySample> = Vec::new();
        while let Ok(s) = telemetry.next().await {
            samples.push(s);
        }
        samples
    })
}

/// Adds the agent's section to the recording, placed as the agent places it (the scenario's
/// placement, or the planner's); a scenario that does not resolve is the agent's to refuse, and
/// the recording goes on without its section.
fn add_section(recorder: &stinger_record::Recorder, scenario: &str) {
    let placed = stinger_sim::resolve_scenario(scenario)
        .map_err(anyhow::Error::from)
        .and_then(|s| Ok(stinger_control::placement::resolve(&s)?));
    let added = placed.and_then(|p| {
        let section = serde_json::to_value(crate::record_cmd::section_of(&p.scenario))?;
        Ok(recorder.add("stinger/s1/section", section)?)
    });
    if let Err(e) = added {
        tracing::warn!("the recording has no section: {e}");
    }
}

/// The mission's commands in order: open, brace, drill the asked hole, release.
fn mission_plan(args: &MissionArgs) -> [(&'static str, stinger_proto::mission::Command); 4] {
    [
        (
            "open",
            stinger_proto::mission::Command::Open(OpenArgs::default()),
        ),
        (
            "brace",
            stinger_proto::mission::Command::Brace(BraceArgs::default()),
        ),
        (
            "drill",
            stinger_proto::mission::Command::Drill(stinger_proto::mission::DrillArgs {
                depth_m: args.depth_mm / 1000.0,
                thrust_n: args.thrust_n,
                align_rad: None,
            }),
        ),
        ("release", stinger_proto::mission::Command::Release),
    ]
}

/// Sends each command and follows its goal to the end, printing how it ended; stops at a
/// refusal, or at a goal that neither succeeded nor halted.
async fn run_plan(
    robot: &stinger_client::Robot,
    plan: [(&'static str, stinger_proto::mission::Command); 4],
    progress: Progress,
) -> anyhow::Result<Vec<StepResult>> {
    let mut steps = Vec::new();
    for (name, command) in plan {
        let goal = match robot.command(command).await {
            Ok(Some(g)) => g,
            Ok(None) => anyhow::bail!("{name} accepted without a goal"),
            Err(e) => {
                steps.push(StepResult {
                    step: name,
                    goal: None,
                    rejected: Some(e.to_string()),
                });
                break;
            }
        };
        let end = robot.wait_goal(goal, Duration::from_secs(600)).await?;
        let step = StepResult {
            step: name,
            goal: Some(end),
            rejected: None,
        };
        progress.line(format_args!("{name}: {}", step.words()));
        // A halted drill leaves the robot braced and safe: release it still. Anything else
        // (a fault, a cancel) leaves it where it is for a person to look at.
        let go_on = step
            .goal
            .as_ref()
            .is_some_and(|g| matches!(g.state, GoalState::Succeeded | GoalState::Halted));
        steps.push(step);
        if !go_on {
            break;
        }
    }
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;
    use stinger_proto::mission::{GoalId, SafetyHalt, Verb};

    fn ended(step: &'static str, verb: Verb, outcome: GoalOutcome) -> StepResult {
        StepResult {
            step,
            goal: Some(GoalStatus::finished(GoalId(1), verb, outcome)),
            rejected: None,
        }
    }

    #[test]
    fn a_mission_succeeds_only_when_every_goal_did() {
        let all = vec![
            ended("open", Verb::Open, GoalOutcome::Succeeded),
            ended("brace", Verb::Brace, GoalOutcome::Succeeded),
        ];
        let (words, code) = verdict(&all);
        assert_eq!((words.as_str(), code), ("succeeded", ExitCode::SUCCESS));

        let halt = SafetyHalt::LegOverload {
            leg: stinger_proto::Leg::Central,
            force_n: 1001.0,
        };
        let halted = vec![
            ended("brace", Verb::Brace, GoalOutcome::Succeeded),
            ended(
                "drill",
                Verb::Drill,
                GoalOutcome::Halted {
                    halt,
                    depth_m: 0.01,
                },
            ),
            ended("release", Verb::Release, GoalOutcome::Succeeded),
        ];
        let (words, code) = verdict(&halted);
        assert!(words.starts_with("drill: halted ("), "{words}");
        assert!(words.contains(&halt.to_string()), "{words}");
        assert_eq!(code, exit_for(GoalState::Halted));

        let cancelled = vec![ended("open", Verb::Open, GoalOutcome::Cancelled)];
        assert_eq!(verdict(&cancelled).1, exit_for(GoalState::Cancelled));

        let refused = vec![StepResult {
            step: "drill",
            goal: None,
            rejected: Some("wrong_phase: not braced".into()),
        }];
        let (words, code) = verdict(&refused);
        assert!(words.contains("rejected (wrong_phase"), "{words}");
        assert_eq!(code, ExitCode::from(EXIT_REJECTED));
    }
}
