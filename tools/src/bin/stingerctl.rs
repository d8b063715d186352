//! `stingerctl`: the Stinger's command-line tool. Each subcommand lives in its own module of the
//! `stinger_tools` library; this file only parses and dispatches.

use clap::{Parser, Subcommand};

/// Command-line tool for the Stinger self-bracing drilling robot.
#[derive(Parser, Debug)]
#[command(name = "stingerctl", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Reachable workspace of the body for three anchor points (paper Fig. 2).
    Workspace(stinger_tools::workspace_cmd::Args),
    /// A whole mission headless on the simulator: phases, forces beside the paper's, Figure 5.
    SimMission(stinger_tools::sim_mission::Args),
    /// The bracing planner on a scenario's section: pose, side angles, margins, or why not.
    Plan(stinger_tools::plan_cmd::Args),
    /// The full mission over Zenoh: an agent on the simulator, open, brace, drill, release.
    Mission(stinger_tools::fleet::mission::MissionArgs),
    /// Figures of the Zenoh agent: query round trip against a bare queryable, command
    /// latency, telemetry, control-loop jitter, CPU and memory.
    Bench(stinger_tools::fleet::bench::BenchArgs),
    // The commands' help is their arguments' doc comment (a long one).
    Campaign(stinger_tools::campaign::CampaignArgs),
    Fleet(stinger_tools::campaign::FleetArgs),
    /// Figures of the fleet: a campaign's speed, agents per machine.
    BenchFleet(stinger_tools::campaign::bench::BenchFleetArgs),
    /// How soon a zone stop has stopped every robot in the zone (a local fleet), against a
    /// status query to every robot.
    BenchZone(stinger_tools::campaign::bench_zone::BenchZoneArgs),
    /// Every Stinger's status round trip through a router, against the router's own answer
    /// (the compose fleet at scale: deploy/bench-scale).
    BenchRouter(stinger_tools::fleet::bench_router::BenchRouterArgs),
    /// A robot's latest status.
    Status(stinger_tools::fleet::look::StatusArgs),
    /// A live view of a robot's phase, forces, faults and events.
    Watch(stinger_tools::fleet::look::WatchArgs),
    /// The robots present on the network.
    List(stinger_tools::fleet::look::ListArgs),
    /// Exit 0 when a robot (or the router) is up and answers, 1 when not: a container's
    /// health check.
    Health(stinger_tools::fleet::health::HealthArgs),
    /// Rotate the side legs out.
    Open(stinger_tools::fleet::command::OpenCmd),
    /// Extend to contact, then push to the hard-bracing force.
    Brace(stinger_tools::fleet::command::BraceCmd),
    /// Drill a hole from braced.
    Drill(stinger_tools::fleet::command::DrillCmd),
    /// Retract and fold, back to stowed.
    Release(stinger_tools::fleet::command::PlainCmd),
    /// Stop the running goal and settle safely.
    Abort(stinger_tools::fleet::command::PlainCmd),
    /// Emergency stop: every motor off at once.
    Estop(stinger_tools::fleet::command::PlainCmd),
    /// Leave an emergency stop or a fault once the cause is gone.
    Reset(stinger_tools::fleet::command::PlainCmd),
    /// Cancel a running goal by id.
    Cancel(stinger_tools::fleet::command::CancelCmd),
    /// A deployment robot's commands (goto, grip, lift, place, abort, estop, reset, cancel).
    #[command(subcommand)]
    Deployer(stinger_tools::fleet::peer_cmd::DeployerCmd),
    /// A support robot's commands (serve, abort, estop, reset, cancel).
    #[command(subcommand)]
    Support(stinger_tools::fleet::peer_cmd::SupportCmd),
    /// Zone stops: stop every robot in a stretch of the drift, clear it, list the zones.
    #[command(subcommand)]
    Zone(stinger_tools::fleet::zone_cmd::ZoneCmd),
    /// Gates (light curtains, interlocked doors in the mine file): list them, run them as
    /// simulated devices, break a beam.
    #[command(subcommand)]
    Gate(stinger_tools::fleet::gate_cmd::GateCmd),
    /// Record a whole fleet (status, telemetry, events, the scene) into an MCAP file until
    /// Ctrl-C or --duration-s (docs/recording.md).
    Record(stinger_tools::record_cmd::RecordArgs),
    /// Publish a recording back onto Zenoh under its keys, with its timing.
    Replay(stinger_tools::record_cmd::ReplayArgs),
    /// What recording costs: the recorder's CPU for a played fleet, bytes per robot-hour,
    /// replay at 10x.
    BenchRecord(stinger_tools::record_bench::BenchRecordArgs),
    /// A live fleet in the Foxglove app, over Foxglove's WebSocket protocol.
    Foxglove(stinger_tools::record_cmd::FoxgloveArgs),
    /// Secure mode: a fleet CA, per-robot and per-role certificates and Zenoh configurations
    /// with the access-control policy (docs/security.md).
    Certs(stinger_secure::certs::CertsArgs),
}

