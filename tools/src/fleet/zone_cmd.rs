//! `stingerctl zone stop ZONE` and `stingerctl zone clear ZONE` (`docs/fleet.md`, "Zone
//! stop"): the zone's extent read from the mine file's layout (or given), the order sent to
//! every robot at once, each robot's answer printed, and the robots present that did not
//! answer named. Exit 0 when every robot present answered, 1 when some did not (or an answer
//! came from a session that does not speak for its robot), 7 when a robot refused the order.

use std::path::PathBuf;
use std::process::ExitCode;

use stinger_fleet::mine::{koutzi_sample, Mine};
use stinger_fleet::traffic::zones::Drift;
use stinger_proto::zone::{ZoneAction, ZoneOrder};

use super::net::{block_on, NetArgs, EXIT_REJECTED};

/// The zone subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum ZoneCmd {
    /// Stop every robot in a zone (Stingers keep their brace) until `zone clear` and each
    /// robot's own `reset`.
    Stop(ZoneArgs),
    /// Lift a zone's stop; each robot still needs its own `reset` to move.
    Clear(ZoneArgs),
    /// The mine's zones and their extents.
    List(MineArgs),
}

/// Which mine's layout names the zones.
#[derive(clap::Args, Debug, Clone)]
pub struct MineArgs {
    /// The mine file (default: the shipped sample mine, fleet/mines/koutzi-sample.toml).
    #[arg(long)]
    pub mine: Option<PathBuf>,
}

/// A zone order's flags.
#[derive(clap::Args, Debug, Clone)]
pub struct ZoneArgs {
    /// The zone (`zone-0`, ... as `stingerctl zone list` shows them).
    pub zone: String,
    /// Who sends it (every robot's event names them).
    #[arg(long, default_value = "stingerctl")]
    pub by: String,
    /// How far outside the zone a robot still counts as in it, metres.
    #[arg(long, default_value_t = 3.0)]
    pub margin_m: f64,
    /// The zone's start, metres (with --to-m: instead of the mine's layout).
    #[arg(long, requires = "to_m")]
    pub from_m: Option<f64>,
    /// The zone's end, metres.
    #[arg(long, requires = "from_m")]
    pub to_m: Option<f64>,
    #[command(flatten)]
    pub mine: MineArgs,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub net: NetArgs,
}

fn drift(args: &MineArgs) -> anyhow::Result<Drift> {
    let mine = match &args.mine {
        Some(p) => Mine::load(p)?,
        None => koutzi_sample()?,
    };
    Ok(mine.drift())
}

/// Runs `zone ...`.
pub fn zone(cmd: ZoneCmd) -> anyhow::Result<ExitCode> {
    match cmd {
        ZoneCmd::List(m) => {
            for z in drift(&m)?.zones {
                println!("{}  {:.1} m to {:.1} m", z.name, z.from_m, z.to_m);
            }
            Ok(ExitCode::SUCCESS)
        }
        ZoneCmd::Stop(a) => order(a, ZoneAction::Stop),
        ZoneCmd::Clear(a) => order(a, ZoneAction::Clear),
    }
}

fn order(args: ZoneArgs, action: ZoneAction) -> anyhow::Result<ExitCode> {
    let (from_m, to_m) = match (args.from_m, args.to_m) {
        (Some(f), Some(t)) => (f, t),
        _ if action == ZoneAction::Clear => (0.0, 0.0),
        _ => {
            let d = drift(&args.mine)?;
            let z = d
                .zones
                .iter()
                .find(|z| z.name == args.zone)
                .ok_or_else(|| {
                    let names: Vec<_> = d.zones.iter().map(|z| z.name.as_str()).collect();
                    anyhow::anyhow!(
                        "zone {:?} is not in the mine's layout; its zones: {}",
                        args.zone,
                        names.join(", ")
                    )
                })?;
            (z.from_m, z.to_m)
        }
    };
    let order = ZoneOrder {
        by: args.by.clone(),
        from_m,
        to_m,
        margin_m: args.margin_m,
    };
    block_on(async move {
        let fleet = args.net.fleet().await?;
        let report = fleet
            .zone(&args.zone, action, &order, args.net.timeout())
            .await?;
        if args.json {
            println!("{}", serde_json::to_string(&report)?);
        } else {
            for a in &report.answers {
                let at = a
                    .station_m
                    .map_or("station unknown".into(), |s| format!("at {s:.1} m"));
                println!("{:<16} {}  {}", a.robot, at, a.note);
            }
            for r in &report.refusals {
                println!("refused: {r}");
            }
            for u in &report.untrusted {
                println!("not counted: {u}");
            }
            for s in &report.silent {
                println!("{s:<16} did not answer: it may not have heard the order");
            }
            println!(
                "{} {}: {} robots answered, {} stopped by a zone, {} silent",
                args.zone,
                action.name(),
                report.answers.len(),
                report.stopped().count(),
                report.silent.len()
            );
        }
        Ok(if !report.refusals.is_empty() {
            ExitCode::from(EXIT_REJECTED)
        } else if !report.silent.is_empty() || !report.untrusted.is_empty() {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        })
    })
}
