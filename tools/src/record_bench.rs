//! `stingerctl bench-record`: what recording a fleet costs. A publisher in this process plays
//! `--robots` Stingers (each a copy of one recorded Stinger's telemetry at 250 Hz and status at
//! 10 Hz, from `--source`, on its own keys; blocking publishers, so a message is lost only if the
//! recorder loses it); `stingerctl record` runs as a child process and its CPU is read from
//! /proc. The baseline, in the same run, is the same recorder with one robot. The messages the
//! file holds are counted against those published; then the file's size per robot-hour, and a
//! replay of it at 10x to a counting subscriber, with the rate achieved.

use std::path::PathBuf;
use std::process::{Command, ExitCode, Stdio};
use std::time::Duration;

use stinger_client::{Mode, ZenohOptions};
use stinger_proto::codec::{self, Format};
use zenoh::bytes::Encoding;

use crate::fleet::bench::cpu_s;
use crate::fleet::net::block_on;

/// `stingerctl bench-record`.
#[derive(clap::Args, Debug)]
pub struct BenchRecordArgs {
    /// A recording of one Stinger (e.g. `stingerctl mission --mcap out/mission.mcap`): its
    /// first telemetry sample and status are the payloads played.
    #[arg(long, default_value = "out/mission.mcap")]
    pub source: PathBuf,
    /// Stingers played.
    #[arg(long, default_value_t = 50)]
    pub robots: usize,
    /// Seconds recorded, per phase.
    #[arg(long, default_value_t = 20.0)]
    pub seconds: f64,
    /// Where the recordings go.
    #[arg(long, default_value = "out/bench-record")]
    pub out: PathBuf,
    /// Record without the robots' scene (its share of the recorder's cost).
    #[arg(long)]
    pub no_scene: bool,
}

/// The first telemetry and status payloads of the source, as MessagePack.
fn payloads(source: &std::path::Path) -> anyhow::Result<(Vec<u8>, Vec<u8>)> {
    let bytes =
        std::fs::read(source).map_err(|e| anyhow::anyhow!("--source {}: {e}", source.display()))?;
    let (mut telemetry, mut status) = (None, None);
    for m in mcap::MessageStream::new(&bytes)? {
        let m = m?;
        let slot = match m.channel.topic.rsplit('/').next() {
            Some("telemetry") => &mut telemetry,
            Some("status") => &mut status,
            _ => continue,
        };
        if slot.is_none() {
            let v: serde_json::Value = serde_json::from_slice(&m.data)?;
            *slot = Some(codec::encode(&v, Format::MsgPack)?);
        }
        if telemetry.is_some() && status.is_some() {
            break;
        }
    }
    match (telemetry, status) {
        (Some(t), Some(s)) => Ok((t, s)),
        _ => anyhow::bail!(
            "--source {} holds no Stinger telemetry and status",
            source.display()
        ),
    }
}

/// The robots' own messages a recording holds (telemetry and status; the scene not counted).
fn recorded(file: &std::path::Path) -> anyhow::Result<u64> {
    let bytes = std::fs::read(file)?;
    let mut n = 0;
    for m in mcap::MessageStream::new(&bytes)? {
        let topic = &m?.channel.topic;
        if topic.ends_with("/telemetry") || topic.ends_with("/status") {
            n += 1;
        }
    }
    Ok(n)
}

