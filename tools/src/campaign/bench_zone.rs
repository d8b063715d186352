//! `stingerctl bench-zone`: how soon a zone stop has stopped every robot in the zone
//! (docs/BENCHMARKS.md, "Zone stop"), on a local fleet (`--stingers` agents, `--deployers`
//! deployment robots and a support robot, each its own process, on one router over loopback).
//!
//! Each round sends one stop covering the whole drift and times every robot's answer from the
//! moment the order left: a robot answers only once its loop has stopped it (as `estop` does),
//! so the last answer is the time until every robot in the zone was stopped, as the sender
//! learns it. The baseline, in the same run: one query that every robot's `status` answers,
//! through the same router. Then a clear and each robot's own reset, for the next round.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use serde::Serialize;
use stinger_campaign::launch::Programs;
use stinger_campaign::{start_fleet, LaunchOptions};
use stinger_client::Fleet;
use stinger_fleet::campaign::CampaignFile;
use stinger_proto::codec::{self, Format};
use stinger_proto::wire::NoArgs;
use stinger_proto::zone::{zone_key, ZoneAction, ZoneAnswer, ZoneOrder};
use zenoh::bytes::Encoding;
use zenoh::query::{ConsolidationMode, QueryTarget};

use crate::fleet::bench::{latency, Latency};
use crate::fleet::net::block_on;

/// `stingerctl bench-zone`.
#[derive(clap::Args, Debug, Clone)]
pub struct BenchZoneArgs {
    /// Stinger agents in the zone.
    #[arg(long, default_value_t = 4)]
    pub stingers: usize,
    /// Deployment robots in the zone.
    #[arg(long, default_value_t = 2)]
    pub deployers: usize,
    /// Stop, clear and reset rounds.
    #[arg(long, default_value_t = 30)]
    pub rounds: usize,
    /// Where the robot programs are (default: beside stingerctl).
    #[arg(long)]
    pub bin_dir: Option<PathBuf>,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
}

/// What `bench-zone` measures.
#[derive(Debug, Clone, Serialize)]
pub struct ZoneBench {
    /// Robots in the zone (each answers every order).
    pub robots: usize,
    /// Rounds measured.
    pub rounds: usize,
    /// Order sent to the first robot's answer (stopped).
    pub first_stopped: Latency,
    /// Order sent to the last robot's answer: every robot in the zone stopped.
    pub all_stopped: Latency,
    /// The longest of those, microseconds.
    pub all_stopped_max_us: f64,
    /// The baseline: one query every robot's `status` answers, to its last answer.
    pub status_all: Latency,
    /// `all_stopped` median over `status_all` median.
    pub ratio_p50: f64,
    /// Answers that did not say stopped, or robots that did not answer (should be 0).
    pub not_stopped: usize,
}

/// Runs `bench-zone`.
pub fn run(args: BenchZoneArgs) -> Result<ExitCode> {
    anyhow::ensure!(
        (1..=32).contains(&args.stingers) && (1..=8).contains(&args.deployers),
        "--stingers allowed 1 ..= 32, --deployers 1 ..= 8"
    );
    anyhow::ensure!(args.rounds >= 1, "--rounds allowed >= 1");
    let programs = match &args.bin_dir {
        Some(d) => Programs::in_dir(d)?,
        None => Programs::beside_current_exe()?,
    };
    let b = block_on(async {
        let b = bench(&args, &programs).await?;
        print(&b, args.json)?;
        Ok(if b.not_stopped == 0 {
            ExitCode::SUCCESS
        } else {
            ExitCode::FAILURE
        })
    })?;
    Ok(b)
}

fn print(b: &ZoneBench, json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(b)?);
        return Ok(());
    }
    let ms = |l: &Latency| format!("p50 {:.2} ms, p99 {:.2} ms", l.p50_us / 1e3, l.p99_us / 1e3);
    println!("zone stop, {} robots, {} rounds", b.robots, b.rounds);
    println!("  first robot stopped   {}", ms(&b.first_stopped));
    println!(
        "  every robot stopped   {}, max {:.2} ms",
        ms(&b.all_stopped),
        b.all_stopped_max_us / 1e3
    );
    println!("  baseline: status of every robot  {}", ms(&b.status_all));
    println!("  ratio (p50)           {:.2}", b.ratio_p50);
    println!("  not stopped           {}", b.not_stopped);
    Ok(())
}

