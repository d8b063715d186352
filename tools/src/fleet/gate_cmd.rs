//! `stingerctl gate list|serve|trip` (`docs/fleet.md`, "Gates"): the mine's gates, their
//! simulated devices on the fleet's network, and a beam broken by hand. A tripped gate stops
//! every zone it guards (`stingerctl zone stop` from the gate's own session, `by
//! gate/{name}`); clearing is a person's `stingerctl zone clear` and each robot's `reset`.
//! `trip` exits 0 when every robot present answered each stop, 1 when one was silent (or an
//! answer was not counted), 7 when the trip or a stop was refused.

use std::process::ExitCode;
use std::time::Duration;

use stinger_fleet::gate::Gate;
use stinger_fleet::mine::{koutzi_sample, Mine};
use stinger_node::gate::serve_gate;
use stinger_proto::zone::gate::GateAnswer;

use super::net::{block_on, NetArgs, EXIT_REJECTED};
use super::zone_cmd::MineArgs;

/// The margin a gate's stops put round each zone when not told, metres (as `zone stop`).
pub const DEFAULT_GATE_MARGIN_M: f64 = 3.0;

/// The gate subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum GateCmd {
    /// The mine's gates, where each is and the zones it stops.
    List(MineArgs),
    /// Run the mine's gates as simulated devices on the fleet's network until Ctrl-C.
    Serve(ServeArgs),
    /// Break a gate's beam (a simulated input): the gate stops the zones it guards.
    Trip(TripArgs),
}

/// `gate serve`'s flags.
#[derive(clap::Args, Debug, Clone)]
pub struct ServeArgs {
    #[command(flatten)]
    pub mine: MineArgs,
    /// Only these gates (default: every gate of the mine).
    #[arg(long = "gate")]
    pub gates: Vec<String>,
    /// How far outside each zone a robot still counts as in it, metres.
    #[arg(long, default_value_t = DEFAULT_GATE_MARGIN_M)]
    pub margin_m: f64,
    #[command(flatten)]
    pub net: NetArgs,
}

/// `gate trip`'s flags.
#[derive(clap::Args, Debug, Clone)]
pub struct TripArgs {
    /// The gate (as `stingerctl gate list` names it).
    pub gate: String,
    /// Who or what broke the beam (the gate's log and answer name it).
    #[arg(long, default_value = "stingerctl")]
    pub by: String,
    /// Print the gate's answer as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub net: NetArgs,
}

fn mine_of(args: &MineArgs) -> anyhow::Result<Mine> {
    Ok(match &args.mine {
        Some(p) => Mine::load(p)?,
        None => koutzi_sample()?,
    })
}

/// Runs `gate ...`.
pub fn gate(cmd: GateCmd) -> anyhow::Result<ExitCode> {
    match cmd {
        GateCmd::List(m) => {
            let gates = mine_of(&m)?.gates();
            if gates.is_empty() {
                println!("the mine has no gates ([[layout.gates]] in its file)");
            }
            for g in gates {
                let zones: Vec<_> = g
                    .zones
                    .iter()
                    .map(|z| format!("{} ({:.1} to {:.1} m)", z.name, z.from_m, z.to_m))
                    .collect();
                println!(
                    "{}  at {:.1} m  stops {}",
                    g.name,
                    g.station_m,
                    zones.join(", ")
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        GateCmd::Serve(a) => serve(a),
        GateCmd::Trip(a) => trip(a),
    }
}

/// The gates of `mine` named in `only` (all when empty); an unknown name is refused with the
/// mine's gates.
pub fn chosen_gates(mine: &Mine, only: &[String]) -> anyhow::Result<Vec<Gate>> {
    let all = mine.gates();
    if let Some(unknown) = only.iter().find(|n| !all.iter().any(|g| g.name == **n)) {
        let names: Vec<_> = all.iter().map(|g| g.name.as_str()).collect();
        anyhow::bail!(
            "gate {unknown:?} is not in mine {}; its gates: {}",
            mine.name,
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        );
    }
    Ok(all
        .into_iter()
        .filter(|g| only.is_empty() || only.contains(&g.name))
        .collect())
}

fn serve(args: ServeArgs) -> anyhow::Result<ExitCode> {
    let mine = mine_of(&args.mine)?;
    let gates = chosen_gates(&mine, &args.gates)?;
    anyhow::ensure!(
        !gates.is_empty(),
        "mine {} has no gates to serve",
        mine.name
    );
    block_on(async move {
        let fleet = args.net.fleet().await?;
        let mut devices = Vec::new();
        for g in &gates {
            devices.push(serve_gate(&fleet, g.spec(args.margin_m), args.net.timeout()).await?);
            eprintln!("gate {} up at {:.1} m", g.name, g.station_m);
        }
        let _ = tokio::signal::ctrl_c().await;
        drop(devices);
        Ok(ExitCode::SUCCESS)
    })
}

fn trip(args: TripArgs) -> anyhow::Result<ExitCode> {
    block_on(async move {
        let fleet = args.net.fleet().await?;
        // The gate waits its own time-out for the robots' answers: this one covers it.
        let within = args.net.timeout() + Duration::from_secs(3);
        let answer = match fleet.trip_gate(&args.gate, &args.by, within).await {
            Ok(a) => a,
            Err(stinger_client::ClientError::Rejected(r)) => {
                eprintln!("gate {}: refused: {r}", args.gate);
                return Ok(ExitCode::from(EXIT_REJECTED));
            }
            Err(stinger_client::ClientError::NoReply { key }) => anyhow::bail!(
                "no gate {} answered on {key}: is it running (stingerctl gate serve, or \
                 stingerctl fleet with its mine), reachable from here, and in secure mode may \
                 this subject trip it (a mission's)?",
                args.gate
            ),
            Err(e) => return Err(e.into()),
        };
        if args.json {
            println!("{}", serde_json::to_string(&answer)?);
        } else {
            print_answer(&answer);
        }
        Ok(exit_of(&answer))
    })
}

fn print_answer(a: &GateAnswer) {
    for z in &a.zones {
        println!(
            "{}: stopped {}; outside {}",
            z.zone,
            list(&z.stopped),
            list(&z.outside)
        );
        for s in &z.silent {
            println!(
                "{}: {s} did not answer: it may not have heard the stop",
                z.zone
            );
        }
        for r in &z.refused {
            println!("{}: refused: {r}", z.zone);
        }
        for u in &z.not_counted {
            println!("{}: not counted: {u}", z.zone);
        }
        if let Some(e) = &z.error {
            println!("{}: {e}", z.zone);
        }
    }
    let zones: Vec<_> = a.zones.iter().map(|z| z.zone.as_str()).collect();
    println!(
        "gate {} tripped by {}: stopped {}; it latches: clear with stingerctl zone clear ZONE, \
         then reset each robot",
        a.gate,
        a.tripped_by,
        zones.join(", ")
    );
}

fn list(robots: &[String]) -> String {
    if robots.is_empty() {
        "none".into()
    } else {
        robots.join(", ")
    }
}

fn exit_of(a: &GateAnswer) -> ExitCode {
    if a.zones.iter().any(|z| !z.refused.is_empty()) {
        ExitCode::from(EXIT_REJECTED)
    } else if a
        .zones
        .iter()
        .any(|z| !z.silent.is_empty() || !z.not_counted.is_empty() || z.error.is_some())
    {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
