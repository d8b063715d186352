//! The search's compliant screen (statics (5) at the planned contacts, ahead of the full check)
//! changes no outcome: with and without it every section the planner's tests use plans the
//! same brace (pose, angles, margins, alternatives, candidates counted) or gives the same
//! refusal with the same nearest change, with the default arm, the given region, and
//! the property test's friction and gravity.

mod common;

use common::{given_region, koutzi};
use stinger_plan::nearest::nearest;
use stinger_plan::sections::{generate, Family};
use stinger_plan::{plan_with, PlanOutcome, PlanRequest, SearchGrid, Section};
use stinger_proto::{RobotSpec, Vec2};

/// The sections of the bench and the brute-force parity: Koutzi's six, 12 seeds a family.
fn sections() -> Vec<(String, Section)> {
    let mut out = koutzi();
    for family in Family::ALL {
        for seed in 0..12 {
            let s = Section::new(&generate(family, seed)).expect("a valid section");
            out.push((format!("{family:?}-{seed}"), s));
        }
    }
    out
}

/// `stinger_plan::plan` with the compliant screen on or off (the refusal's nearest change too).
fn plan_screened(req: &PlanRequest, screen: bool) -> PlanOutcome {
    let grid = SearchGrid {
        compliant_screen: screen,
        ..SearchGrid::default()
    };
    let near = SearchGrid {
        compliant_screen: screen,
        ..SearchGrid::for_nearest()
    };
    match plan_with(req, &grid).expect("a valid request") {
        PlanOutcome::Infeasible(mut i) => {
            i.nearest = nearest(req, &i.reason, &near);
            PlanOutcome::Infeasible(i)
        }
        feasible => feasible,
    }
}

/// Plans every request both ways; gives the sections whose outcomes differ, and how many of
/// the outcomes were plans (a parity over refusals only would prove little).
fn differences(reqs: &[(String, PlanRequest)]) -> (Vec<String>, usize) {
    let mut differ = Vec::new();
    let mut plans = 0;
    for (name, req) in reqs {
        let on = plan_screened(req, true);
        let off = plan_screened(req, false);
        if matches!(off, PlanOutcome::Feasible(_)) {
            plans += 1;
        }
        if on != off {
            differ.push(name.clone());
        }
    }
    (differ, plans)
}

fn check(label: &str, reqs: Vec<(String, PlanRequest)>) {
    let n = reqs.len();
    let (differ, plans) = differences(&reqs);
    println!(
        "{label}: {n} sections, {plans} plans, {} differ",
        differ.len()
    );
    assert!(differ.is_empty(), "{label}: the screen changed {differ:?}");
    assert!(plans * 2 >= n, "{label}: only {plans} of {n} planned");
}

#[test]
fn the_screen_changes_no_plan_with_the_default_arm() {
    let reqs = sections()
        .into_iter()
        .map(|(name, s)| (name, PlanRequest::new(RobotSpec::default(), s)))
        .collect();
    check("default arm", reqs);
}

#[test]
fn the_screen_changes_no_plan_in_the_given_region() {
    let reqs = sections()
        .into_iter()
        .map(|(name, s)| {
            let mut req = PlanRequest::new(RobotSpec::default(), s);
            let region = given_region(&req.section);
            req.set_region(region);
            (name, req)
        })
        .collect();
    check("given region", reqs);
}

#[test]
fn the_screen_changes_no_plan_at_the_property_tests_friction_and_gravity() {
    // `families.rs` draws mu in [0.3, 0.9) and gravity on or off: its ends, 3 seeds a family.
    let mut reqs = Vec::new();
    for family in Family::ALL {
        for seed in 20..23 {
            let s = Section::new(&generate(family, seed)).expect("a valid section");
            for (mu, gravity) in [(0.3, true), (0.9, true), (0.6, false)] {
                let mut req = PlanRequest::new(RobotSpec::default(), s.clone());
                req.mu = mu;
                if !gravity {
                    req.gravity_mps2 = Vec2::zeros();
                }
                reqs.push((format!("{family:?}-{seed} mu {mu} gravity {gravity}"), req));
            }
        }
    }
    let n = reqs.len();
    let (differ, plans) = differences(&reqs);
    println!("friction and gravity: {n} requests, {plans} plans");
    assert!(differ.is_empty(), "the screen changed {differ:?}");
    assert!(plans > 0, "no request planned");
}
