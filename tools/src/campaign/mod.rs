//! `stingerctl campaign` and `stingerctl fleet`: several sites drilled by a fleet over Zenoh
//! (`docs/fleet.md`, "The campaign file and `stingerctl campaign` / `stingerctl fleet`").
//!
//! - [`runner`]: the campaign runner (one task per Stinger, the deployers as a pool).
//! - [`links`]: each Stinger's link: outages, the grace before it is lost, events received.
//! - [`peers`]: the deployment and support robots' goals, followed to their end.
//! - [`lost_reply`]: a goal command whose reply was lost with its link: arrived, or sent again.
//! - [`launch`]: the fleet's processes (agents, deployment and support robots) on loopback.
//! - [`secure_launch`]: the same fleet in secure mode (`stingerctl fleet --secure`).
//! - [`svg`]: the timeline (robots against campaign time) as SVG.
//! - [`bench`]: `stingerctl bench-fleet`, the campaign's speed and agents per machine.

pub mod bench;
pub mod launch;
pub mod links;
pub mod lost_reply;
pub mod peers;
pub mod runner;
pub mod secure_launch;
pub mod svg;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result};
use stinger_client::{Fleet, Mode, ZenohFlags, ZenohOptions};
use stinger_fleet::campaign::{Campaign, CampaignFile, CampaignReport};
use stinger_fleet::mine::Mine;
use stinger_proto::fleet::Role;

use crate::fleet::net::block_on;
use launch::{Processes, Programs};
pub use runner::{run_campaign, RunOptions};
pub use secure_launch::{SecureFleetCerts, SecureOptions};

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
    #[arg(long, default_value_t = runner::DEFAULT_LOST_AFTER.as_secs_f64())]
    pub lost_after_s: f64,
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
    #[arg(long, default_value_t = runner::DEFAULT_LOST_AFTER.as_secs_f64())]
    pub lost_after_s: f64,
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
}

