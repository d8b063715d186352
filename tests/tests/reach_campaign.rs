//! The measure issue 19 is judged by: a campaign over a mine made of real Koutzi sections and
//! generated ones (`stinger_plan::sections`), three Stingers, two deployment robots and a
//! support robot, each its own process on loopback, the deployers planning with their own arm
//! (`[robots.arms]`). Of the sites a brute-force search (`planner/tests/common/brute.rs`, 2.5 cm
//! and 2 deg steps) can brace in the deployer's region, at least 90 % must be drilled to depth
//! (`succeeded`), and no site may fail (no fall, no overload, no fault after a hand-over nor
//! while a Stinger is released from its last brace).
//!
//! The default run is lean (three sites, 10 mm holes). The big run is the ignored test:
//! `STINGER_REACH_SEEDS=2 STINGER_REACH_DEPTH_MM=100 cargo test -p stinger-tests --test
//! reach_campaign -- --ignored --nocapture` (`STINGER_REACH_SITE_TIMEOUT_S`, default 1800 s of robot time) (every Koutzi section and 7 families x seeds, with
//! the default arm and with a given one); it prints each site's oracle, plan and outcome, and
//! writes the reports under `out/reach-campaign/`.

#[path = "../../planner/tests/common/brute.rs"]
#[allow(dead_code)]
mod brute;

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Duration;

use stinger_campaign::{run_campaign, start_fleet, RunOptions};
use stinger_fleet::campaign::{CampaignReport, SiteOutcome};
use stinger_fleet::mine::Mine;
use stinger_plan::sections::{generate, Family};
use stinger_plan::{DeployerArm, PlanOutcome};
use stinger_proto::RobotSpec;

/// As the other fleet tests: fast enough for CI, slow enough for six robots on two cores.
const TIME_SCALE: f64 = 40.0;
/// Sections (and sites) this far apart along the tunnel.
const SPACING_M: f64 = 5.0;

/// One section of the test mine: its name and outline.
struct Cut {
    name: String,
    points_m: Vec<[f64; 2]>,
}

fn koutzi(names: &[&str]) -> Vec<Cut> {
    let json: serde_json::Value =
        serde_json::from_str(stinger_sim::shapes::KOUTZI_JSON).expect("the shipped sections");
    json["sections"]
        .as_array()
        .expect("a sections array")
        .iter()
        .filter(|s| names.is_empty() || names.contains(&s["name"].as_str().unwrap_or("")))
        .map(|s| Cut {
            name: s["name"].as_str().unwrap_or("?").to_string(),
            points_m: serde_json::from_value(s["points_m"].clone()).expect("points"),
        })
        .collect()
}

fn generated(family: Family, seed: u64) -> Cut {
    Cut {
        name: format!("{family:?}-{seed}"),
        points_m: generate(family, seed).iter().map(|p| [p.x, p.y]).collect(),
    }
}

/// The mine: one section and one site (`site-NN`) every 5 m from 5 m, the depot at 0.
fn mine_toml(cuts: &[Cut]) -> String {
    let mut t = String::from("name = \"reach-measure\"\ndepot_station_m = 0.0\n");
    for (i, c) in cuts.iter().enumerate() {
        let station = SPACING_M * (i + 1) as f64;
        let pts: Vec<String> = c
            .points_m
            .iter()
            .map(|p| format!("[{}, {}]", p[0], p[1]))
            .collect();
        let _ = write!(
            t,
            "[[sections]]\nstation_m = {station}\nname = \"{}\"\npoints_m = [{}]\n",
            c.name,
            pts.join(", ")
        );
    }
    for i in 0..cuts.len() {
        let station = SPACING_M * (i + 1) as f64;
        let _ = write!(
            t,
            "[[sites]]\nid = \"site-{i:02}\"\nstation_m = {station}\n"
        );
    }
    t
}

fn arm_toml(id: &str, a: &DeployerArm) -> String {
    format!(
        "[robots.arms.{id}]\nbase_height_m = {}\nbase_x_m = [{}, {}]\nstandoff_m = {}\n\
         reach_m = {}\npayload_kg = {}\ngripper_kg = {}\nwrist_yaw_rad = [{}, {}]\n",
        a.base_height_m,
        a.base_x_m[0],
        a.base_x_m[1],
        a.standoff_m,
        a.reach_m,
        a.payload_kg,
        a.gripper_kg,
        a.wrist_yaw_rad[0],
        a.wrist_yaw_rad[1]
    )
}

/// What one campaign measured.
#[derive(Debug, Default)]
struct Tally {
    sites: usize,
    oracle: usize,
    succeeded_of_oracle: usize,
    planner_only: usize,
    /// Sites the oracle braces that were not drilled to depth: (site, section, outcome).
    short: Vec<(String, String, String)>,
    /// Sites that failed: (site, section, outcome).
    faults: Vec<(String, String, String)>,
}

impl Tally {
    fn percent(&self) -> f64 {
        if self.oracle == 0 {
            100.0
        } else {
            100.0 * self.succeeded_of_oracle as f64 / self.oracle as f64
        }
    }
}

