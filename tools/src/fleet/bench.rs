//! `stingerctl bench`: the Zenoh agent's figures, measured in one run against a spawned
//! `stinger-agent` on the simulator (real time), with a bare Zenoh queryable as the baseline:
//!
//! - `status` query round trip, agent against a bare queryable answering a fixed payload of the
//!   same size (the ratio should stay under 1.5);
//! - command-to-accepted latency (`estop` and `reset`, alternately);
//! - telemetry received per second;
//! - the control loop's tick period (p50, p99, max) idle and under that load;
//! - the agent's CPU (share of one core) and memory (resident set).
//!
//! `--secure` measures instead what secure mode costs (`bench_secure`).

use std::path::PathBuf;
use std::process::{Child, Command as Process, ExitCode, Stdio};
use std::time::{Duration, Instant};

use serde::Serialize;
use stinger_client::{Fleet, Mode, Robot, ZenohOptions};
use stinger_proto::codec::{self, Format};

use super::net::block_on;

/// `stingerctl bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Queries per round-trip measurement.
    #[arg(long, default_value_t = 2000)]
    pub queries: usize,
    /// Command pairs (estop, reset) for the acceptance latency.
    #[arg(long, default_value_t = 300)]
    pub commands: usize,
    /// Seconds of telemetry to count.
    #[arg(long, default_value_t = 3.0)]
    pub telemetry_s: f64,
    /// The agent program (default: `stinger-agent` beside this program).
    #[arg(long)]
    pub agent_bin: Option<PathBuf>,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
    /// Measure secure mode's cost instead: the status round trip of a secure agent (QUIC,
    /// client certificates, usrpwd, access control) against a plain one, in the same run.
    #[arg(long)]
    pub secure: bool,
    /// Internal: be the bare queryable (in its own process, like the agent) on this port.
    #[arg(long, hide = true)]
    pub bare_server_port: Option<u16>,
    /// Internal: payload size of the bare queryable.
    #[arg(long, hide = true, default_value_t = 0)]
    pub bare_size: usize,
}

const BARE_KEY: &str = "bench/bare/status";

/// The baseline process: a bare queryable answering a fixed payload, until killed.
async fn bare_server(port: u16, size: usize) -> anyhow::Result<ExitCode> {
    let session = ZenohOptions::loopback(Mode::Peer, vec![format!("tcp/127.0.0.1:{port}")], vec![])
        .open()
        .await?;
    let fixed = vec![0x5a_u8; size];
    let _q = session
        .declare_queryable(BARE_KEY)
        .callback(move |q| {
            let _ = zenoh::Wait::wait(
                q.reply(BARE_KEY, fixed.clone())
                    .encoding(zenoh::bytes::Encoding::from(Format::MsgPack.encoding())),
            );
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    std::future::pending::<()>().await;
    Ok(ExitCode::SUCCESS)
}

/// Latency figures, microseconds.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Latency {
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// Mean.
    pub mean_us: f64,
}

pub(crate) fn latency(samples: Vec<f64>) -> Latency {
    let samples = stinger_node::stats::sorted(samples);
    let at = |q: f64| stinger_node::stats::percentile(&samples, q) * 1e6;
    Latency {
        p50_us: at(0.5),
        p99_us: at(0.99),
        mean_us: samples.iter().sum::<f64>() / samples.len() as f64 * 1e6,
    }
}

/// Tick period statistics, milliseconds.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Jitter {
    /// Median tick period.
    pub p50_ms: f64,
    /// 99th percentile.
    pub p99_ms: f64,
    /// Longest.
    pub max_ms: f64,
    /// Ticks more than one period late since start.
    pub overruns: u64,
}

/// Everything `bench` measures.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Size of the status payload (msgpack), bytes.
    pub status_bytes: usize,
    /// `status` query round trip against the agent.
    pub status_query: Latency,
    /// The same against a bare queryable answering a fixed payload of the same size.
    pub bare_query: Latency,
    /// Agent mean over bare mean.
    pub ratio_mean: f64,
    /// Agent median over bare median.
    pub ratio_p50: f64,
    /// Command sent to accepted reply received.
    pub command_accepted: Latency,
    /// Telemetry samples received per second.
    pub telemetry_per_s: f64,
    /// Telemetry bytes received per second.
    pub telemetry_bytes_per_s: f64,
    /// Nominal control tick period, milliseconds.
    pub tick_period_ms: f64,
    /// Tick periods with nothing asked of the agent.
    pub jitter_idle: Jitter,
    /// Tick periods during the queries, commands and telemetry above.
    pub jitter_loaded: Jitter,
    /// Agent CPU over the loaded part, percent of one core.
    pub agent_cpu_percent: f64,
    /// Agent resident memory at the end, MiB.
    pub agent_rss_mib: f64,
    /// Agent peak resident memory, MiB.
    pub agent_peak_rss_mib: f64,
}