/// A campaign file, its mine, and the campaign checked against it.
pub fn load(path: &Path) -> Result<(Campaign, Mine)> {
    let file = CampaignFile::from_file(path)?;
    let mine_path = file.mine_path(path);
    let mine = Mine::load(&mine_path).with_context(|| format!("mine of {}", path.display()))?;
    let campaign = file.resolve(path, &stinger_fleet::campaign::of_mine::sites_of(&mine))?;
    Ok((campaign, mine))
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

/// Runs `stingerctl campaign`.
pub fn campaign(args: CampaignArgs) -> Result<ExitCode> {
    let (campaign, mine) = load(&args.file)?;
    block_on(async move {
        let fleet = Fleet::connect(&args.zenoh.options(), &campaign.namespace).await?;
        let report = run_campaign(
            &fleet,
            &campaign,
            mine.depot_station_m,
            RunOptions {
                verbose: args.verbose,
                lost_after: Duration::from_secs_f64(args.lost_after_s.clamp(0.0, 86_400.0)),
            },
        )
        .await?;
        finish(&report, args.json, args.svg.as_deref())
    })
}

/// A simulated fleet running on this machine: its processes and a session on its router.
pub struct LocalFleet {
    /// The session the campaign runs on: the router's own in plain mode; in secure mode a
    /// client of the router as subject `mission-campaign` (a mission's rights, no more).
    pub fleet: Fleet,
    /// The robots' processes, by `role/id`.
    pub procs: Processes,
    /// The router's endpoint.
    pub endpoint: String,
    /// Secure mode: the certificates and configurations (removed on drop unless kept).
    pub certs: Option<SecureFleetCerts>,
    /// Secure mode: the router's session (this process), apart from the campaign's.
    pub router: Option<zenoh::Session>,
}

/// How to start a local fleet.
#[derive(Debug, Clone)]
pub struct LaunchOptions {
    /// The programs.
    pub programs: Programs,
    /// Time scale of every robot.
    pub time_scale: f64,
    /// Show the robots' log lines.
    pub robot_logs: bool,
    /// Extra arguments for every Stinger agent.
    pub agent_args: Vec<String>,
    /// Secure mode (`None`: a plain loopback network).
    pub secure: Option<SecureOptions>,
}

pub(crate) fn free_port() -> Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

/// The Zenoh flags of a child on the local fleet: a client of this process's router.
fn child_net(namespace: &str, endpoint: &str, time_scale: f64) -> Vec<String> {
    [
        "--namespace",
        namespace,
        "--mode",
        "client",
        "--connect",
        endpoint,
        "--no-scouting",
        "--time-scale",
        &time_scale.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// Starts the campaign's robots on this machine and waits for their liveliness tokens.
pub async fn start_fleet(campaign: &Campaign, options: &LaunchOptions) -> Result<LocalFleet> {
    let certs = match &options.secure {
        Some(secure) => Some(SecureFleetCerts::generate(campaign, secure)?),
        None => None,
    };
    let endpoint = match &certs {
        Some(c) => c.endpoint.clone(),
        None => format!("tcp/127.0.0.1:{}", free_port()?),
    };
    let session = ZenohOptions {
        mode: Mode::Router,
        listen: vec![endpoint.clone()],
        connect: vec![],
        config_file: certs.as_ref().map(|c| c.config(secure_launch::ROUTER)),
        no_scouting: true,
    }
    .open()
    .await?;
    let (fleet, router) = match &certs {
        // The campaign is a client of the router with a mission's rights: the router's own
        // session would bypass every check (it may do anything).
        Some(c) => (
            Fleet::connect(
                &ZenohOptions {
                    mode: Mode::Client,
                    listen: vec![],
                    connect: vec![endpoint.clone()],
                    config_file: Some(c.config(secure_launch::CAMPAIGN)),
                    no_scouting: true,
                },
                &campaign.namespace,
            )
            .await?,
            Some(session),
        ),
        None => (Fleet::from_session(session, &campaign.namespace)?, None),
    };
    let net = child_net(&campaign.namespace, &endpoint, options.time_scale);
    // Secure: each robot's own subject configuration (its certificate, password, the policy).
    let subject_net = |subject: &str| -> Vec<String> {
        let mut args = net.clone();
        if let Some(c) = &certs {
            args.extend([
                "--zenoh-config".into(),
                c.config(subject).display().to_string(),
            ]);
        }
        args
    };
    let mine = campaign
        .mine
        .canonicalize()
        .unwrap_or_else(|_| campaign.mine.clone());
    let mine = mine.display().to_string();
    let mut procs = Processes::default();
    let quiet = !options.robot_logs;
    for (i, id) in campaign.robots.stingers.iter().enumerate() {
        // The scenario only sets where the Stinger starts (stowed) and its world's constants:
        // the deployment robot puts it in each site's section (`sim/.../place`), which keeps
        // the rest. Not `paper`: its grip (2 N, for zero gravity) drops a body under gravity.
        let mut args: Vec<String> = ["--id", id, "--holder", "remote", "--scenario", "rectangle"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        args.extend(["--seed".to_string(), (i + 1).to_string()]);
        args.extend(subject_net(&format!("stinger-{id}")));
        args.extend(options.agent_args.iter().cloned());
        procs.procs.push(launch::Proc::spawn(
            &format!("stinger/{id}"),
            &options.programs.agent,
            &args,
            quiet,
        )?);
    }
    // The deployment and support robots take the same flags: their id, the mine, the network.
    let fleet_robots = [
        (
            "deployer",
            &options.programs.deployer,
            &campaign.robots.deployers,
        ),
        (
            "support",
            &options.programs.support,
            &campaign.robots.support,
        ),
    ];
    for (role, program, ids) in fleet_robots {
        for id in ids {
            let mut args: Vec<String> =
                vec!["--id".into(), id.clone(), "--mine".into(), mine.clone()];
            args.extend(subject_net(&format!("{role}-{id}")));
            procs.procs.push(launch::Proc::spawn(
                &format!("{role}/{id}"),
                program,
                &args,
                quiet,
            )?);
        }
    }
    let mut robots: Vec<(Role, String)> = Vec::new();
    robots.extend(
        campaign
            .robots
            .stingers
            .iter()
            .map(|i| (Role::Stinger, i.clone())),
    );
    robots.extend(
        campaign
            .robots
            .deployers
            .iter()
            .map(|i| (Role::Deployer, i.clone())),
    );
    robots.extend(
        campaign
            .robots
            .support
            .iter()
            .map(|i| (Role::Support, i.clone())),
    );
    launch::wait_for_tokens(
        fleet.session(),
        &campaign.namespace,
        &robots,
        Duration::from_secs(60),
        &mut procs,
    )
    .await?;
    Ok(LocalFleet {
        fleet,
        procs,
        endpoint,
        certs,
        router,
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
        let mut local = start_fleet(&campaign, &options).await?;
        if !args.json {
            if let Some(c) = &local.certs {
                println!(
                    "secure mode: certificates in {}{}; observe with --zenoh-config {}",
                    c.dir.display(),
                    if c.kept { "" } else { " (removed at the end)" },
                    c.config(secure_launch::OBSERVER).display()
                );
            }
            println!(
                "fleet up on {}: Stingers {}, deployers {}, support {} at {}x real time",
                local.endpoint,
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
            RunOptions {
                verbose: args.verbose,
                lost_after: Duration::from_secs_f64(args.lost_after_s.clamp(0.0, 86_400.0)),
            },
        )
        .await;
        local.procs.stop_all(Duration::from_secs(5));
        finish(&report?, args.json, args.svg.as_deref())
    })
}
