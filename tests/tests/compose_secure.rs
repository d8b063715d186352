//! The compose fleet in secure mode (issue 12; `deploy/compose.secure.yml` over
//! `deploy/compose.yml`, docs/security.md), on real containers. Without the Docker engine or the
//! image (`deploy/build-images`) it skips, saying why; in CI it fails instead.
//!
//! Every container runs with its own subject of the certificates the `certs` service made in
//! the fleet's volume: the health checks as an observer, the campaign as a mission. On the
//! fleet's own network, an observer reads a Stinger but its e-stop changes nothing, a client
//! without TLS gets no session, the router's REST plugin is off, and the sample campaign gives
//! the same sites as on the host.

use std::process::Output;

use stinger_tests::compose::{can_run, host_campaign, outcomes, ComposeFleet, FleetSpec};

const OBSERVER: &str = "/certs/observer-health/zenoh.json5";
const PLAIN: &str = "/etc/stinger/robot.json5";

/// `stingerctl args` in a container on the fleet's network; its output.
fn ctl(fleet: &ComposeFleet, args: &[&str]) -> Output {
    fleet.stingerctl(args).output().expect("compose run starts")
}

fn text(out: &Output) -> String {
    format!(
        "{}: {}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// s1's phase and fault as the mission subject reads them.
fn phase_of_s1(fleet: &ComposeFleet) -> (String, serde_json::Value) {
    let out = ctl(
        fleet,
        &[
            "status",
            "--id",
            "s1",
            "--json",
            "--zenoh-config",
            fleet.mission_config(),
        ],
    );
    assert!(out.status.success(), "the mission reads s1: {}", text(&out));
    let status: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(&out)));
    (
        status["phase"].as_str().unwrap_or("?").to_string(),
        status["fault"].clone(),
    )
}

#[test]
fn the_secure_compose_fleet_runs_its_campaign_and_refuses_observers_and_plain_clients() {
    let Some(_one) = can_run("secure compose fleet") else {
        return;
    };
    let spec = FleetSpec {
        secure: true,
        ..FleetSpec::default()
    };
    // Healthy already says much: every health check is an observer's TLS session through the
    // router, reading each robot's token and status.
    let fleet = ComposeFleet::up("secure", &spec).expect("the secure fleet comes up");

    // An observer reads s1, and its e-stop reaches no queryable: no reply, nothing moves.
    let out = ctl(
        &fleet,
        &["status", "--id", "s1", "--json", "--zenoh-config", OBSERVER],
    );
    assert!(out.status.success(), "an observer reads: {}", text(&out));
    let before = phase_of_s1(&fleet);
    assert_eq!(before.0, "stowed", "{before:?}");
    let out = ctl(
        &fleet,
        &[
            "estop",
            "--id",
            "s1",
            "--zenoh-config",
            OBSERVER,
            "--timeout-s",
            "3",
        ],
    );
    assert!(
        !out.status.success(),
        "an observer's e-stop: {}",
        text(&out)
    );
    assert_eq!(
        phase_of_s1(&fleet),
        before,
        "an observer's e-stop changed s1"
    );

    // A client without TLS (the plain fleet's config) gets no session: the router listens on
    // TLS only.
    let out = ctl(
        &fleet,
        &[
            "health",
            "--role",
            "stinger",
            "--id",
            "s1",
            "--zenoh-config",
            PLAIN,
            "--timeout-s",
            "3",
        ],
    );
    assert_eq!(out.status.code(), Some(1), "a plain client: {}", text(&out));

    // The REST plugin is off: it would answer anyone with the router's rights.
    let url = format!(
        "http://127.0.0.1:{}/fleet/stinger/s1/status?format=json",
        fleet.rest_port
    );
    let rest = std::process::Command::new("curl")
        .args(["-sf", "--max-time", "5", &url])
        .output()
        .expect("curl runs");
    assert!(
        !rest.status.success() && !String::from_utf8_lossy(&rest.stdout).contains("robot_id"),
        "REST answered in secure mode: {}",
        text(&rest)
    );

    // The campaign, as the mission subject, gives the same sites as on the host.
    let t = std::time::Instant::now();
    let (report, out) = fleet.campaign(&[]).expect("the campaign runs");
    let took = t.elapsed().as_secs_f64();
    assert!(
        out.status.success(),
        "the secure campaign's exit code says it failed: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!(
        "secure compose campaign: {:?} in {took:.1} s",
        report.counts()
    );
    drop(fleet);
    let host = host_campaign(stinger_tests::programs_under_test!());
    assert_eq!(
        outcomes(&report),
        outcomes(&host),
        "the secure containers and the host disagree on the sites"
    );
}
