//! The planner against the brute-force oracle (`common::brute`, 2.5 cm and 2 deg steps) on the
//! Koutzi sections and on generated families, with the default deployer arm and with a given
//! region (+-0.6 m, 0.6-1.7 m above the floor, +-20 deg): of the sections the oracle braces, at
//! least 90 % planned feasible, and no plan that the independent re-check refuses.
//!
//! The full count is slow in a debug build: `cargo test --release -p stinger-plan --test reach
//! -- --ignored --nocapture` prints it (with `STINGER_EXTRA_SECTIONS=file.json`, sections in the
//! Koutzi format, also those); the default run checks a sample.

mod common;

use common::koutzi;
use stinger_plan::sections::{generate, Family};
use stinger_plan::{plan, DeployerArm, Margins, PlanOutcome, PlanRequest, Section};
use stinger_proto::RobotSpec;

#[derive(Default, Debug)]
struct Tally {
    sections: usize,
    oracle: usize,
    both: usize,
    planner_only: usize,
    missed: Vec<String>,
}

impl Tally {
    fn percent(&self) -> f64 {
        if self.oracle == 0 {
            100.0
        } else {
            100.0 * self.both as f64 / self.oracle as f64
        }
    }
}

/// Plans `req`, checks a plan independently, and tallies it against the oracle.
fn tally(t: &mut Tally, name: &str, req: &PlanRequest) {
    let out = plan(req).expect("a valid request");
    let planned = match &out {
        PlanOutcome::Feasible(f) => {
            let v = common::violations(req, &f.plan);
            assert!(v.is_empty(), "{name}: a false feasible: {v:?}");
            true
        }
        PlanOutcome::Infeasible(_) => false,
    };
    let oracle = common::brute::brute_force(req).is_some();
    t.sections += 1;
    t.oracle += oracle as usize;
    t.both += (oracle && planned) as usize;
    t.planner_only += (planned && !oracle) as usize;
    if oracle && !planned {
        let why = match &out {
            PlanOutcome::Infeasible(i) => i.message.clone(),
            _ => String::new(),
        };
        t.missed.push(format!("{name} ({why})"));
    }
}

