//! `stingerctl bench-fleet`: the fleet's figures, each against a baseline measured in the same
//! run (docs/BENCHMARKS.md, "The fleet"):
//!
//! - **campaign speed**: a generated mine of `--sites` sites drilled by two Stingers, one
//!   deployment robot and one support robot at `--time-scale`; campaign seconds per wall second,
//!   against the Stingers' own simulated clock measured idle in the same run (the most a
//!   campaign can reach);
//! - **agents per machine**: `--agents` idle agents (status at 10 Hz each) spawned at once; CPU
//!   and resident memory per agent, status publications received per agent and second, events
//!   lost (each agent is sent estop/reset pairs, every event must arrive in order), and the
//!   status query round trip at N agents against the same with one agent.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use serde::Serialize;
use stinger_client::{ClientError, Fleet, Robot};
use stinger_fleet::campaign::CampaignFile;
use stinger_proto::fleet::Role;

use crate::fleet::bench::{cpu_s, rss_mib};
use crate::fleet::net::block_on;
use stinger_campaign::launch::{Proc, Processes, Programs};
use stinger_campaign::{run_campaign, start_fleet, LaunchOptions, RunOptions};

/// `stingerctl bench-fleet`.
#[derive(clap::Args, Debug, Clone)]
pub struct BenchFleetArgs {
    /// Sites of the generated mine the campaign drills.
    #[arg(long, default_value_t = 10)]
    pub sites: usize,
    /// Time scale of the campaign's fleet.
    #[arg(long, default_value_t = 100.0)]
    pub time_scale: f64,
    /// Numbers of idle agents to measure, comma-separated (1 is always measured first, as the
    /// baseline).
    #[arg(long, value_delimiter = ',', default_value = "10,25,50")]
    pub agents: Vec<usize>,
    /// Seconds each agent count is measured.
    #[arg(long, default_value_t = 5.0)]
    pub window_s: f64,
    /// estop/reset pairs sent to each agent (4 events each) to count lost events.
    #[arg(long, default_value_t = 5)]
    pub command_pairs: usize,
    /// Skip the campaign part.
    #[arg(long)]
    pub no_campaign: bool,
    /// Where the robot programs are (default: beside stingerctl).
    #[arg(long)]
    pub bin_dir: Option<PathBuf>,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The campaign's speed.
#[derive(Debug, Clone, Serialize)]
pub struct CampaignSpeed {
    /// Sites in the mine.
    pub sites: usize,
    /// Sites drilled, skipped, failed.
    pub drilled: usize,
    /// Sites the planner refused.
    pub skipped: usize,
    /// Sites that failed.
    pub failed: usize,
    /// The fleet's time scale asked.
    pub time_scale: f64,
    /// Simulated seconds the Stingers covered during the campaign (s1's clock).
    pub campaign_s: f64,
    /// Wall-clock seconds.
    pub wall_s: f64,
    /// Simulated seconds per wall second.
    pub speed: f64,
    /// Baseline: the idle Stingers' simulated seconds per wall second, same run.
    pub baseline_clock_speed: f64,
    /// speed / baseline.
    pub ratio: f64,
}

/// Figures at one number of agents.
#[derive(Debug, Clone, Serialize)]
pub struct AgentsRow {
    /// Agents running.
    pub agents: usize,
    /// Mean CPU per agent over the window, percent of one core.
    pub cpu_percent_per_agent: f64,
    /// All agents' CPU, percent of one core.
    pub cpu_percent_total: f64,
    /// Mean resident memory per agent, MiB.
    pub rss_mib_per_agent: f64,
    /// Status publications received per agent and second (published at 10 Hz).
    pub status_hz_per_agent: f64,
    /// Events expected (4 per estop/reset pair, per agent).
    pub events_expected: u64,
    /// Events received in order.
    pub events_received: u64,
    /// Events lost (gaps, misses reported, or never arrived).
    pub events_lost: u64,
    /// Status queries and commands that got no answer in 10 s.
    pub failed_queries: u64,
    /// Median status query round trip, microseconds.
    pub status_rtt_p50_us: f64,
    /// 99th percentile of the same.
    pub status_rtt_p99_us: f64,
    /// Median round trip over the one-agent median (the baseline).
    pub rtt_ratio: f64,
    /// Control-loop wakes per agent and second over the window (status `link.wakes`): 250 at
    /// full rate, the status rate at rest.
    pub loop_wakes_hz_per_agent: f64,
    /// Control steps per agent and second over the window (1000 at real time, rest or not).
    pub steps_hz_per_agent: f64,
}

/// Everything `bench-fleet` measures.
#[derive(Debug, Clone, Serialize)]
pub struct FleetBench {
    /// The campaign's speed, unless skipped.
    pub campaign: Option<CampaignSpeed>,
    /// One row per agent count, the baseline (1) first.
    pub agents: Vec<AgentsRow>,
}

/// Runs `bench-fleet`.
pub fn run(args: BenchFleetArgs) -> Result<ExitCode> {
    let programs = match &args.bin_dir {
        Some(d) => Programs::in_dir(d)?,
        None => Programs::beside_current_exe()?,
    };
    block_on(async move {
        let campaign = if args.no_campaign {
            None
        } else {
            Some(campaign_speed(&args, &programs).await?)
        };
        if let (Some(c), false) = (&campaign, args.json) {
            print_campaign(c);
        }
        let mut counts = vec![1];
        counts.extend(args.agents.iter().copied().filter(|n| *n > 1));
        let mut rows: Vec<AgentsRow> = Vec::new();
        for n in counts {
            let base = rows.first().map(|r| r.status_rtt_p50_us);
            let row = agents_row(n, &args, &programs, base).await?;
            if !args.json {
                print_row(&row);
            }
            rows.push(row);
        }
        let report = FleetBench {
            campaign,
            agents: rows,
        };
        if args.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        }
        Ok(ExitCode::SUCCESS)
    })
}

