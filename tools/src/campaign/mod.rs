//! `stingerctl campaign` and `stingerctl fleet`: several sites drilled by a fleet over Zenoh
//! (`docs/fleet.md`, "The campaign file and `stingerctl campaign` / `stingerctl fleet`").
//!
//! The campaign itself (runner, the local fleet's launch, the timeline) is `stinger-campaign`;
//! these are its commands.
//!
//! - [`bench`]: `stingerctl bench-fleet`, the campaign's speed and agents per machine.
//! - [`bench_zone`]: `stingerctl bench-zone`, how soon a zone stop has stopped every robot.

pub mod bench;
pub mod bench_zone;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use stinger_campaign::launch::Programs;
use stinger_campaign::local::{load, start_fleet_with_routers, LaunchOptions};
use stinger_campaign::runner::{self, run_campaign, RunOptions};
use stinger_campaign::secure_launch::{self, SecureOptions};
use stinger_campaign::svg;
use stinger_client::{Fleet, ZenohFlags};
use stinger_fleet::campaign::CampaignReport;
use stinger_node::gate::serve_gate;

use crate::fleet::net::block_on;

/// Exit code: a site failed (or was skipped without a reason).
pub const EXIT_SITE_FAILED: u8 = 1;

/// Run a campaign file (sites, robots, rules) against a running fleet (`stingerctl campaign`).
///
/// A site is drilled by one Stinger at a time: a deployment robot grips the Stinger (releasing
/// it first where it is braced), lifts it, places it at the site with the bracing planner's plan,
/// the Stinger braces (the hand-over lets the deployer go) and drills. A site the planner refuses
/// is skipped with its reason; a Stinger that faults is recovered and its site failed; one that
/// disappears is out of the campaign. Exit code 0 when every site was drilled or skipped with a
/// reason, 1 when one failed, 2 when the tool could not run (bad file, no fleet).
#[derive(clap::Args, Debug, Clone)]
pub struct CampaignArgs {
    /// The campaign file (TOML; docs/fleet.md "The campaign file").
    #[arg(long)]
    pub file: PathBuf,
    /// Print the report as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Draw the timeline (robots against campaign time) into this SVG file.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Print each step as it happens (to stderr).
    #[arg(long)]
    pub verbose: bool,
    /// Seconds a Stinger may be unreachable (its liveliness token gone) before its site is
    /// failed and the campaign goes on without it.
    #[arg(long, default_value_t = runner::DEFAULT_LOST_AFTER.as_secs_f64(), value_parser = crate::seconds::wait_s)]
    pub lost_after_s: f64,
    /// Seconds the campaign waits for a zone stop holding its robots to be cleared before the
    /// step it stopped fails.
    #[arg(long, default_value_t = runner::DEFAULT_ZONE_WAIT.as_secs_f64(), value_parser = crate::seconds::wait_s)]
    pub zone_wait_s: f64,
    /// How to join the fleet's Zenoh network.
    #[command(flatten)]
    pub zenoh: ZenohFlags,
}

