//! `stingerctl bench --secure`: what secure mode costs. One run spawns two agents on the
//! simulator, a plain one (TCP, no authentication) and a secure one (QUIC with client
//! certificates, usrpwd, the fleet's access-control policy, from `stingerctl certs` in a
//! temporary directory), and times `status` through the typed client (both in client mode,
//! the same trust checks) in alternating blocks, so drift hits both. The figure is the ratio secure / plain.
//! It also counts the transports each client lost during the run: Zenoh 1.10's `tls/` link
//! dropped under load, the `quic/` link secure mode now uses does not (docs/security.md, "Why
//! QUIC"); a read caught by a drop is asked again.

use std::process::{Command as Process, ExitCode, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::Serialize;
use stinger_client::{Fleet, Mode, Robot, ZenohOptions};

use super::bench::{agent_bin, free_port, latency, BenchArgs, Child_, Latency};
use super::net::block_on;
use stinger_secure::certs::{generate, CertsArgs};

/// What `bench --secure` measures.
#[derive(Debug, Clone, Serialize)]
pub struct SecureBenchReport {
    /// `status` round trip, plain agent.
    pub plain: Latency,
    /// `status` round trip, secure agent.
    pub secure: Latency,
    /// Secure mean over plain mean.
    pub ratio_mean: f64,
    /// Secure median over plain median.
    pub ratio_p50: f64,
    /// Session opening (QUIC and TLS 1.3 handshake, authentication) of the secure client, milliseconds.
    pub secure_open_ms: f64,
    /// Status queries of the plain client that got no answer (not timed).
    pub plain_failed: usize,
    /// The same, secure.
    pub secure_failed: usize,
    /// Transports the plain client lost during the measurement (each reconnected at once).
    pub plain_links_dropped: usize,
    /// The same, secure (a TLS link that dropped: eclipse-zenoh/zenoh#2557).
    pub secure_links_dropped: usize,
}

/// Counts the transports `fleet`'s session loses while the returned listener lives.
async fn count_drops(
    fleet: &Fleet,
) -> anyhow::Result<(
    Arc<AtomicUsize>,
    zenoh::session::TransportEventsListener<()>,
)> {
    let drops = Arc::new(AtomicUsize::new(0));
    let listener = fleet
        .session()
        .info()
        .transport_events_listener()
        .callback({
            let drops = drops.clone();
            move |e: zenoh::session::TransportEvent| {
                if e.kind() == zenoh::sample::SampleKind::Delete {
                    drops.fetch_add(1, Ordering::Relaxed);
                }
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("transport events: {e}"))?;
    Ok((drops, listener))
}

/// `n` status round trips, seconds each; an unanswered one is counted in `failed`, not timed.
async fn time_status(robot: &Robot, n: usize, failed: &mut usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let t = Instant::now();
        match robot.status().await {
            Ok(_) => out.push(t.elapsed().as_secs_f64()),
            Err(e) => {
                *failed += 1;
                tracing::warn!("{} status: {e}", robot.id());
            }
        }
    }
    out
}

/// A client session, retried while the agent is still starting; and how long the successful
/// opening took, milliseconds.
async fn connect(options: &ZenohOptions) -> anyhow::Result<(Fleet, f64)> {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let t = Instant::now();
        match Fleet::connect(options, "fleet").await {
            Ok(f) => return Ok((f, t.elapsed().as_secs_f64() * 1e3)),
            Err(e) if Instant::now() > deadline => return Err(e.into()),
            Err(_) => tokio::time::sleep(Duration::from_millis(100)).await,
        }
    }
}

/// Runs `bench --secure`.
pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    block_on(bench(args))
}