fn print_campaign(c: &CampaignSpeed) {
    println!(
        "campaign: {} sites ({} drilled, {} skipped, {} failed), {:.0} s of campaign time in {:.1} s: {:.0}x real time; \
         baseline (idle Stinger clock) {:.0}x; ratio {:.2}",
        c.sites, c.drilled, c.skipped, c.failed, c.campaign_s, c.wall_s, c.speed, c.baseline_clock_speed, c.ratio
    );
}

fn print_row(r: &AgentsRow) {
    println!(
        "{:>3} agents: CPU {:>5.1} % per agent ({:>5.1} % total), RSS {:>5.1} MiB per agent, status {:>4.1} Hz per agent, \
         events {}/{} ({} lost), {} queries unanswered, status RTT p50 {:.0} us p99 {:.0} us ({:.2}x the 1-agent baseline), \
         loop {:.0} wakes/s and {:.0} steps/s per agent",
        r.agents,
        r.cpu_percent_per_agent,
        r.cpu_percent_total,
        r.rss_mib_per_agent,
        r.status_hz_per_agent,
        r.events_received,
        r.events_expected,
        r.events_lost,
        r.failed_queries,
        r.status_rtt_p50_us,
        r.status_rtt_p99_us,
        r.rtt_ratio,
        r.loop_wakes_hz_per_agent,
        r.steps_hz_per_agent
    );
}

/// The simulated seconds per wall second of a Stinger's clock, from two status reads.
async fn clock_speed(robot: &Robot) -> Result<f64> {
    let a = robot.status().await?;
    let t = Instant::now();
    tokio::time::sleep(Duration::from_secs(2)).await;
    let b = robot.status().await?;
    Ok((b.time_s - a.time_s) / t.elapsed().as_secs_f64())
}