/// Start a whole simulated fleet on this machine and run a campaign file (`stingerctl fleet`).
///
/// The Stinger agents (simulator backend, remote holder, starting stowed), the deployment and
/// support robots are started as processes (the programs beside stingerctl), on loopback through
/// this program's Zenoh router (a free port, scouting off); once every robot's liveliness token
/// is there the campaign runs, then every process is stopped (SIGINT, then killed). Same report
/// and exit codes as `stingerctl campaign`. With `--secure`, the fleet's certificates are made
/// first (the router as hub, the campaign as subject `mission-campaign`) and every process runs
/// with its subject's `--zenoh-config` (docs/security.md).
#[derive(clap::Args, Debug, Clone)]
pub struct FleetArgs {
    /// The campaign file (TOML; docs/fleet.md "The campaign file").
    #[arg(long)]
    pub file: PathBuf,
    /// Run this many times faster than real time (default: the campaign file's).
    #[arg(long)]
    pub time_scale: Option<f64>,
    /// Print the report as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Draw the timeline into this SVG file.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Print each step as it happens (to stderr).
    #[arg(long)]
    pub verbose: bool,
    /// Seconds a Stinger may be unreachable before its site is failed.
    #[arg(long, default_value_t = runner::DEFAULT_LOST_AFTER.as_secs_f64(), value_parser = crate::seconds::wait_s)]
    pub lost_after_s: f64,
    /// Seconds the campaign waits for a zone stop holding its robots to be cleared before the
    /// step it stopped fails.
    #[arg(long, default_value_t = runner::DEFAULT_ZONE_WAIT.as_secs_f64(), value_parser = crate::seconds::wait_s)]
    pub zone_wait_s: f64,
    /// Where the robot programs are (default: beside stingerctl).
    #[arg(long)]
    pub bin_dir: Option<PathBuf>,
    /// Show the robots' own log lines (stderr).
    #[arg(long)]
    pub robot_logs: bool,
    /// Secure mode: TLS with client certificates, passwords and the fleet's access control
    /// (certificates made by `stingerctl certs` for every robot, this router `router-hub`, the
    /// campaign `mission-campaign` and an observer `observer-viewer`).
    #[arg(long)]
    pub secure: bool,
    /// With --secure: write the certificates here and keep them (the observer's configuration
    /// watches the fleet while it runs); default: a temporary directory, removed at the end.
    #[arg(long, value_name = "DIR", requires = "secure")]
    pub certs: Option<PathBuf>,
    /// Zenoh routers in this process, meshed (1 to 16): the robots spread round them, each a
    /// client of every router with its home router first, the campaign on the first (plain
    /// mode only; docs/fleet.md, "A mesh of routers").
    #[arg(long, default_value_t = 1, conflicts_with = "secure")]
    pub routers: usize,
    /// Record the whole fleet (every robot's status, telemetry, events, the scene, and the
    /// campaign's report at the end) into this MCAP file (docs/recording.md).
    #[arg(long)]
    pub mcap: Option<PathBuf>,
}

/// Prints the report (table or JSON), draws the timeline, and says the exit code.
pub fn finish(report: &CampaignReport, json: bool, svg: Option<&Path>) -> Result<ExitCode> {
    if json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        print!("{}", report.table());
    }
    if let Some(path) = svg {
        svg::draw_timeline(
            path,
            &format!("campaign {}: robots against campaign time", report.name),
            &report.timeline,
        )?;
        if !json {
            println!("timeline drawn in {}", path.display());
        }
    }
    Ok(if report.succeeded() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_SITE_FAILED)
    })
}

/// How long a gate of `stingerctl fleet` gathers the robots' answers to its stops.
const GATE_ANSWER_WITHIN: Duration = Duration::from_secs(2);

/// The runner's options from the flags (each checked by [`crate::seconds::wait_s`]).
fn run_options(verbose: bool, lost_after_s: f64, zone_wait_s: f64) -> RunOptions {
    RunOptions {
        verbose,
        lost_after: Duration::from_secs_f64(lost_after_s),
        zone_wait: Duration::from_secs_f64(zone_wait_s),
    }
}

/// Runs `stingerctl campaign`.
pub fn campaign(args: CampaignArgs) -> Result<ExitCode> {
    let (campaign, mine) = load(&args.file)?;
    block_on(async move {
        let fleet = Fleet::connect(&args.zenoh.options(), &campaign.namespace).await?;
        let report = run_campaign(
            &fleet,
            &campaign,
            mine.depot_station_m,
            run_options(args.verbose, args.lost_after_s, args.zone_wait_s),
        )
        .await?;
        finish(&report, args.json, args.svg.as_deref())
    })
}

