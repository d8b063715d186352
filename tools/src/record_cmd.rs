//! `stingerctl record`, `stingerctl replay` and `stingerctl foxglove`: thin over
//! `stinger-record` (docs/recording.md). `record` writes a whole namespace (every robot's
//! status, telemetry and events, and the robots' scene for Foxglove) to an MCAP file until
//! Ctrl-C or `--duration-s`; `replay` publishes a recording back under its keys with its
//! timing; `foxglove` serves a live fleet to the Foxglove app.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use stinger_record::{RecordOptions, RecordSummary, Recorder, ReplayOptions};

use crate::fleet::net::{block_on, NetArgs};

/// `stingerctl record`.
#[derive(clap::Args, Debug)]
pub struct RecordArgs {
    /// The MCAP file to write (its folder is made).
    #[arg(long)]
    pub out: PathBuf,
    /// Stop after this many seconds (default: at Ctrl-C).
    #[arg(long, value_parser = crate::seconds::run_for_s)]
    pub duration_s: Option<f64>,
    /// Leave out the robots' scene (foxglove.SceneUpdate, FrameTransform, Log).
    #[arg(long)]
    pub no_scene: bool,
    /// The network.
    #[command(flatten)]
    pub net: NetArgs,
}

/// `stingerctl replay`.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The MCAP file (written by `stingerctl record` or `--mcap`).
    pub file: PathBuf,
    /// How many times faster than recorded (0 < X <= 1000).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Publish under this namespace instead of the recorded one.
    #[arg(long = "as-namespace")]
    pub as_namespace: Option<String>,
    /// Seconds between announcing the robots and the first message.
    #[arg(long, default_value_t = 1.0)]
    pub lead_s: f64,
    /// The network.
    #[command(flatten)]
    pub net: NetArgs,
}

/// Prints what a recording holds, one line per topic.
pub fn print_summary(path: &Path, summary: &RecordSummary) {
    eprintln!(
        "recorded {} messages on {} topics into {} ({} bytes)",
        summary.total(),
        summary.messages.len(),
        path.display(),
        summary.file_bytes
    );
    for (topic, n) in &summary.messages {
        eprintln!("  {n:>8}  {topic}");
    }
}

/// A scenario's section with the body where its placement sets it down, for a recording's
/// scene (`stinger/{id}/section`): a program that starts or runs the scenario knows it.
pub fn section_of(scenario: &stinger_sim::Scenario) -> stinger_record::SectionOutline {
    let pose = scenario.placement;
    stinger_record::SectionOutline {
        name: scenario.name.clone(),
        station_m: 0.0,
        outline_m: scenario.tunnel.points_m().to_vec(),
        body_x_m: pose.x_m,
        body_y_m: pose.y_m,
        body_yaw_rad: pose.yaw_rad,
    }
}

/// Starts a recorder of `namespace` on `session` into `path`, the scene included.
pub async fn start(
    session: &zenoh::Session,
    namespace: &str,
    path: &Path,
) -> anyhow::Result<Recorder> {
    let options = RecordOptions {
        namespace: namespace.to_string(),
        scene: true,
    };
    Ok(Recorder::start(session, path, &options).await?)
}

/// `stingerctl record`.
pub fn record(args: RecordArgs) -> anyhow::Result<ExitCode> {
    block_on(async move {
        let fleet = args.net.fleet().await?;
        let options = RecordOptions {
            namespace: args.net.namespace.clone(),
            scene: !args.no_scene,
        };
        let recorder = Recorder::start(fleet.session(), &args.out, &options).await?;
        eprintln!(
            "recording {}/** into {} (Ctrl-C stops)",
            args.net.namespace,
            args.out.display()
        );
        match args.duration_s {
            Some(d) => tokio::select! {
                _ = tokio::time::sleep(Duration::from_secs_f64(d)) => {}
                _ = tokio::signal::ctrl_c() => {}
            },
            None => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
        let summary = recorder.stop().await?;
        print_summary(&args.out, &summary);
        Ok(ExitCode::SUCCESS)
    })
}

/// `stingerctl replay`.
pub fn replay(args: ReplayArgs) -> anyhow::Result<ExitCode> {
    block_on(async move {
        let fleet = args.net.fleet().await?;
        let options = ReplayOptions {
            namespace: args.as_namespace.clone(),
            speed: args.speed,
            lead_s: args.lead_s,
            ..ReplayOptions::default()
        };
        let report = stinger_record::replay(fleet.session(), &args.file, &options).await?;
        eprintln!(
            "replayed {} messages of {} ({:.2} s recorded in {:.2} s: {:.2}x), robots {}",
            report.published,
            args.file.display(),
            report.recorded_s,
            report.wall_s,
            if report.wall_s > 0.0 {
                report.recorded_s / report.wall_s
            } else {
                0.0
            },
            report.robots.join(", ")
        );
        Ok(ExitCode::SUCCESS)
    })
}

/// `stingerctl foxglove`.
#[derive(clap::Args, Debug)]
pub struct FoxgloveArgs {
    /// Where the Foxglove app connects (ws://ADDR). Loopback by default: anyone who reaches
    /// the address sees the whole fleet, unauthenticated.
    #[arg(long, default_value = "127.0.0.1:8765")]
    pub listen: std::net::SocketAddr,
    /// Stop after this many seconds (default: at Ctrl-C).
    #[arg(long, value_parser = crate::seconds::run_for_s)]
    pub duration_s: Option<f64>,
    /// The network.
    #[command(flatten)]
    pub net: NetArgs,
}

/// `stingerctl foxglove`: a live fleet in the Foxglove app.
pub fn foxglove(args: FoxgloveArgs) -> anyhow::Result<ExitCode> {
    if !args.listen.ip().is_loopback() {
        eprintln!(
            "warning: the Foxglove bridge listens on {} beyond loopback without authentication: \
             anyone who reaches it sees every robot's status, telemetry and events",
            args.listen
        );
    }
    block_on(async move {
        let fleet = args.net.fleet().await?;
        let options = stinger_record::BridgeOptions {
            namespace: args.net.namespace.clone(),
            listen: args.listen,
        };
        let bridge = stinger_record::Bridge::start(fleet.session(), &options).await?;
        eprintln!(
            "foxglove bridge of {}/** on ws://{} (Foxglove: Open connection, Foxglove WebSocket)",
            args.net.namespace,
            bridge.local_addr()
        );
        match args.duration_s {
            Some(d) => tokio::select! {
                _ = tokio::time::sleep(Duration::from_secs_f64(d)) => {}
                _ = tokio::signal::ctrl_c() => {}
            },
            None => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
        drop(bridge);
        Ok(ExitCode::SUCCESS)
    })
}
