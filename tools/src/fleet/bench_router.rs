//! `stingerctl bench-router`: the status round trip of every Stinger present, through a router
//! (the compose fleet's, `deploy/bench-scale`), against the router's own answer in the same run
//! (a liveliness query of a Stinger's token, which the router answers from its own table: the
//! same client hop, no robot behind it). The ratio is what the robot hop and the agent's answer
//! add at this fleet size.

use std::process::ExitCode;
use std::time::Duration;

use serde::Serialize;

use super::bench::time_gets;
use super::net::{block_on, NetArgs};

/// `stingerctl bench-router`: status round trips of the Stingers present.
#[derive(clap::Args, Debug)]
pub struct BenchRouterArgs {
    /// Status queries per Stinger (and for the baseline).
    #[arg(long, default_value_t = 50)]
    pub queries: usize,
    /// How many Stingers must be present before it starts.
    #[arg(long, default_value_t = 1)]
    pub expect: usize,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub net: NetArgs,
}

/// Round-trip figures, milliseconds.
#[derive(Debug, Serialize)]
struct Figures {
    p50_ms: f64,
    p99_ms: f64,
    max_ms: f64,
}

impl Figures {
    fn of(s: Vec<f64>) -> Self {
        let s = stinger_node::stats::sorted(s);
        let at = |q: f64| stinger_node::stats::percentile(&s, q) * 1e3;
        Self {
            p50_ms: at(0.5),
            p99_ms: at(0.99),
            max_ms: at(1.0),
        }
    }
}

/// What `bench-router` prints.
#[derive(Debug, Serialize)]
struct RouterBench {
    stingers: usize,
    queries_per_stinger: usize,
    router_baseline: Figures,
    status: Figures,
    ratio_p50: f64,
    slowest_stinger_p50_ms: f64,
}

/// Round trips of a liveliness query (the router answers it from its token table).
async fn time_liveliness(
    session: &zenoh::Session,
    key: &str,
    n: usize,
) -> anyhow::Result<Vec<f64>> {
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let t = std::time::Instant::now();
        let replies = session
            .liveliness()
            .get(key)
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut got = false;
        while let Ok(r) = replies.recv_async().await {
            got |= r.result().is_ok();
        }
        anyhow::ensure!(got, "no token on {key}");
        out.push(t.elapsed().as_secs_f64());
    }
    Ok(out)
}

/// Runs `bench-router`.
pub fn run(args: BenchRouterArgs) -> anyhow::Result<ExitCode> {
    block_on(async move {
        anyhow::ensure!(
            args.queries >= 1,
            "--queries 0 is out of range; allowed 1 or more"
        );
        let fleet = args.net.fleet().await?;
        let deadline = std::time::Instant::now() + args.net.timeout().max(Duration::from_secs(5));
        let mut ids = fleet.list(Duration::from_secs(2)).await?;
        while ids.len() < args.expect && std::time::Instant::now() < deadline {
            tokio::time::sleep(Duration::from_millis(200)).await;
            ids = fleet.list(Duration::from_secs(2)).await?;
        }
        anyhow::ensure!(
            ids.len() >= args.expect,
            "{} Stinger(s) present, {} expected",
            ids.len(),
            args.expect
        );
        let session = fleet.session();
        let first = fleet.robot(&ids[0])?;
        let baseline = time_liveliness(session, &first.keys().liveliness(), args.queries).await?;
        let mut all = Vec::new();
        let mut slowest: f64 = 0.0;
        for id in &ids {
            let robot = fleet.robot(id)?;
            let key = robot.keys().status();
            let times = time_gets(session, &key, args.queries).await?;
            slowest = slowest.max(Figures::of(times.clone()).p50_ms);
            all.extend(times);
        }
        let (router_baseline, status) = (Figures::of(baseline), Figures::of(all));
        let r = RouterBench {
            stingers: ids.len(),
            queries_per_stinger: args.queries,
            ratio_p50: status.p50_ms / router_baseline.p50_ms,
            router_baseline,
            status,
            slowest_stinger_p50_ms: slowest,
        };
        if args.json {
            println!("{}", serde_json::to_string_pretty(&r)?);
        } else {
            println!(
                "{} Stingers, {} status queries each, through the router",
                r.stingers, r.queries_per_stinger
            );
            println!(
                "  router's own answer (a token)  p50 {:.2} ms  p99 {:.2} ms  max {:.2} ms",
                r.router_baseline.p50_ms, r.router_baseline.p99_ms, r.router_baseline.max_ms
            );
            println!(
                "  a Stinger's status   p50 {:.2} ms  p99 {:.2} ms  max {:.2} ms  ({:.2}x the router's p50; slowest Stinger p50 {:.2} ms)",
                r.status.p50_ms, r.status.p99_ms, r.status.max_ms, r.ratio_p50, r.slowest_stinger_p50_ms
            );
        }
        Ok(ExitCode::SUCCESS)
    })
}
