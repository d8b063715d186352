//! Issue 19 over the network: a campaign whose sites each drill a pattern of holes from one brace
//! (`[drill] holes_deg`), its robots processes on loopback (this crate's `*-under-test`
//! programs, scouting off, a free port). The deployer plans each hole from the brace it places
//! (`PlacedPlan::holes`: a capacity per hole); the Stinger drills them in order at
//! `min(thrust, that hole's capacity)` and gives the brace its preload back after each.
//!
//! The report must list every hole, in order, with its alignment, depth (to the campaign's
//! depth) and thrust (the campaign's, under the hole's own capacity), and the legs' forces
//! before and after each: every hole starts, and ends, at the brace's preload (the forces the
//! first hole started from) within the controller's preload tolerance, so the holes do not
//! ratchet the brace.

use std::path::PathBuf;
use std::time::Duration;

use stinger_campaign::{run_campaign, start_fleet, RunOptions};
use stinger_fleet::campaign::{Campaign, SiteOutcome};

/// As the other fleet tests.
const TIME_SCALE: f64 = 40.0;
const HOLE_MM: f64 = 10.0;
/// The campaign's thrust: more than some holes' capacity, so each hole's own cap shows.
const THRUST_N: f64 = 650.0;
/// The pattern: the up axis and two turns to one side, inside what the compliant brace's check
/// (statics (5)) lets the planner's braces in these sections take: turned the other way, +0.8
/// deg put 944 N on a central leg (limit 900 N) at this thrust, and the hole was refused.
const PATTERN_DEG: [f64; 3] = [0.0, -0.8, -1.6];

/// Two Koutzi sections the planner braces in, one site each.
const MINE: &str = r#"
name = "holes"
depot_station_m = 0.0
[[sections]]
station_m = 5.0
koutzi = "koutzi-x+023.5"
[[sections]]
station_m = 15.0
koutzi = "koutzi-x+061.0"
[[sites]]
id = "a"
station_m = 5.0
[[sites]]
id = "c"
station_m = 15.0
"#;

fn campaign(dir: &std::path::Path) -> Campaign {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("mine.toml"), MINE).unwrap();
    let path = dir.join("campaign.toml");
    let pattern: Vec<String> = PATTERN_DEG.iter().map(|d| format!("{d:.1}")).collect();
    let text = format!(
        "name = \"holes\"\nmine = \"mine.toml\"\ntime_scale = {TIME_SCALE}\nsites = [\"c\", \"a\"]\n\
         [robots]\nstingers = [\"s1\"]\ndeployers = [\"d1\"]\n\
         [drill]\ndepth_mm = {HOLE_MM}\nthrust_n = {THRUST_N}\nholes_deg = [{}]\n",
        pattern.join(", ")
    );
    std::fs::write(&path, text).unwrap();
    stinger_campaign::load(&path).unwrap().0
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn each_hole_of_a_pattern_is_drilled_to_depth_at_its_thrust_and_the_brace_comes_back_to_its_preload(
) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../out/fleet-holes")
        .join(std::process::id().to_string());
    let _ = std::fs::remove_dir_all(&dir);
    let c = campaign(&dir);
    let options =
        stinger_tests::local_options(stinger_tests::programs_under_test!(), c.time_scale, vec![]);
    let mut local = start_fleet(&c, &options).await.unwrap();
    let report = run_campaign(
        &local.fleet,
        &c,
        0.0,
        RunOptions {
            verbose: true,
            lost_after: Duration::from_secs(2),
            ..RunOptions::default()
        },
    )
    .await
    .unwrap();
    local.procs.stop_all(Duration::from_secs(5));
    drop(local);
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{}", report.table());

    // The controller's preload tolerance: each leg within this share of the preload.
    let tolerance = stinger_control::ControllerConfig::default().preload_tolerance;
    assert!(report.succeeded(), "{}", report.table());
    for site in &report.sites {
        assert_eq!(site.outcome, SiteOutcome::Succeeded, "{}", report.table());
        assert_eq!(
            site.holes.len(),
            PATTERN_DEG.len(),
            "{}: {:?}",
            site.site,
            site.holes
        );
        let preload = site.holes[0]
            .forces_before_n
            .expect("forces before the first hole");
        assert!(
            preload.iter().all(|f| *f > 50.0),
            "{}: braced {preload:?}",
            site.site
        );
        for (i, (hole, deg)) in site.holes.iter().zip(PATTERN_DEG).enumerate() {
            let what = format!("{} hole {i} ({deg:+} deg): {hole:?}", site.site);
            assert!((hole.align_rad - deg.to_radians()).abs() < 1e-9, "{what}");
            assert_eq!(hole.outcome, "succeeded", "{what}");
            assert!(hole.depth_m >= HOLE_MM / 1000.0 - 1e-4, "{what}");
            let capacity = hole.thrust_capacity_n.expect("a capacity per hole");
            let thrust = hole.thrust_n.expect("a thrust asked");
            assert!(
                (thrust - THRUST_N.min(capacity)).abs() < 1e-9,
                "the campaign's thrust under the hole's own capacity: {what}"
            );
            for (when, forces) in [
                ("before", hole.forces_before_n),
                ("after", hole.forces_after_n),
            ] {
                let forces = forces.unwrap_or_else(|| panic!("forces {when}: {what}"));
                for leg in 0..3 {
                    assert!(
                        (forces[leg] / preload[leg] - 1.0).abs() <= tolerance,
                        "leg {leg} {when} the hole at {forces:?}, the preload {preload:?}: {what}"
                    );
                }
            }
        }
    }
    // The pattern's holes are not all the same hole: their capacities differ off the axis.
    let c = report.sites.iter().find(|s| s.site == "c").unwrap();
    let caps: Vec<f64> = c.holes.iter().filter_map(|h| h.thrust_capacity_n).collect();
    assert!(
        caps.windows(2).any(|w| (w[0] - w[1]).abs() > 1.0),
        "each hole planned along its own line: {caps:?}"
    );
}