/// A child process, killed (and reaped) on drop.
pub(crate) struct Child_(pub(crate) Child);
impl Drop for Child_ {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

pub(crate) fn free_port() -> anyhow::Result<u16> {
    Ok(stinger_campaign::free_port()?)
}

/// CPU seconds (user + system) of a process, from /proc.
pub fn cpu_s(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the command name (which may hold spaces) start after the last ')'.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    // Linux reports in USER_HZ, 100 on every supported architecture.
    Some(ticks / 100.0)
}

/// (resident, peak resident) memory of a process in MiB, from /proc.
pub fn rss_mib(pid: u32) -> Option<(f64, f64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kib = |name: &str| -> Option<f64> {
        let line = status.lines().find(|l| l.starts_with(name))?;
        line.split_whitespace().nth(1)?.parse::<f64>().ok()
    };
    Some((kib("VmRSS:")? / 1024.0, kib("VmHWM:")? / 1024.0))
}

async fn jitter(robot: &Robot) -> anyhow::Result<Jitter> {
    let l = robot.status().await?.link;
    Ok(Jitter {
        p50_ms: l.period_p50_s * 1e3,
        p99_ms: l.period_p99_s * 1e3,
        max_ms: l.period_max_s * 1e3,
        overruns: l.overruns,
    })
}

pub(crate) async fn time_gets(
    session: &zenoh::Session,
    key: &str,
    n: usize,
) -> anyhow::Result<Vec<f64>> {
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let t = Instant::now();
        let replies = session.get(key).await.map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut got = false;
        while let Ok(r) = replies.recv_async().await {
            got |= r.result().is_ok();
        }
        anyhow::ensure!(got, "no reply on {key}");
        out.push(t.elapsed().as_secs_f64());
    }
    Ok(out)
}

/// The agent program to spawn: `--agent-bin`, or `stinger-agent` beside this program.
pub(crate) fn agent_bin(args: &BenchArgs) -> anyhow::Result<PathBuf> {
    let agent_bin = match &args.agent_bin {
        Some(p) => p.clone(),
        None => std::env::current_exe()?.with_file_name("stinger-agent"),
    };
    anyhow::ensure!(
        agent_bin.exists(),
        "{} not found: build it (cargo build -p stinger-agent) or give --agent-bin",
        agent_bin.display()
    );
    Ok(agent_bin)
}

/// Runs `bench` (with `--secure`, see [`super::bench_secure::run`]).
pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    match args.bare_server_port {
        Some(port) => block_on(bare_server(port, args.bare_size)),
        None => block_on(bench(args)),
    }
}

async fn bench(mut args: BenchArgs) -> anyhow::Result<ExitCode> {
    // Percentiles need samples: at least 10 blocks of 1 query, and one command pair.
    args.queries = args.queries.max(10);
    args.commands = args.commands.max(1);
    let agent_bin = agent_bin(&args)?;
    let (agent_port, bare_port) = (free_port()?, free_port()?);
    let endpoint = |p: u16| format!("tcp/127.0.0.1:{p}");
    let child = Process::new(&agent_bin)
        .args([
            "--id",
            "bench",
            "--no-scouting",
            "--listen",
            &endpoint(agent_port),
        ])
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .spawn()?;
    let pid = child.id();
    let _child = Child_(child);

    let options = ZenohOptions::loopback(
        Mode::Peer,
        vec![],
        vec![endpoint(agent_port), endpoint(bare_port)],
    );
    let fleet = Fleet::connect(&options, "fleet").await?;
    let robot = fleet
        .wait_for_robot("bench", Duration::from_secs(10))
        .await?;
    let status = robot.status().await?;
    let status_bytes = codec::encode(&status, Format::MsgPack)?.len();
    let _bare = start_bare_server(&fleet, bare_port, status_bytes).await?;
    let tick_period_ms = 1e3 / robot.config().await?.loop_hz.min(250.0);

    // Idle: let a full jitter window (1000 ticks, 4 s at 250 Hz) pass with nothing asked.
    tokio::time::sleep(Duration::from_secs(4)).await;
    let jitter_idle = jitter(&robot).await?;
    let cpu0 = cpu_s(pid);
    let t0 = Instant::now();

    let counter = count_telemetry(robot.telemetry(100_000).await?, args.telemetry_s);
    let (agent_rt, bare_rt) = alternate_queries(fleet.session(), &robot, args.queries).await?;
    let accepted = time_commands(&robot, args.commands).await?;
    let (telemetry_per_s, telemetry_bytes_per_s) = counter.await?;
    let jitter_loaded = jitter(&robot).await?;
    let wall = t0.elapsed().as_secs_f64();
    let agent_cpu_percent = match (cpu0, cpu_s(pid)) {
        (Some(a), Some(b)) => (b - a) / wall * 100.0,
        _ => f64::NAN,
    };
    let (agent_rss_mib, agent_peak_rss_mib) = rss_mib(pid).unwrap_or((f64::NAN, f64::NAN));

    let status_query = latency(agent_rt);
    let bare_query = latency(bare_rt);
    let report = BenchReport {
        status_bytes,
        ratio_mean: status_query.mean_us / bare_query.mean_us,
        ratio_p50: status_query.p50_us / bare_query.p50_us,
        status_query,
        bare_query,
        command_accepted: latency(accepted),
        telemetry_per_s,
        telemetry_bytes_per_s,
        tick_period_ms,
        jitter_idle,
        jitter_loaded,
        agent_cpu_percent,
        agent_rss_mib,
        agent_peak_rss_mib,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print(&report);
    }
    Ok(ExitCode::SUCCESS)
}