fn requests(section: Section) -> [(&'static str, PlanRequest); 2] {
    let arm = PlanRequest::new(RobotSpec::default(), section.clone());
    let mut given = PlanRequest::new(RobotSpec::default(), section);
    let region = common::given_region(&given.section);
    given.set_region(region);
    [("default arm", arm), ("given region", given)]
}

fn report(label: &str, t: &Tally) {
    eprintln!(
        "{label}: {} sections, oracle braces {}, planner braces {} of them ({:.0} %), {} the oracle misses; missed: {:?}",
        t.sections, t.oracle, t.both, t.percent(), t.planner_only, t.missed
    );
}

#[test]
#[ignore = "slow in a debug build; run with --release -- --ignored"]
fn the_planner_finds_what_the_brute_force_finds() {
    let mut tallies: Vec<(String, Tally)> = Vec::new();
    let mut add = |set: &str, name: &str, section: Section| {
        for (region, req) in requests(section) {
            let key = format!("{set}, {region}");
            let i = match tallies.iter().position(|(k, _)| *k == key) {
                Some(i) => i,
                None => {
                    tallies.push((key, Tally::default()));
                    tallies.len() - 1
                }
            };
            tally(&mut tallies[i].1, name, &req);
        }
    };
    for (name, section) in koutzi() {
        add("Koutzi", &name, section);
    }
    // More sections in the same format, e.g. cut from the Koutzi mesh at other stations.
    if let Ok(path) = std::env::var("STINGER_EXTRA_SECTIONS") {
        let text = std::fs::read_to_string(&path).expect("STINGER_EXTRA_SECTIONS readable");
        let json: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
        for s in json["sections"].as_array().expect("a sections array") {
            let pts: Vec<[f64; 2]> = serde_json::from_value(s["points_m"].clone()).expect("points");
            let name = s["name"].as_str().unwrap_or("?").to_string();
            if let Ok(section) = Section::from_pairs(&pts) {
                add("extra", &name, section);
            }
        }
    }
    for family in Family::ALL {
        for seed in 0..12 {
            let s = Section::new(&generate(family, seed)).expect("a valid section");
            add("generated", &format!("{family:?}-{seed}"), s);
        }
    }
    for (label, t) in &tallies {
        report(label, t);
    }
    for (label, t) in &tallies {
        assert!(t.percent() >= 90.0, "{label}: {:.0} %", t.percent());
    }
}

/// A sample for the default (debug) run: 4 seeds of three ordinary families, default arm; of
/// those the oracle braces, at least 90 % planned (the full count: the ignored test above).
#[test]
fn where_the_brute_force_braces_the_planner_does() {
    let mut t = Tally::default();
    for family in [Family::Sloped, Family::Asymmetric, Family::Rough] {
        for seed in 100..104 {
            let section = Section::new(&generate(family, seed)).expect("a valid section");
            let req = PlanRequest::new(RobotSpec::default(), section);
            tally(&mut t, &format!("{family:?}-{seed}"), &req);
        }
    }
    report("sample", &t);
    assert!(
        t.oracle >= 6,
        "the sample must have brace-able sections: {t:?}"
    );
    assert!(t.percent() >= 90.0, "{t:?}");
}

/// No plan sits at the arm's limits. In these sections a plan with no arm margins lands at the
/// arm's reach (a 2.1-2.15 m roof and a short arm) or at the end of the wrist's yaw range (a
/// sloped section and a narrow wrist); with the default margins (`Margins::arm_reach_m`,
/// `Margins::wrist_yaw_rad`) every plan keeps them inside each limit, or the site is refused.
/// A wrist margin a request gives.
const WRIST_MARGIN_RAD: f64 = 0.035;

#[test]
fn plans_keep_a_margin_inside_the_arms_reach_and_wrist_yaw() {
    let rect = |h: f64| {
        Section::from_pairs(&[[-0.8, 0.0], [0.8, 0.0], [0.8, h], [-0.8, h]]).expect("a rectangle")
    };
    let reach = |r: f64| DeployerArm {
        reach_m: r,
        ..DeployerArm::default()
    };
    let wrist = |deg: f64| DeployerArm {
        wrist_yaw_rad: [-deg.to_radians(), deg.to_radians()],
        ..DeployerArm::default()
    };
    let sloped = Section::new(&generate(Family::Sloped, 0)).expect("a valid section");
    let cases = [
        ("2.10 m roof, reach 0.84 m", rect(2.1), reach(0.84)),
        ("2.15 m roof, reach 0.86 m", rect(2.15), reach(0.86)),
        ("Sloped-0, wrist +-6 deg", sloped.clone(), wrist(6.0)),
        // (At +-10 deg the margin-free plan no longer reaches the wrist's end: the compliant
        // brace's check, statics (5), refuses the yaws there.)
        ("Sloped-0, wrist +-4 deg", sloped, wrist(4.0)),
    ];
    for (name, section, arm) in cases {
        let with = |margins: bool| {
            let mut req = PlanRequest::new(RobotSpec::default(), section.clone());
            if margins {
                // A margin a request gives (2 deg, as the default) is kept.
                req.margins.wrist_yaw_rad = WRIST_MARGIN_RAD;
            } else {
                req.margins.arm_reach_m = 0.0;
                req.margins.wrist_yaw_rad = 0.0;
            }
            req.set_arm(arm);
            let out = plan(&req).expect("a valid request");
            (req, out)
        };
        let m = Margins {
            wrist_yaw_rad: WRIST_MARGIN_RAD,
            ..Margins::default()
        };
        let inside = |req: &PlanRequest, p: &stinger_plan::Plan| {
            let r = arm.reach_to_m(&req.section, p.pose.position());
            let y = p.pose.yaw_rad;
            (
                r,
                y,
                r > arm.reach_m - m.arm_reach_m || y.abs() > arm.wrist_yaw_rad[1] - m.wrist_yaw_rad,
            )
        };
        // Without margins the limit binds: the plan sits in the band the margins keep free.
        let (req, out) = with(false);
        let PlanOutcome::Feasible(f) = out else {
            panic!("{name}: braces without margins");
        };
        let (r, y, in_band) = inside(&req, &f.plan);
        assert!(
            in_band,
            "{name}: without margins at reach {r:.4} m, yaw {:.2} deg",
            y.to_degrees()
        );
        // With them, the plan keeps each margin (or the site is refused).
        let (req, out) = with(true);
        if let PlanOutcome::Feasible(f) = out {
            let (r, y, in_band) = inside(&req, &f.plan);
            assert!(
                !in_band,
                "{name}: at reach {r:.4} m of {} m, yaw {:.2} deg",
                arm.reach_m,
                y.to_degrees()
            );
            let v = common::violations(&req, &f.plan);
            assert!(v.is_empty(), "{name}: {v:?}");
        }
    }
}