/// Runs `bench --secure`.
pub async fn bench(mut args: BenchArgs) -> anyhow::Result<ExitCode> {
    args.queries = args.queries.max(10);
    let agent = agent_bin(&args)?;
    let (plain_port, secure_port) = (free_port()?, free_port()?);
    let dir = std::env::temp_dir().join(format!("stinger-bench-secure-{}", std::process::id()));
    let secure = stinger_secure::secure_endpoint(&format!("127.0.0.1:{secure_port}"));
    let certs = make_certs(&dir, &secure)?;
    let config = |cn: &str| certs.join(cn).join("zenoh.json5");
    let plain_endpoint = format!("tcp/127.0.0.1:{plain_port}");
    let _agents = start_agents(&agent, &plain_endpoint, &config("stinger-sec"))?;

    let (plain_fleet, _) = connect(&ZenohOptions::loopback(
        Mode::Client,
        vec![],
        vec![plain_endpoint],
    ))
    .await?;
    let plain = plain_fleet
        .wait_for_robot("plain", Duration::from_secs(10))
        .await?;
    let secure_options = ZenohOptions {
        mode: Mode::Client,
        listen: vec![],
        connect: vec![secure],
        config_file: Some(config("mission-bench")),
        no_scouting: true,
    };
    let (secure_fleet, secure_open_ms) = connect(&secure_options).await?;
    let secure = secure_fleet
        .wait_for_robot("sec", Duration::from_secs(10))
        .await?;

    let (plain_drops, _plain_listener) = count_drops(&plain_fleet).await?;
    let (secure_drops, _secure_listener) = count_drops(&secure_fleet).await?;
    let (mut plain_failed, mut secure_failed) = (0, 0);
    time_status(&plain, 50, &mut plain_failed).await;
    time_status(&secure, 50, &mut secure_failed).await;
    let (mut plain_rt, mut secure_rt) = (Vec::new(), Vec::new());
    for _ in 0..10 {
        plain_rt.extend(time_status(&plain, args.queries / 10, &mut plain_failed).await);
        secure_rt.extend(time_status(&secure, args.queries / 10, &mut secure_failed).await);
    }
    anyhow::ensure!(
        !plain_rt.is_empty() && !secure_rt.is_empty(),
        "no status answered (plain {plain_failed}, secure {secure_failed} unanswered)"
    );
    let (plain, secure) = (latency(plain_rt), latency(secure_rt));
    let report = SecureBenchReport {
        ratio_mean: secure.mean_us / plain.mean_us,
        ratio_p50: secure.p50_us / plain.p50_us,
        plain,
        secure,
        secure_open_ms,
        plain_failed,
        secure_failed,
        plain_links_dropped: plain_drops.load(Ordering::Relaxed),
        secure_links_dropped: secure_drops.load(Ordering::Relaxed),
    };
    std::fs::remove_dir_all(&dir).ok();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print(&report);
    }
    Ok(ExitCode::SUCCESS)
}

/// The fleet's certificates for the run in `dir` (a Stinger `sec`, a mission client `bench`,
/// both on `endpoint`); returns the directory they were written to.
fn make_certs(dir: &std::path::Path, endpoint: &str) -> anyhow::Result<std::path::PathBuf> {
    let written = generate(&CertsArgs {
        out: dir.to_path_buf(),
        namespace: "fleet".into(),
        stingers: vec!["sec".into()],
        stinger_count: None,
        deployers: vec![],
        supports: vec![],
        observers: vec![],
        missions: vec!["bench".into()],
        router: None,
        listen: endpoint.to_string(),
        connect: endpoint.to_string(),
        sans: vec![],
        days: 1,
        force: true,
        reuse: false,
        discard_ca_key: false,
    })?;
    Ok(written.dir)
}

/// Spawns the two agents: `plain` listening on `plain_endpoint`, `sec` with the secure Zenoh
/// configuration `secure_config`; each is killed when its handle drops.
fn start_agents(
    agent: &std::path::Path,
    plain_endpoint: &str,
    secure_config: &std::path::Path,
) -> anyhow::Result<(Child_, Child_)> {
    let spawn = |extra: Vec<String>| {
        Process::new(agent)
            .args(extra)
            .stdin(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
    };
    let plain = Child_(spawn(
        ["--id", "plain", "--no-scouting", "--listen", plain_endpoint]
            .map(String::from)
            .to_vec(),
    )?);
    let secure = Child_(spawn(vec![
        "--id".into(),
        "sec".into(),
        "--zenoh-config".into(),
        secure_config.display().to_string(),
    ])?);
    Ok((plain, secure))
}

/// The report as text.
fn print(report: &SecureBenchReport) {
    let lat = |name: &str, l: &Latency| {
        println!(
            "{name:<34} p50 {:>8.1} us  p99 {:>8.1} us  mean {:>8.1} us",
            l.p50_us, l.p99_us, l.mean_us
        )
    };
    lat("status, plain agent (tcp)", &report.plain);
    lat("status, secure agent (quic, mTLS, ACL)", &report.secure);
    println!(
        "{:<34} mean {:.2}  p50 {:.2}  (bound: 1.8 at p50, release, QUIC)",
        "ratio secure / plain", report.ratio_mean, report.ratio_p50
    );
    println!(
        "{:<34} {:.1} ms",
        "secure session opening", report.secure_open_ms
    );
    println!(
        "{:<34} plain {}, secure {}",
        "unanswered status queries", report.plain_failed, report.secure_failed
    );
    println!(
        "{:<34} plain {}, secure {} (reads caught by one are asked again)",
        "links dropped during the run", report.plain_links_dropped, report.secure_links_dropped
    );
}
