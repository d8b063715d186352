//! Property tests over the generated section families: a feasible plan keeps its own
//! constraints when re-checked independently; a refusal gives a specific reason.

mod common;

use proptest::prelude::*;
use stinger_plan::sections::{generate, Family};
use stinger_plan::{plan, PlanOutcome, PlanRequest, Section};
use stinger_proto::RobotSpec;

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn plans_keep_their_constraints_and_refusals_say_why(
        family in prop::sample::select(Family::ALL.to_vec()),
        seed in 0u64..10_000,
        mu in 0.3f64..0.9,
        real_gravity in any::<bool>(),
    ) {
        let section = Section::new(&generate(family, seed)).unwrap();
        let mut req = PlanRequest::new(RobotSpec::default(), section);
        req.mu = mu;
        if !real_gravity {
            req.gravity_mps2 = stinger_proto::Vec2::zeros();
        }
        match plan(&req).unwrap() {
            PlanOutcome::Feasible(f) => {
                prop_assert!(family != Family::TooWide, "a too-wide section was braced");
                for p in std::iter::once(&f.plan).chain(f.alternatives.iter()) {
                    let v = common::violations(&req, p);
                    prop_assert!(v.is_empty(), "{family:?} {seed}: {v:?}");
                }
            }
            PlanOutcome::Infeasible(i) => {
                prop_assert!(i.message.chars().any(|c| c.is_ascii_digit()), "{}", i.message);
                prop_assert_eq!(i.message.clone(), i.reason.to_string());
            }
        }
    }
}

#[test]
fn most_ordinary_sections_are_braced() {
    // Not every draw must brace, but a planner that refuses ordinary drifts is useless.
    let mut braced = 0;
    for seed in 0..10 {
        let section = Section::new(&generate(Family::Sloped, seed)).unwrap();
        let req = PlanRequest::new(RobotSpec::default(), section);
        if matches!(plan(&req).unwrap(), PlanOutcome::Feasible(_)) {
            braced += 1;
        }
    }
    assert!(braced >= 5, "only {braced} of 10 sloped sections braced");
}