/// The baseline: a bare queryable in its own process (this program again), answering a fixed
/// payload of `size` bytes on `port`; returned once it answers (killed when dropped).
async fn start_bare_server(fleet: &Fleet, port: u16, size: usize) -> anyhow::Result<Child_> {
    let bare = Process::new(std::env::current_exe()?)
        .args(["bench", "--bare-server-port", &port.to_string()])
        .args(["--bare-size", &size.to_string()])
        .stdin(Stdio::null())
        .spawn()?;
    let bare = Child_(bare);
    let deadline = Instant::now() + Duration::from_secs(10);
    while time_gets(fleet.session(), BARE_KEY, 1).await.is_err() {
        anyhow::ensure!(
            Instant::now() < deadline,
            "the bare queryable did not come up"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    Ok(bare)
}

/// Counts the telemetry samples and their bytes for `seconds`; samples and bytes per second.
fn count_telemetry(
    mut telemetry: stinger_client::TelemetryStream,
    seconds: f64,
) -> tokio::task::JoinHandle<(f64, f64)> {
    tokio::spawn(async move {
        let (mut n, mut bytes) = (0u64, 0u64);
        let start = Instant::now();
        while let Ok(s) = telemetry.next().await {
            n += 1;
            bytes += codec::encode(&s, Format::MsgPack)
                .map(|b| b.len() as u64)
                .unwrap_or(0);
            if start.elapsed().as_secs_f64() >= seconds {
                break;
            }
        }
        (
            n as f64 / start.elapsed().as_secs_f64(),
            bytes as f64 / start.elapsed().as_secs_f64(),
        )
    })
}

/// `queries` status round trips to the agent and as many to the bare queryable, after a
/// warm-up of both, in ten alternating blocks so drift hits both equally; seconds each.
async fn alternate_queries(
    session: &zenoh::Session,
    robot: &Robot,
    queries: usize,
) -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
    let status_key = robot.keys().status();
    time_gets(session, &status_key, 50).await?;
    time_gets(session, BARE_KEY, 50).await?;
    let (mut agent_rt, mut bare_rt) = (Vec::new(), Vec::new());
    for _ in 0..10 {
        agent_rt.extend(time_gets(session, &status_key, queries / 10).await?);
        bare_rt.extend(time_gets(session, BARE_KEY, queries / 10).await?);
    }
    Ok((agent_rt, bare_rt))
}

/// `pairs` estop/reset pairs; seconds from each command to its accepted reply.
async fn time_commands(robot: &Robot, pairs: usize) -> anyhow::Result<Vec<f64>> {
    let mut accepted = Vec::new();
    for _ in 0..pairs {
        for verb_is_estop in [true, false] {
            let t = Instant::now();
            if verb_is_estop {
                robot.estop().await?;
            } else {
                robot.reset().await?;
            }
            accepted.push(t.elapsed().as_secs_f64());
        }
    }
    Ok(accepted)
}

fn print(r: &BenchReport) {
    let lat = |name: &str, l: &Latency| {
        println!(
            "{name:<34} p50 {:>8.1} us  p99 {:>8.1} us  mean {:>8.1} us",
            l.p50_us, l.p99_us, l.mean_us
        )
    };
    lat(
        &format!("status query ({} B msgpack)", r.status_bytes),
        &r.status_query,
    );
    lat("bare queryable, same size", &r.bare_query);
    println!(
        "{:<34} mean {:.2}  p50 {:.2}  (target < 1.5)",
        "ratio agent / bare", r.ratio_mean, r.ratio_p50
    );
    lat("command -> accepted", &r.command_accepted);
    println!(
        "{:<34} {:.0} samples/s, {:.1} kB/s",
        "telemetry received",
        r.telemetry_per_s,
        r.telemetry_bytes_per_s / 1e3
    );
    let jit = |name: &str, j: &Jitter| {
        println!(
            "{name:<34} p50 {:.3} ms  p99 {:.3} ms  max {:.3} ms  overruns {}",
            j.p50_ms, j.p99_ms, j.max_ms, j.overruns
        )
    };
    println!(
        "{:<34} {:.3} ms nominal",
        "control tick period", r.tick_period_ms
    );
    jit("  idle", &r.jitter_idle);
    jit("  under the load above", &r.jitter_loaded);
    println!(
        "{:<34} CPU {:.1} % of one core, RSS {:.1} MiB (peak {:.1} MiB)",
        "agent process", r.agent_cpu_percent, r.agent_rss_mib, r.agent_peak_rss_mib
    );
}