fn main() -> std::process::ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Workspace(args) => stinger_tools::workspace_cmd::run(args),
        Command::SimMission(args) => stinger_tools::sim_mission::run(args),
        Command::Plan(args) => stinger_tools::plan_cmd::run(args),
        Command::Mission(args) => stinger_tools::fleet::mission::run(args),
        Command::Bench(args) if args.secure && args.bare_server_port.is_none() => {
            stinger_tools::fleet::bench_secure::run(args)
        }
        Command::Bench(args) => stinger_tools::fleet::bench::run(args),
        Command::Campaign(args) => stinger_tools::campaign::campaign(args),
        Command::Fleet(args) => stinger_tools::campaign::fleet(args),
        Command::BenchFleet(args) => stinger_tools::campaign::bench::run(args),
        Command::BenchZone(args) => stinger_tools::campaign::bench_zone::run(args),
        Command::BenchRouter(args) => stinger_tools::fleet::bench_router::run(args),
        Command::Status(args) => stinger_tools::fleet::look::status(args),
        Command::Watch(args) => stinger_tools::fleet::look::watch(args),
        Command::List(args) => stinger_tools::fleet::look::list(args),
        Command::Health(args) => stinger_tools::fleet::health::health(args),
        Command::Open(args) => stinger_tools::fleet::command::open(args),
        Command::Brace(args) => stinger_tools::fleet::command::brace(args),
        Command::Drill(args) => stinger_tools::fleet::command::drill(args),
        Command::Release(args) => {
            stinger_tools::fleet::command::plain(stinger_proto::mission::Verb::Release, args)
        }
        Command::Abort(args) => {
            stinger_tools::fleet::command::plain(stinger_proto::mission::Verb::Abort, args)
        }
        Command::Estop(args) => {
            stinger_tools::fleet::command::plain(stinger_proto::mission::Verb::Estop, args)
        }
        Command::Reset(args) => {
            stinger_tools::fleet::command::plain(stinger_proto::mission::Verb::Reset, args)
        }
        Command::Cancel(args) => stinger_tools::fleet::command::cancel(args),
        Command::Deployer(cmd) => stinger_tools::fleet::peer_cmd::deployer(cmd),
        Command::Support(cmd) => stinger_tools::fleet::peer_cmd::support(cmd),
        Command::Zone(cmd) => stinger_tools::fleet::zone_cmd::zone(cmd),
        Command::Gate(cmd) => stinger_tools::fleet::gate_cmd::gate(cmd),
        Command::Record(args) => stinger_tools::record_cmd::record(args),
        Command::Replay(args) => stinger_tools::record_cmd::replay(args),
        Command::BenchRecord(args) => stinger_tools::record_bench::run(args),
        Command::Foxglove(args) => stinger_tools::record_cmd::foxglove(args),
        Command::Certs(args) => stinger_secure::certs::run(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
