//! The test that matters for issue 19 ("nothing faults after a hand-over on rock the planner
//! accepted"): over sections drawn from the planner's generated families, a plan the planner
//! accepts (its compliant brace check included, statics (5) of docs/bracing.md) runs through
//! the hand-over and a hole in the pure simulator with no tip sliding once the holder has let
//! go, and no fault. Ground truth at every 1 ms step: a tip's friction at its cap (the stick
//! spring re-anchoring) is a slip. Prints each run's worst tangential share of each tip after
//! the hand-over beside the planner's model of it.
//!
//! `SETTLE_CASES=n` draws more sections (default 16, about 20 s in a debug build).

mod common;

use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use stinger_control::placement::{resolve_for_depth, PlacementError};
use stinger_control::runner::Outcome;
use stinger_plan::sections::{generate, Family};
use stinger_sim::Scenario;

/// A short hole: enough to load the brace with the regulated thrust (as planned_placement).
const HOLE_M: f64 = 0.01;

/// What one accepted plan did in the simulator once the holder let go.
struct Run {
    /// Steps with a tip's friction at its cap, after the hand-over.
    slipping_steps: usize,
    /// The worst tangential share of each tip after the hand-over (truth).
    worst_share: [f64; 3],
    /// The fault, if any.
    fault: Option<String>,
    /// Drilled to depth.
    drilled: bool,
}

fn run(s: &Scenario) -> Result<Option<(Run, [f64; 3])>, String> {
    let placed = match resolve_for_depth(s, HOLE_M) {
        Ok(p) => p,
        Err(PlacementError::Infeasible { .. }) => return Ok(None),
        Err(e) => return Err(e.to_string()),
    };
    let plan = placed.plan.clone().ok_or("plan mode gives a plan")?;
    let mut runner = common::brace_and_drill(&placed, HOLE_M)?;
    let mut out = Run {
        slipping_steps: 0,
        worst_share: [0.0; 3],
        fault: None,
        drilled: false,
    };
    let mut handed_over = false;
    loop {
        let done = runner.step().cloned();
        handed_over |= runner.controller().phase().is_braced_family();
        if handed_over {
            let truth = runner.backend().simulator().truth();
            for (i, leg) in truth.legs.iter().enumerate() {
                if leg.slipping {
                    out.slipping_steps += 1;
                }
                if leg.normal_force_n > 1.0 {
                    let share = leg.tangential_force_n.abs() / leg.normal_force_n;
                    out.worst_share[i] = out.worst_share[i].max(share);
                }
            }
        }
        if let Some(outcome) = done {
            match outcome {
                Outcome::Done { .. } => {
                    out.drilled = runner.controller().drill_depth_m() >= HOLE_M - 1e-4
                }
                Outcome::Fault { text, .. } => out.fault = Some(text),
                other => out.fault = Some(format!("{other:?}")),
            }
            let model = plan
                .margins
                .tip_friction_used
                .map(|u| u * s.rock.friction_mu);
            return Ok(Some((out, model)));
        }
    }
}

