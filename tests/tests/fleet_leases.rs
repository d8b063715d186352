//! The sample campaigns with `rules.reserve_zones` (`docs/fleet.md`, "Zone leases"): the local
//! fleet starts its deployment and support robots with `--reserve-zones`, every site ends
//! well, the report carries the leases the deployers held, and the rules read from the report
//! alone find no robot in a lane without its lease and no two robots in one lane (two
//! deployers without leases share lanes for minutes).

use std::path::PathBuf;
use std::time::Duration;

use stinger_campaign::{run_campaign, start_fleet, RunOptions};

/// A shipped sample campaign (`fleet/campaigns/{name}.toml`), its robots reserving zones (as
/// `koutzi-two-arms-leases` ships), in a fresh folder.
fn sample_with_leases(name: &str) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join(format!("fleet/campaigns/{name}.toml"))).unwrap();
    let mine = root.join("fleet/mines/koutzi-sample.toml");
    let text = text
        .replace(
            "mine = \"../mines/koutzi-sample.toml\"",
            &format!("mine = {:?}", mine.display().to_string()),
        )
        .replace("reserve_zones = true\n", "")
        .replace(
            "assign = \"auto\"",
            "assign = \"auto\"\nreserve_zones = true",
        );
    assert!(text.contains("reserve_zones = true"), "{text}");
    let dir = std::env::temp_dir().join(format!("stinger-leases-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("campaign.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn campaigns_whose_robots_reserve_zones_keep_every_robot_in_its_leases() {
    // One after the other: both at once would be twelve robots on two cores.
    for (name, deployers) in [("koutzi-sample", 1), ("koutzi-two-arms-leases", 2)] {
        campaign_keeps_its_robots_in_their_leases(name, deployers).await;
    }
}

async fn campaign_keeps_its_robots_in_their_leases(name: &str, deployers: usize) {
    let path = sample_with_leases(name);
    let (c, mine) = stinger_campaign::load(&path).unwrap();
    assert!(c.reserve_zones);
    let options =
        stinger_tests::local_options(stinger_tests::programs_under_test!(), c.time_scale, vec![]);
    let mut local = start_fleet(&c, &options).await.unwrap();
    let report = run_campaign(
        &local.fleet,
        &c,
        mine.depot_station_m,
        RunOptions {
            lost_after: Duration::from_secs(2),
            ..RunOptions::default()
        },
    )
    .await
    .unwrap();
    local.procs.stop_all(Duration::from_secs(5));
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
    eprintln!("{}", report.table());
    assert!(report.succeeded(), "{}", report.table());

    // Each deployer held a lease on every lane zone it was in, and the report alone says so.
    assert_eq!(c.robots.deployers.len(), deployers);
    let zones: Vec<&str> = c
        .drift
        .as_ref()
        .unwrap()
        .zones
        .iter()
        .map(|z| z.name.as_str())
        .collect();
    for d in &c.robots.deployers {
        let held: Vec<_> = report.leases.iter().filter(|l| &l.robot == d).collect();
        assert!(!held.is_empty(), "{name}: no lease of {d} in the report");
        for p in report.tracks[d]
            .iter()
            .filter(|p| zones.contains(&p.place.as_str()))
        {
            assert!(
                held.iter().any(|l| l.resource == p.place),
                "{name}: {d} in {} with no lease of it: {:?}",
                p.place,
                report.leases
            );
        }
    }
    for l in &report.leases {
        assert!(
            l.to_s >= l.from_s && zones.contains(&l.resource.as_str()),
            "{l:?}"
        );
    }
    let t = &report.traffic;
    if !t.passed_braced.is_empty() {
        let json = serde_json::to_string_pretty(&report).unwrap();
        let out = std::env::temp_dir().join(format!("stinger-leases-{name}-report.json"));
        std::fs::write(&out, json).unwrap();
        eprintln!("{name}: report in {}", out.display());
    }
    assert!(
        t.unleased.is_empty() && t.shared_lanes.is_empty(),
        "{name}: {t:?}"
    );
    // One deployer never passes a braced Stinger (the schedule); with two, one standing beyond
    // a site can be shut in by the Stinger braced there and is later sent across it: the
    // schedule does not know where its deployers stand (docs/fleet.md, "Zone leases").
    if deployers == 1 {
        assert!(t.passed_braced.is_empty(), "{name}: {t:?}");
    }
}