async fn campaign_speed(args: &BenchFleetArgs, programs: &Programs) -> Result<CampaignSpeed> {
    let dir = std::env::temp_dir().join(format!("stinger-bench-fleet-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let length_m = (args.sites as f64 * 6.0).max(20.0);
    let mine = stinger_fleet::mine_gen::generate(7, args.sites, length_m)?;
    let mine_path = dir.join("mine.toml");
    std::fs::write(&mine_path, toml::to_string(&mine.to_file())?)?;
    let campaign_path = dir.join("campaign.toml");
    std::fs::write(
        &campaign_path,
        format!(
            "name = \"bench-{}-sites\"\nmine = \"mine.toml\"\ntime_scale = {}\n[robots]\nstingers = [\"s1\", \"s2\"]\ndeployers = [\"d1\"]\nsupport = [\"u1\"]\n",
            args.sites, args.time_scale
        ),
    )?;
    let file = CampaignFile::from_file(&campaign_path)?;
    let campaign = file.resolve(
        &campaign_path,
        &stinger_fleet::campaign::of_mine::sites_of(&mine),
    )?;
    let options = LaunchOptions {
        programs: programs.clone(),
        time_scale: args.time_scale,
        robot_logs: false,
        agent_args: vec![],
        secure: None,
    };
    let mut local = start_fleet(&campaign, &options).await?;
    let s1 = local.fleet.robot("s1")?;
    let baseline = clock_speed(&s1).await?;
    // The campaign's own clock is nominal (wall time x the time scale): the simulated time
    // the Stingers really covered is read from their status.
    let sim0 = s1.status().await?.time_s;
    let t0 = Instant::now();
    let report = run_campaign(
        &local.fleet,
        &campaign,
        mine.depot_station_m,
        RunOptions::default(),
    )
    .await;
    let wall_s = t0.elapsed().as_secs_f64();
    let sim1 = s1.status().await.map(|s| s.time_s);
    local.procs.stop_all(Duration::from_secs(5));
    let _ = std::fs::remove_dir_all(&dir);
    let report = report?;
    let (drilled, skipped, failed) = report.counts();
    let campaign_s = sim1? - sim0;
    let speed = campaign_s / wall_s;
    Ok(CampaignSpeed {
        sites: args.sites,
        drilled,
        skipped,
        failed,
        time_scale: args.time_scale,
        campaign_s,
        wall_s,
        speed,
        baseline_clock_speed: baseline,
        ratio: speed / baseline,
    })
}

async fn agents_row(
    n: usize,
    args: &BenchFleetArgs,
    programs: &Programs,
    baseline_p50_us: Option<f64>,
) -> Result<AgentsRow> {
    let port = stinger_campaign::free_port()?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let session = stinger_client::ZenohOptions {
        mode: stinger_client::Mode::Router,
        listen: vec![endpoint.clone()],
        connect: vec![],
        config_file: None,
        no_scouting: true,
    }
    .open()
    .await?;
    let fleet = Fleet::from_session(session, "bench")?;
    let (mut procs, handles) = start_idle_agents(n, &endpoint, programs, &fleet).await?;
    let (status_seen, status_tasks) = count_statuses(&handles).await?;
    // Each event counter reads until told to stop, then drains what is still on its way (1 s
    // quiet).
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let event_tasks = count_events(&handles, &stop_rx).await?;

    let pids: Vec<u32> = procs.procs.iter().map(|p| p.pid()).collect();
    let cpu0: Vec<Option<f64>> = pids.iter().map(|p| cpu_s(*p)).collect();
    let status0 = status_seen.load(std::sync::atomic::Ordering::Relaxed);
    let loop0 = loop_counts(&handles).await;
    let t0 = Instant::now();
    let (mut rtt, failed_queries) = query_and_command(&handles, args).await;
    let wall = t0.elapsed().as_secs_f64();
    let loop1 = loop_counts(&handles).await;
    let status_total = status_seen.load(std::sync::atomic::Ordering::Relaxed) - status0;
    for t in &status_tasks {
        t.abort();
    }
    let cpu: Vec<f64> = pids
        .iter()
        .zip(&cpu0)
        .filter_map(|(p, c0)| Some((cpu_s(*p)? - (*c0)?) / wall * 100.0))
        .collect();
    let rss: Vec<f64> = pids
        .iter()
        .filter_map(|p| rss_mib(*p).map(|r| r.0))
        .collect();
    // Let the last events arrive (each task stops 3 s after its last event), then stop
    // counting status.
    let _ = stop_tx.send(true);
    let (events_expected, events_received, events_lost) =
        tally_events(event_tasks, &handles).await?;
    procs.stop_all(Duration::from_secs(5));
    rtt.sort_by(f64::total_cmp);
    let p50 = stinger_node::stats::percentile(&rtt, 0.5);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    Ok(AgentsRow {
        agents: n,
        cpu_percent_per_agent: mean(&cpu),
        cpu_percent_total: cpu.iter().sum(),
        rss_mib_per_agent: mean(&rss),
        status_hz_per_agent: status_total as f64 / n as f64 / wall,
        events_expected,
        events_received,
        events_lost,
        failed_queries,
        status_rtt_p50_us: p50,
        status_rtt_p99_us: stinger_node::stats::percentile(&rtt, 0.99),
        rtt_ratio: baseline_p50_us.map_or(1.0, |b| p50 / b),
        loop_wakes_hz_per_agent: (loop1.0 - loop0.0) as f64 / n as f64 / wall,
        steps_hz_per_agent: (loop1.1 - loop0.1) as f64 / n as f64 / wall,
    })
}

/// Every agent's loop wakes and control steps so far, summed (from status; an agent that does
/// not answer adds nothing).
async fn loop_counts(handles: &[Robot]) -> (u64, u64) {
    let mut total = (0, 0);
    for r in handles {
        if let Ok(s) = r.status().await {
            total.0 += s.link.wakes;
            total.1 += s.link.steps;
        }
    }
    total
}

/// Spawns `n` idle agents (`a000`, `a001`, ...; status at 10 Hz), clients of the router at
/// `endpoint`, waits for their tokens and returns their processes and handles.
async fn start_idle_agents(
    n: usize,
    endpoint: &str,
    programs: &Programs,
    fleet: &Fleet,
) -> Result<(Processes, Vec<Robot>)> {
    let mut procs = Processes::default();
    let ids: Vec<String> = (0..n).map(|i| format!("a{i:03}")).collect();
    for id in &ids {
        let args: Vec<String> = [
            "--id",
            id,
            "--namespace",
            "bench",
            "--mode",
            "client",
            "--connect",
            endpoint,
            "--no-scouting",
            "--status-hz",
            "10",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        procs.procs.push(Proc::spawn(
            &format!("stinger/{id}"),
            &programs.agent,
            &args,
            true,
        )?);
    }
    let robots: Vec<(Role, String)> = ids.iter().map(|i| (Role::Stinger, i.clone())).collect();
    stinger_campaign::launch::wait_for_tokens(
        fleet.session(),
        "bench",
        &robots,
        Duration::from_secs(30 + 2 * n as u64),
        &mut procs,
    )
    .await
    .context("agents did not come up")?;
    let handles: Vec<Robot> = ids
        .iter()
        .map(|i| {
            fleet
                .robot(i)
                .map(|r| r.with_timeout(Duration::from_secs(10)))
        })
        .collect::<std::result::Result<_, _>>()?;
    Ok((procs, handles))
}

/// Counts every agent's status publications in one counter, until the tasks are aborted.
async fn count_statuses(
    handles: &[Robot],
) -> Result<(
    std::sync::Arc<std::sync::atomic::AtomicU64>,
    Vec<tokio::task::JoinHandle<()>>,
)> {
    let status_seen = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let mut status_tasks = Vec::new();
    for r in handles {
        let mut st = r.statuses().await?;
        let seen = status_seen.clone();
        status_tasks.push(tokio::spawn(async move {
            while st.next().await.is_ok() {
                seen.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
        }));
    }
    Ok((status_seen, status_tasks))
}

/// What one agent's event counter saw: events received, events lost (gaps in the sequence
/// and missed counts), the last sequence number.
type EventCount = (u64, u64, Option<u64>);

/// Follows every agent's events, counting those received and the gaps, until `stop` turns
/// true and a second passes without an event.
async fn count_events(
    handles: &[Robot],
    stop_rx: &tokio::sync::watch::Receiver<bool>,
) -> Result<Vec<tokio::task::JoinHandle<EventCount>>> {
    let mut event_tasks = Vec::new();
    for r in handles {
        let mut ev = r.events().await?;
        let mut stop = stop_rx.clone();
        event_tasks.push(tokio::spawn(async move {
            let (mut got, mut lost, mut last): EventCount = (0, 0, None);
            loop {
                let quiet = if *stop.borrow() { 1 } else { 3600 };
                let next = tokio::select! {
                    n = tokio::time::timeout(Duration::from_secs(quiet), ev.next()) => n,
                    _ = stop.changed() => continue,
                };
                match next {
                    Ok(Ok(e)) => {
                        if let Some(l) = last {
                            lost += e.seq.saturating_sub(l + 1);
                        }
                        last = Some(e.seq);
                        got += 1;
                    }
                    Ok(Err(ClientError::EventsMissed { count })) => lost += count,
                    _ => break,
                }
            }
            (got, lost, last)
        }));
    }
    Ok(event_tasks)
}

/// Over the window: asks every agent's status in turn (round trips in microseconds) and sends
/// each the estop/reset pairs; returns the round trips and the queries that failed.
async fn query_and_command(handles: &[Robot], args: &BenchFleetArgs) -> (Vec<f64>, u64) {
    let t0 = Instant::now();
    let mut rtt = Vec::new();
    let window = Duration::from_secs_f64(args.window_s.max(1.0));
    let mut sent_pairs = 0;
    let mut failed_queries = 0u64;
    while t0.elapsed() < window {
        for r in handles {
            let t = Instant::now();
            match r.status().await {
                Ok(_) => rtt.push(t.elapsed().as_secs_f64() * 1e6),
                Err(_) => failed_queries += 1,
            }
        }
        if sent_pairs < args.command_pairs {
            for r in handles {
                if r.estop().await.is_err() || r.reset().await.is_err() {
                    failed_queries += 1;
                }
            }
            sent_pairs += 1;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    (rtt, failed_queries)
}

/// Events expected, received and lost over every agent. Every agent numbers `started` (seq 0)
/// and 4 events per pair (estop: goal-less stop, phase change; reset: cleared, phase change);
/// expected is what the agents numbered (their last seq + 1), so a tail lost is counted too.
async fn tally_events(
    event_tasks: Vec<tokio::task::JoinHandle<EventCount>>,
    handles: &[Robot],
) -> Result<(u64, u64, u64)> {
    let mut events_received = 0;
    let mut events_lost = 0;
    for t in event_tasks {
        let (got, lost, _last) = t.await?;
        events_received += got;
        events_lost += lost;
    }
    let mut events_expected = 0;
    for r in handles {
        let recent = r.recent_events().await.unwrap_or_default();
        events_expected += recent.iter().map(|e| e.seq + 1).max().unwrap_or(0);
    }
    let events_lost = events_lost.max(events_expected.saturating_sub(events_received));
    Ok((events_expected, events_received, events_lost))
}