/// One phase: `robots` played for `seconds` while a `stingerctl record` child records them.
/// Returns (CPU share of one core, file bytes, messages published).
async fn phase(
    args: &BenchRecordArgs,
    robots: usize,
    payloads: &(Vec<u8>, Vec<u8>),
    file: &std::path::Path,
) -> anyhow::Result<(f64, u64, u64)> {
    let port = stinger_campaign::free_port()?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let options = ZenohOptions::loopback(Mode::Peer, vec![endpoint.clone()], vec![]);
    let session = options.open().await?;
    let mut publishers = Vec::new();
    for i in 0..robots {
        let ns = format!("bench/stinger/b{i:03}");
        let enc = || Encoding::from(Format::MsgPack.encoding());
        let block = zenoh::qos::CongestionControl::Block;
        let t = session
            .declare_publisher(format!("{ns}/telemetry"))
            .encoding(enc())
            .congestion_control(block)
            .await;
        let s = session
            .declare_publisher(format!("{ns}/status"))
            .encoding(enc())
            .congestion_control(block)
            .await;
        publishers.push((
            t.map_err(|e| anyhow::anyhow!("{e}"))?,
            s.map_err(|e| anyhow::anyhow!("{e}"))?,
        ));
    }
    let exe = std::env::current_exe()?;
    let mut child = Command::new(exe)
        .args(["record", "--namespace", "bench", "--out"])
        .arg(file)
        .args(["--connect", &endpoint, "--no-scouting"])
        .args(args.no_scene.then_some("--no-scene"))
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .spawn()?;
    // The measured window starts once the recorder has subscribed (its start takes seconds on
    // a loaded machine: a fixed wait measured the last second only).
    let pid = child.id();
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    loop {
        let matching = publishers[0].0.matching_status().await;
        if matching.is_ok_and(|m| m.matching()) {
            break;
        }
        anyhow::ensure!(
            std::time::Instant::now() < deadline,
            "the recorder did not subscribe within 60 s"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let cpu0 = cpu_s(pid).unwrap_or(0.0);
    let t0 = std::time::Instant::now();
    let mut tick = tokio::time::interval(Duration::from_millis(4));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
    let mut published = 0u64;
    let mut n = 0u64;
    while t0.elapsed().as_secs_f64() < args.seconds {
        tick.tick().await;
        n += 1;
        for (t, s) in &publishers {
            let _ = t.put(payloads.0.clone()).await;
            published += 1;
            if n.is_multiple_of(25) {
                let _ = s.put(payloads.1.clone()).await;
                published += 1;
            }
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    // What is in flight reaches the recorder before it is stopped (a Ctrl-C drops what Zenoh
    // still holds); its CPU is counted to the end of that, over the publishing window.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let cpu = cpu_s(pid).unwrap_or(cpu0) - cpu0;
    // Ctrl-C, as a person stops it: the file gets its summary.
    Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()?;
    let status = tokio::task::spawn_blocking(move || child.wait()).await??;
    anyhow::ensure!(status.success(), "the recorder exited {status}");
    let bytes = std::fs::metadata(file)?.len();
    drop(publishers);
    let _ = session.close().await;
    Ok((cpu / wall, bytes, published))
}

/// Replays `file` at 10x from one session to a subscriber of another (both on loopback):
/// the replay's report and the samples the subscriber heard.
async fn replay_counted(
    file: &std::path::Path,
) -> anyhow::Result<(stinger_record::ReplayReport, u64)> {
    let port = stinger_campaign::free_port()?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let publisher = ZenohOptions::loopback(Mode::Peer, vec![endpoint.clone()], vec![])
        .open()
        .await?;
    let listener = ZenohOptions::loopback(Mode::Peer, vec![], vec![endpoint])
        .open()
        .await?;
    let heard = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let count = heard.clone();
    let subscriber = listener
        .declare_subscriber("bench/**")
        .callback(move |_| {
            count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let options = stinger_record::ReplayOptions {
        speed: 10.0,
        lead_s: 1.0,
        ..Default::default()
    };
    let report = stinger_record::replay(&publisher, file, &options).await?;
    drop(subscriber);
    let _ = listener.close().await;
    let _ = publisher.close().await;
    Ok((report, heard.load(std::sync::atomic::Ordering::Relaxed)))
}

/// `stingerctl bench-record`.
pub fn run(args: BenchRecordArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        (1..=500).contains(&args.robots),
        "--robots {} is out of range; allowed [1, 500]",
        args.robots
    );
    anyhow::ensure!(
        args.seconds.is_finite() && (1.0..=3600.0).contains(&args.seconds),
        "--seconds {} is out of range; allowed [1, 3600]",
        args.seconds
    );
    block_on(async move {
        let payloads = payloads(&args.source)?;
        std::fs::create_dir_all(&args.out)?;
        let one = args.out.join("one.mcap");
        let many = args.out.join(format!("{}.mcap", args.robots));
        let (cpu1, _, published1) = phase(&args, 1, &payloads, &one).await?;
        let recorded1 = recorded(&one)?;
        let (cpu_n, bytes, published) = phase(&args, args.robots, &payloads, &many).await?;
        let recorded_n = recorded(&many)?;
        // The recorder's window is the phase plus its start and stop; per robot-hour over the
        // publishing window.
        let per_robot_hour = bytes as f64 / (args.robots as f64 * args.seconds) * 3600.0;
        println!(
            "recorder CPU, 1 robot (baseline): {:.1} % of a core; {recorded1} of {published1} messages recorded",
            cpu1 * 100.0
        );
        println!(
            "recorder CPU, {} robots: {:.1} % of a core ({:.1}x the baseline); {} messages published ({:.0}/s), {} recorded ({:.1} %)",
            args.robots,
            cpu_n * 100.0,
            if cpu1 > 0.0 { cpu_n / cpu1 } else { 0.0 },
            published,
            published as f64 / args.seconds,
            recorded_n,
            100.0 * recorded_n as f64 / published.max(1) as f64
        );
        println!(
            "file: {} bytes for {} robots x {:.0} s: {:.1} MB per robot-hour",
            bytes,
            args.robots,
            args.seconds,
            per_robot_hour / 1e6
        );
        let (report, heard) = replay_counted(&many).await?;
        println!(
            "replay at 10x: {} messages, {:.1} s recorded in {:.2} s: {:.1}x achieved; {} received by a subscriber",
            report.published,
            report.recorded_s,
            report.wall_s,
            report.recorded_s / report.wall_s.max(1e-9),
            heard
        );
        Ok(ExitCode::SUCCESS)
    })
}