/// Runs the campaign over `cuts` with both deployers holding with `arm`, judges every site
/// with the oracle in that arm's region, and tallies.
async fn measure(
    label: &str,
    cuts: &[Cut],
    arm: DeployerArm,
    depth_mm: f64,
    site_timeout_s: f64,
) -> Tally {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../out/reach-campaign")
        .join(format!("{label}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("out/ is writable");
    std::fs::write(dir.join("mine.toml"), mine_toml(cuts)).expect("mine written");
    let campaign_toml = format!(
        "name = \"{label}\"\nmine = \"mine.toml\"\ntime_scale = {TIME_SCALE}\n\
         site_timeout_s = {site_timeout_s}\n\
         [robots]\nstingers = [\"s1\", \"s2\", \"s3\"]\ndeployers = [\"d1\", \"d2\"]\n\
         support = [\"u1\"]\n{}{}[drill]\ndepth_mm = {depth_mm}\n",
        arm_toml("d1", &arm),
        arm_toml("d2", &arm)
    );
    let path = dir.join("campaign.toml");
    std::fs::write(&path, campaign_toml).expect("campaign written");
    let (c, mine) = stinger_campaign::load(&path).expect("a valid campaign");
    let options =
        stinger_tests::local_options(stinger_tests::programs_under_test!(), c.time_scale, vec![]);
    let mut local = start_fleet(&c, &options).await.expect("the fleet starts");
    let report = run_campaign(
        &local.fleet,
        &c,
        mine.depot_station_m,
        RunOptions {
            verbose: std::env::var_os("STINGER_CAMPAIGN_VERBOSE").is_some(),
            lost_after: Duration::from_secs(2),
            ..RunOptions::default()
        },
    )
    .await
    .expect("the campaign runs");
    local.procs.stop_all(Duration::from_secs(5));
    drop(local);
    let json = serde_json::to_string_pretty(&report).unwrap_or_default();
    let _ = std::fs::write(dir.join("report.json"), json);
    eprintln!("{label}:\n{}", report.table());
    tally(&mine, &report, &arm, depth_mm / 1000.0)
}

fn tally(mine: &Mine, report: &CampaignReport, arm: &DeployerArm, depth_m: f64) -> Tally {
    let spec = RobotSpec::default();
    let mut t = Tally::default();
    for r in &report.sites {
        let mut site = mine.site(&r.site).expect("a site of the mine").clone();
        site.depth_m = depth_m;
        let section = mine.section_at(site.station_m).name.clone();
        let mut req = mine.plan_request(&site, &spec).expect("a valid request");
        req.set_arm(*arm);
        let oracle = brute::brute_force(&req).is_some();
        let planned = matches!(
            mine.plan_site_with(&site, &spec, arm),
            Ok(PlanOutcome::Feasible(_))
        );
        t.sites += 1;
        t.oracle += oracle as usize;
        t.planner_only += (planned && !oracle) as usize;
        let ok = r.outcome == SiteOutcome::Succeeded;
        t.succeeded_of_oracle += (oracle && ok) as usize;
        let row = (r.site.clone(), section, r.outcome.words());
        eprintln!(
            "{} {:<28} oracle {:<5} planner {:<5} {}",
            row.0, row.1, oracle, planned, row.2
        );
        // Any failure is a fault here: at the site after its hand-over, or before the site
        // while its Stinger was released from the brace of the site before.
        if matches!(r.outcome, SiteOutcome::Failed { .. }) {
            t.faults.push(row.clone());
        }
        if oracle && !ok {
            t.short.push(row);
        }
    }
    eprintln!(
        "{} sites, the oracle braces {}, drilled to depth {} of them ({:.0} %), {} braced by the \
         planner alone; not drilled: {:?}; failed: {:?}",
        t.sites,
        t.oracle,
        t.succeeded_of_oracle,
        t.percent(),
        t.planner_only,
        t.short,
        t.faults
    );
    t
}

/// The lean run: two real sections and a generated one, 10 mm holes, the default arm.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_campaign_drills_what_the_brute_force_braces_in_the_deployers_reach() {
    let mut cuts = koutzi(&["koutzi-x+023.5", "koutzi-x+050.5"]);
    cuts.push(generated(Family::Sloped, 3));
    let t = measure("lean", &cuts, DeployerArm::default(), 10.0, 1800.0).await;
    assert!(t.oracle >= 2, "the mine must have brace-able sites: {t:?}");
    assert!(t.faults.is_empty(), "{t:?}");
    assert!(t.percent() >= 90.0, "{t:?}");
}

/// A given arm for the big run: a wider track and a longer reach than the default, so the
/// region is about the issue's given one (+-0.6 m, 0.6-1.7 m above the floor, +-20 deg).
fn given_arm() -> DeployerArm {
    DeployerArm {
        base_x_m: [-0.4, 0.4],
        reach_m: 1.6,
        ..DeployerArm::default()
    }
}

fn env_number(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "the big run: minutes; STINGER_REACH_SEEDS, STINGER_REACH_DEPTH_MM"]
async fn the_big_campaign_drills_nine_in_ten_of_what_the_brute_force_braces() {
    let seeds = env_number("STINGER_REACH_SEEDS", 2.0) as u64;
    let depth_mm = env_number("STINGER_REACH_DEPTH_MM", 100.0);
    // The campaign's time-outs are the robots' own time (`stinger_campaign::deadline`), so a
    // loaded machine running the simulators slower than their scale needs no longer one.
    let site_timeout_s = env_number("STINGER_REACH_SITE_TIMEOUT_S", 1800.0);
    let mut cuts = koutzi(&[]);
    for family in Family::ALL {
        for seed in 0..seeds {
            cuts.push(generated(family, 200 + seed));
        }
    }
    let mut failed = Vec::new();
    for (label, arm) in [
        ("default-arm", DeployerArm::default()),
        ("given-arm", given_arm()),
    ] {
        let t = measure(label, &cuts, arm, depth_mm, site_timeout_s).await;
        if t.percent() < 90.0 || !t.faults.is_empty() {
            failed.push((label, t));
        }
    }
    assert!(failed.is_empty(), "{failed:?}");
}