/// A fleet of `args`' robots on a short generated drift, started from a campaign file of its
/// own in a scratch folder (removed at the end).
async fn bench(args: &BenchZoneArgs, programs: &Programs) -> Result<ZoneBench> {
    let dir = std::env::temp_dir().join(format!("stinger-bench-zone-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let result = bench_in(args, programs, &dir).await;
    let _ = std::fs::remove_dir_all(&dir);
    result
}

async fn bench_in(
    args: &BenchZoneArgs,
    programs: &Programs,
    dir: &std::path::Path,
) -> Result<ZoneBench> {
    let mine = stinger_fleet::mine_gen::generate(3, 2, 30.0)?;
    let mine_path = dir.join("mine.toml");
    std::fs::write(&mine_path, toml::to_string(&mine.to_file())?)?;
    let ids = |p: &str, n: usize| -> String {
        let v: Vec<String> = (1..=n).map(|i| format!("\"{p}{i}\"")).collect();
        v.join(", ")
    };
    let campaign_path = dir.join("campaign.toml");
    std::fs::write(
        &campaign_path,
        format!(
            "name = \"bench-zone\"\nmine = \"mine.toml\"\n[robots]\nstingers = [{}]\ndeployers = [{}]\nsupport = [\"u1\"]\n",
            ids("s", args.stingers),
            ids("d", args.deployers)
        ),
    )?;
    let file = CampaignFile::from_file(&campaign_path)?;
    let campaign = file.resolve(
        &campaign_path,
        &stinger_fleet::campaign::of_mine::sites_of(&mine),
    )?;
    let options = LaunchOptions {
        programs: programs.clone(),
        time_scale: 1.0,
        robot_logs: false,
        agent_args: vec![],
        secure: None,
    };
    let mut local = start_fleet(&campaign, &options).await?;
    let robots = args.stingers + args.deployers + 1;
    let out = rounds(
        &local.fleet,
        &campaign.robots,
        robots,
        args.rounds,
        mine.length_m,
    )
    .await;
    local.procs.stop_all(Duration::from_secs(5));
    out
}

async fn rounds(
    fleet: &Fleet,
    ids: &stinger_fleet::campaign::file::RobotIds,
    robots: usize,
    rounds: usize,
    length_m: f64,
) -> Result<ZoneBench> {
    let ns = fleet.namespace().to_string();
    let order = ZoneOrder {
        by: "bench-zone".into(),
        from_m: 0.0,
        to_m: length_m,
        margin_m: 3.0,
    };
    let (mut first, mut all, mut status) = (Vec::new(), Vec::new(), Vec::new());
    let mut not_stopped = 0;
    for _ in 0..rounds {
        status.push(
            answers_to(fleet, &format!("{ns}/*/*/status"), None, robots)
                .await?
                .1,
        );
        let stop = codec::encode(&order, Format::MsgPack)?;
        let key = zone_key(&ns, "zone-bench", ZoneAction::Stop);
        let (answers, last, first_s) = stop_answers(fleet, &key, stop, robots).await?;
        not_stopped += robots - answers.iter().filter(|a| a.stopped).count();
        first.push(first_s);
        all.push(last);
        let clear = codec::encode(&order, Format::MsgPack)?;
        let key = zone_key(&ns, "zone-bench", ZoneAction::Clear);
        answers_to(fleet, &key, Some(clear), robots).await?;
        reset_all(fleet, ids).await?;
    }
    let all_stopped_max_us = all.iter().cloned().fold(0.0, f64::max) * 1e6;
    let (first, all, status) = (latency(first), latency(all), latency(status));
    Ok(ZoneBench {
        robots,
        rounds,
        ratio_p50: all.p50_us / status.p50_us,
        first_stopped: first,
        all_stopped: all,
        all_stopped_max_us,
        status_all: status,
        not_stopped,
    })
}

/// One query with `payload` on `key` that every robot answers: the ok replies' payloads (each
/// with its arrival), and the seconds from sending it to the last answer.
async fn answers_to(
    fleet: &Fleet,
    key: &str,
    payload: Option<Vec<u8>>,
    robots: usize,
) -> Result<(Vec<(Vec<u8>, f64)>, f64)> {
    let t0 = Instant::now();
    let mut get = fleet
        .session()
        .get(key)
        .target(QueryTarget::All)
        .consolidation(ConsolidationMode::None)
        .timeout(Duration::from_secs(5));
    if let Some(p) = payload {
        get = get
            .payload(p)
            .encoding(Encoding::from(Format::MsgPack.encoding()));
    }
    let replies = get.await.map_err(|e| anyhow::anyhow!("query {key}: {e}"))?;
    let (mut got, mut replied) = (Vec::new(), 0);
    let mut last = 0.0;
    while let Ok(r) = replies.recv_async().await {
        last = t0.elapsed().as_secs_f64();
        replied += 1;
        if let Ok(s) = r.result() {
            got.push((s.payload().to_bytes().into_owned(), last));
        }
    }
    anyhow::ensure!(
        replied == robots,
        "{key}: {replied} of {robots} robots answered"
    );
    Ok((got, last))
}

/// A stop's answers, the seconds to the last and to the first.
async fn stop_answers(
    fleet: &Fleet,
    key: &str,
    stop: Vec<u8>,
    robots: usize,
) -> Result<(Vec<ZoneAnswer>, f64, f64)> {
    let (got, last) = answers_to(fleet, key, Some(stop), robots).await?;
    let first = got.iter().map(|(_, t)| *t).fold(f64::INFINITY, f64::min);
    let answers = got
        .iter()
        .map(|(b, _)| codec::decode_as::<ZoneAnswer>(b, Format::MsgPack))
        .collect::<Result<Vec<_>, _>>()
        .context("a zone answer that does not decode")?;
    Ok((answers, last, first))
}

/// Each robot's own reset, so the next round's stop stops it again.
async fn reset_all(fleet: &Fleet, ids: &stinger_fleet::campaign::file::RobotIds) -> Result<()> {
    for id in &ids.stingers {
        fleet.robot(id)?.reset().await?;
    }
    for id in &ids.deployers {
        fleet.deployer(id)?.command("reset", &NoArgs {}).await?;
    }
    for id in &ids.support {
        fleet.support(id)?.command("reset", &NoArgs {}).await?;
    }
    Ok(())
}