/// Runs `stingerctl fleet`.
pub fn fleet(args: FleetArgs) -> Result<ExitCode> {
    let (mut campaign, mine) = load(&args.file)?;
    if let Some(x) = args.time_scale {
        anyhow::ensure!(
            x.is_finite() && (0.01..=1000.0).contains(&x),
            "--time-scale {x} is out of range; allowed [0.01, 1000]"
        );
        campaign.time_scale = x;
    }
    let gates = mine.gates();
    let programs = match &args.bin_dir {
        Some(dir) => Programs::in_dir(dir)?,
        None => Programs::beside_current_exe()?,
    };
    block_on(async move {
        let options = LaunchOptions {
            programs,
            time_scale: campaign.time_scale,
            robot_logs: args.robot_logs,
            agent_args: vec![],
            secure: args.secure.then(|| SecureOptions {
                certs: args.certs.clone(),
            }),
        };
        let mut local = start_fleet_with_routers(&campaign, &options, args.routers).await?;
        // The mine's gates run on the campaign's session (a mission's, in secure mode).
        let mut gate_devices = Vec::new();
        for g in &gates {
            let spec = g.spec(crate::fleet::gate_cmd::DEFAULT_GATE_MARGIN_M);
            gate_devices.push(serve_gate(&local.fleet, spec, GATE_ANSWER_WITHIN).await?);
        }
        let mcap = match &args.mcap {
            Some(path) => Some(
                crate::record_cmd::start(local.fleet.session(), local.fleet.namespace(), path)
                    .await?,
            ),
            None => None,
        };
        if !args.json {
            if let Some(c) = &local.certs {
                println!(
                    "secure mode: certificates in {}{}; observe with --zenoh-config {}",
                    c.dir.display(),
                    if c.kept { "" } else { " (removed at the end)" },
                    c.config(secure_launch::OBSERVER).display()
                );
            }
            let on = match &local.mesh {
                Some(m) if m.len() > 1 => {
                    format!("{} meshed routers ({})", m.len(), m.endpoints.join(", "))
                }
                _ => local.endpoint.clone(),
            };
            for g in &gates {
                let zones: Vec<_> = g.zones.iter().map(|z| z.name.as_str()).collect();
                println!(
                    "gate {} at {:.1} m stops {} (stingerctl gate trip {})",
                    g.name,
                    g.station_m,
                    zones.join(", "),
                    g.name
                );
            }
            println!(
                "fleet up on {}: Stingers {}, deployers {}, support {} at {}x real time",
                on,
                campaign.robots.stingers.join(", "),
                campaign.robots.deployers.join(", "),
                if campaign.robots.support.is_empty() {
                    "none".to_string()
                } else {
                    campaign.robots.support.join(", ")
                },
                campaign.time_scale
            );
        }
        let report = run_campaign(
            &local.fleet,
            &campaign,
            mine.depot_station_m,
            run_options(args.verbose, args.lost_after_s, args.zone_wait_s),
        )
        .await;
        drop(gate_devices);
        local.procs.stop_all(Duration::from_secs(5));
        let report = report?;
        if let (Some(recorder), Some(path)) = (mcap, &args.mcap) {
            recorder.add("campaign/report", serde_json::to_value(&report)?)?;
            crate::record_cmd::print_summary(path, &recorder.stop().await?);
        }
        finish(&report, args.json, args.svg.as_deref())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wait_flags_reach_the_runner_and_bad_ones_stop_the_command() {
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            args: CampaignArgs,
        }
        let cli = Cli::try_parse_from(["x", "--file", "c.toml", "--zone-wait-s", "12"]).unwrap();
        let o = run_options(false, cli.args.lost_after_s, cli.args.zone_wait_s);
        assert_eq!(o.zone_wait, Duration::from_secs(12));
        assert_eq!(o.lost_after, runner::DEFAULT_LOST_AFTER);
        let e = Cli::try_parse_from(["x", "--file", "c.toml", "--lost-after-s", "NaN"])
            .err()
            .expect("NaN refused");
        assert!(e.to_string().contains("--lost-after-s"), "{e}");
    }
}