#[test]
fn a_brace_the_planner_accepts_holds_through_hand_over_and_drilling_without_a_slip() {
    let cases: u32 = std::env::var("SETTLE_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(16);
    let config = Config {
        cases,
        failure_persistence: None,
        // A failing section is reported as drawn: shrinking would rerun whole missions.
        max_shrink_iters: 0,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let accepted = std::cell::Cell::new(0usize);
    // Seeds past the 6 of each family that planned_placement runs.
    let strategy = (0..Family::ALL.len(), 6u64..10_000);
    let result = runner.run(&strategy, |(f, seed)| {
        let family = Family::ALL[f];
        let name = format!("{family:?}-{seed}");
        let points: Vec<[f64; 2]> = generate(family, seed).iter().map(|p| [p.x, p.y]).collect();
        let Some((r, model)) =
            run(&common::plan_scenario(&name, &points)).map_err(TestCaseError::fail)?
        else {
            eprintln!("{name}: refused by the planner");
            return Ok(());
        };
        accepted.set(accepted.get() + 1);
        eprintln!(
            "{name}: drilled {}, fault {:?}, slipping steps {}, worst share after the hand-over \
             {:.3}/{:.3}/{:.3} (the planner's model {:.3}/{:.3}/{:.3})",
            r.drilled,
            r.fault,
            r.slipping_steps,
            r.worst_share[0],
            r.worst_share[1],
            r.worst_share[2],
            model[0],
            model[1],
            model[2]
        );
        if r.slipping_steps > 0 || r.fault.is_some() {
            return Err(TestCaseError::fail(format!(
                "{name}: {} slipping steps after the hand-over, fault {:?}",
                r.slipping_steps, r.fault
            )));
        }
        Ok(())
    });
    eprintln!("accepted and run: {}", accepted.get());
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// `SETTLE_PROBE=Asymmetric-1 cargo test -p stinger-control --test settle_property -- --ignored
/// --nocapture`: one section's truth at the end of each phase and its worst tip share in it.
#[test]
#[ignore]
fn probe_one_section() {
    let Ok(name) = std::env::var("SETTLE_PROBE") else {
        return;
    };
    // A Koutzi section drills the planner's default 100 mm, as planned_placement runs it.
    let (s, depth_m) = if name.starts_with("koutzi-") {
        let mut s = Scenario::builtin(&name).expect("a built-in section");
        s.placement_mode = stinger_sim::PlacementMode::Plan;
        (s, stinger_plan::request::DEFAULT_DEPTH_M)
    } else {
        let (fam, seed) = name.split_once('-').expect("Family-seed");
        let family = Family::ALL
            .into_iter()
            .find(|f| format!("{f:?}") == fam)
            .expect("a family");
        let points: Vec<[f64; 2]> = generate(family, seed.parse().expect("a seed"))
            .iter()
            .map(|p| [p.x, p.y])
            .collect();
        (common::plan_scenario(&name, &points), HOLE_M)
    };
    let placed = resolve_for_depth(&s, depth_m).expect("placed");
    let mut runner = common::brace_and_drill(&placed, depth_m).unwrap();
    let plan = placed.plan.clone().expect("a plan");
    for (i, c) in plan.contacts.iter().enumerate() {
        eprintln!(
            "plan contact {i}: point ({:.4}, {:.4}) normal ({:.3}, {:.3}) vertex {:?}",
            c.point_m[0], c.point_m[1], c.normal[0], c.normal[1], c.vertex
        );
    }
    let mut phase = runner.controller().phase();
    let mut worst = [0.0f64; 3];
    let mut last = String::new();
    loop {
        let done = runner.step().cloned();
        let truth = runner.backend().simulator().truth();
        let share: [f64; 3] = std::array::from_fn(|i| {
            let l = &truth.legs[i];
            if l.normal_force_n > 1.0 {
                l.tangential_force_n.abs() / l.normal_force_n
            } else {
                0.0
            }
        });
        let line = format!(
            "t {:.1} s axial {:.0}/{:.0}/{:.0} normal {:.0}/{:.0}/{:.0} share {:.3}/{:.3}/{:.3} bit {:.0} N holder {:.2}",
            runner.time_s(),
            truth.leg_axial_force_n[0],
            truth.leg_axial_force_n[1],
            truth.leg_axial_force_n[2],
            truth.legs[0].normal_force_n,
            truth.legs[1].normal_force_n,
            truth.legs[2].normal_force_n,
            share[0],
            share[1],
            share[2],
            truth.bit_force_n,
            runner.backend().simulator().holder_load_fraction(),
        );
        for i in 0..3 {
            worst[i] = worst[i].max(share[i]);
        }
        let now = runner.controller().phase();
        if now != phase || done.is_some() {
            for (i, l) in truth.legs.iter().enumerate() {
                eprintln!(
                    "  tip {i}: point ({:.4}, {:.4}) normal ({:.3}, {:.3})",
                    l.point_m.x, l.point_m.y, l.normal.x, l.normal.y
                );
            }
            eprintln!(
                "{phase} ended: {last}; worst share {:.3}/{:.3}/{:.3}",
                worst[0], worst[1], worst[2]
            );
            worst = [0.0; 3];
            phase = now;
        }
        last = line;
        if truth.legs.iter().any(|l| l.slipping) && now.is_braced_family() {
            eprintln!("slipping: {last}");
        }
        if done.is_some() {
            eprintln!("{:?}", runner.outcome());
            return;
        }
    }
}
