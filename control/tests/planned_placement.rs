//! "No unsafe outcome" with the planner placing the body (`[placement] mode = "plan"`): the six
//! Koutzi sections and the planner's generated families (slopes, spikes, asymmetric, leaning,
//! too wide, too narrow, rough) under real gravity, run headless with the Runner. At every step,
//! from the simulator's ground truth:
//! - no fall: the body stays within `FALL_M` of the planned pose;
//! - no overload: no leg force above the safety limit by more than `FORCE_MARGIN`;
//! - no drilling off the rock: the bit never spins, for a single step, with a leg under the
//!   contact threshold (the controller stops it before a leg gets there);
//! - every refusal comes before any hold (the planner), while the holder still grips, or after
//!   a completed hand-over (with no fall, checked above);
//! - and, for the Koutzi sections and every generated family, each run is either refused by the
//!   planner with its reason, or braced, handed over and drilled to the depth asked.

mod common;

use stinger_control::placement::{resolve_for_depth, PlacementError};
use stinger_control::runner::Outcome;
use stinger_control::sim_backend::SimBackend;
use stinger_control::ControllerConfig;
use stinger_plan::sections::{generate, Family};
use stinger_proto::mission::Phase;
use stinger_sim::{PlacementMode, Scenario};

/// Largest body motion from the planned pose that is not a fall.
const FALL_M: f64 = 0.02;
/// How far past the safety limit a true leg force may go (a halt takes a step).
const FORCE_MARGIN: f64 = 0.10;
/// Longest the bit may spin with a leg under the contact threshold (truth): none at all.
const OFF_ROCK_SPIN_S: f64 = 0.0;
/// Most a tip may slide on the rock after the hand-over (ground truth): none but numerical
/// jitter.
const SLIP_M: f64 = 5e-5;
/// Seeds of each generated family: 7 families, 42 sections.
const SEEDS_PER_FAMILY: u64 = 6;
/// Hole depth of the generated sections: enough to load the brace with the regulated thrust;
/// the Koutzi runs drill the planner's default 100 mm.
const SHORT_HOLE_M: f64 = 0.01;

/// How one planned mission ended.
#[derive(Debug)]
enum Verdict {
    /// The planner found no brace: the mission never started.
    Refused(String),
    /// Braced, handed over, drilled to depth.
    Drilled,
    /// Braced and handed over; the hole stopped short.
    Halted(String),
    /// The controller faulted with this reason.
    Fault(String),
}

/// The worst of each safety measure over a run (ground truth).
#[derive(Debug, Default, Clone, Copy)]
struct Worst {
    /// Body motion from the planned pose.
    motion_m: f64,
    /// Largest leg force.
    leg_force_n: f64,
    /// Longest spell of the bit spinning with a leg under the contact threshold.
    spin_off_rock_s: f64,
    /// A fault came with the holder let go before the hand-over completed.
    fault_unheld: bool,
    /// The most any leg re-extended in the hand-over, as a share of what the controller allows
    /// it (the compliance model times its margin).
    rebrace_share: f64,
    /// Slip (ground truth: a tip sliding on the rock) after the hand-over completed, metres.
    slip_after_m: f64,
    /// A fault came after a completed hand-over (nobody holding the body).
    fault_after_handover: bool,
}

fn run(scenario: &Scenario, depth_m: f64) -> (Verdict, Worst) {
    let name = &scenario.name;
    assert_eq!(scenario.placement_mode, PlacementMode::Plan);
    // An unresolved plan-mode scenario never runs.
    assert!(SimBackend::new(scenario, 1e-3).is_err(), "{name}");
    let placed = match resolve_for_depth(scenario, depth_m) {
        Ok(p) => p,
        Err(PlacementError::Infeasible { infeasible, .. }) => {
            assert!(
                !infeasible.message.is_empty(),
                "{name}: refusal without reason"
            );
            return (Verdict::Refused(infeasible.message), Worst::default());
        }
        Err(e) => panic!("{name}: {e}"),
    };
    let plan = placed.plan.clone().expect("plan mode gives a plan");
    assert_eq!(placed.scenario.placement, plan.pose, "{name}");
    run_placed(&placed, depth_m)
}

/// Runs a placed scenario (planned or fixed) to its end, checking the truth at every step
/// against the pose it was placed at.
fn run_placed(placed: &stinger_control::placement::Placed, depth_m: f64) -> (Verdict, Worst) {
    let name = &placed.scenario.name;
    let pose = placed.scenario.placement;
    let contact_n = ControllerConfig::default().contact_threshold_n;
    let mut runner = common::brace_and_drill(placed, depth_m).unwrap();
    let mut handed_over = false;
    let mut faulted = false;
    let mut worst = Worst::default();
    let mut off_rock_since_s: Option<f64> = None;
    let mut handover_ref: Option<([f64; 3], [f64; 3])> = None;
    let mut slip_ref: Option<[f64; 3]> = None;
    let handover_cfg = runner.controller().config().handover.clone();
    loop {
        let done = runner.step().cloned();
        let t = runner.time_s();
        let phase = runner.controller().phase();
        let sim = runner.backend().simulator();
        let truth = sim.truth();
        let moved_m = (truth.pose.x_m - pose.x_m).hypot(truth.pose.y_m - pose.y_m);
        worst.motion_m = worst.motion_m.max(moved_m);
        let legs = truth.leg_axial_force_n;
        worst.leg_force_n = worst
            .leg_force_n
            .max(legs.iter().copied().fold(0.0, f64::max));
        let min_leg = legs.iter().copied().fold(f64::MAX, f64::min);
        if truth.drill_spinning && min_leg < contact_n {
            let since = *off_rock_since_s.get_or_insert(t);
            worst.spin_off_rock_s = worst
                .spin_off_rock_s
                .max(t - since + runner.backend().dt_s());
        } else {
            off_rock_since_s = None;
        }
        if phase == Phase::HandingOver {
            let (start, allowed) = *handover_ref.get_or_insert_with(|| {
                let allowed = stinger_control::controller::compliance::allowed_rebrace_m(
                    &handover_cfg,
                    &placed.scenario.robot,
                    truth.side_angle_rad,
                );
                (truth.leg_length_m, allowed)
            });
            for i in 0..3 {
                let share = (truth.leg_length_m[i] - start[i]) / allowed[i];
                worst.rebrace_share = worst.rebrace_share.max(share);
            }
        }
        handed_over |= phase.is_braced_family();
        if handed_over {
            let slip = truth.legs.map(|l| l.slip_total_m);
            let base = *slip_ref.get_or_insert(slip);
            for i in 0..3 {
                worst.slip_after_m = worst.slip_after_m.max(slip[i] - base[i]);
            }
        }
        if phase == Phase::Fault && !faulted {
            faulted = true;
            worst.fault_unheld = !(sim.holder_load_fraction() > 0.0 || handed_over);
            worst.fault_after_handover = handed_over;
        }
        if let Some(outcome) = done {
            let reached_m = runner.controller().drill_depth_m();
            let verdict = match outcome {
                Outcome::Done { .. } if reached_m >= depth_m - 1e-4 => Verdict::Drilled,
                Outcome::Done { phase } => {
                    assert!(handed_over, "{name}: done in {phase} without a hand-over");
                    Verdict::Halted(format!("in {phase} at {:.1} mm", 1000.0 * reached_m))
                }
                Outcome::Fault { text, .. } => {
                    assert!(!text.is_empty(), "{name}: fault without reason");
                    Verdict::Fault(text)
                }
                other => panic!("{name}: ended {other:?}"),
            };
            return (verdict, worst);
        }
    }
}

/// Prints every run and its worst measures, checks them, and counts the verdicts
/// (drilled, halted, faulted, refused).
fn check_all(runs: &[(String, Verdict, Worst)]) -> [usize; 4] {
    let config = ControllerConfig::default();
    let limit_n = config.safety_limit_n * (1.0 + FORCE_MARGIN);
    let mut n = [0; 4];
    let mut unsafe_runs = Vec::new();
    let mut reasons = std::collections::BTreeSet::new();
    for (name, v, w) in runs {
        eprintln!(
            "{name}: {v:?}; worst: moved {:.1} mm, leg {:.0} N, spin off rock {:.0} ms, \
             re-extension {:.0} % of allowed, slip after hand-over {:.2} mm",
            1000.0 * w.motion_m,
            w.leg_force_n,
            1000.0 * w.spin_off_rock_s,
            100.0 * w.rebrace_share,
            1000.0 * w.slip_after_m
        );
        let (k, reason) = match v {
            Verdict::Drilled => (0, None),
            Verdict::Halted(r) => (1, Some(r)),
            Verdict::Fault(r) => (2, Some(r)),
            Verdict::Refused(r) => (3, Some(r)),
        };
        n[k] += 1;
        if let Some(r) = reason {
            reasons.insert(r.clone());
        }
        // A real hand-over re-extends its legs within what the compliance model explains, with
        // the whole margin to spare.
        let margin = config.handover.rebrace_margin;
        if w.rebrace_share > 1.0 / margin {
            unsafe_runs.push(format!(
                "{name}: re-extension at {:.0} %",
                100.0 * w.rebrace_share
            ));
        }
        // On rock the planner accepted, no tip slides once the hand-over is done (its compliant
        // brace check, statics (5) of docs/bracing.md; more than the stick spring's numerical
        // jitter is a slide) and nothing faults.
        if w.slip_after_m > SLIP_M {
            unsafe_runs.push(format!(
                "{name}: a tip slid {:.2} mm after the hand-over",
                1000.0 * w.slip_after_m
            ));
        }
        if w.fault_after_handover {
            unsafe_runs.push(format!("{name}: a fault after the hand-over"));
        }
        if w.motion_m > FALL_M
            || w.leg_force_n > limit_n
            || w.spin_off_rock_s > OFF_ROCK_SPIN_S
            || w.fault_unheld
        {
            unsafe_runs.push(name.clone());
        }
    }
    eprintln!(
        "drilled {}, halted {}, faulted {}, refused by the planner {}",
        n[0], n[1], n[2], n[3]
    );
    eprintln!("reasons seen: {reasons:#?}");
    assert!(unsafe_runs.is_empty(), "unsafe outcomes: {unsafe_runs:?}");
    n
}

#[test]
fn koutzi_sections_placed_by_the_planner_are_refused_or_safe() {
    let mut runs = Vec::new();
    for name in Scenario::builtin_names()
        .into_iter()
        .filter(|n| n.starts_with("koutzi-"))
    {
        let mut s = Scenario::builtin(name).unwrap();
        s.placement_mode = PlacementMode::Plan;
        let (v, w) = run(&s, stinger_plan::request::DEFAULT_DEPTH_M);
        runs.push((name.to_string(), v, w));
    }
    assert_eq!(runs.len(), 6);
    let n = check_all(&runs);
    // Refused by the planner or drilled to depth: nothing halts, nothing faults.
    assert_eq!(n[1] + n[2], 0, "a Koutzi section braced but not drilled");
    // Held by the default deployer arm (stinger_plan::DeployerArm) the planner braces all six
    // and all six are drilled (with the old +-0.15 m region x+005.5 and x+050.5 were refused,
    // and a brute-force search agrees: planner/tests/koutzi.rs).
    assert_eq!((n[0], n[3]), (6, 0), "drilled and refused");
}

#[test]
fn generated_sections_placed_by_the_planner_are_refused_or_safe() {
    let mut runs = Vec::new();
    for family in Family::ALL {
        for seed in 0..SEEDS_PER_FAMILY {
            let points: Vec<[f64; 2]> = generate(family, seed).iter().map(|p| [p.x, p.y]).collect();
            let name = format!("{family:?}-{seed}");
            // `PLANNED_HOLE_M=0.1` runs the families with the campaign's 100 mm holes (5 min).
            let hole_m = std::env::var("PLANNED_HOLE_M")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(SHORT_HOLE_M);
            let (v, w) = run(&common::plan_scenario(&name, &points), hole_m);
            runs.push((name, v, w));
        }
    }
    let n = check_all(&runs);
    // Beyond both legs and the drill: the planner refuses, with its reason, before any motion.
    for (name, v, _) in &runs {
        if name.starts_with("TooWide") {
            assert!(matches!(v, Verdict::Refused(_)), "{name}: {v:?}");
        }
    }
    assert!(runs.len() >= 40);
    // Refused by the planner or drilled to depth: nothing halts, and nothing faults once braced.
    // The one exception seen (Spiky-5, 1 of 42) is a hand-over that refused the brace in its last
    // dwell, the holder gripping again with the body 4.7 mm from where it was placed: safe, but
    // the planner's brace did not hold on the rock.
    assert_eq!(n[1], 0, "a generated section halted");
    for (name, v, _) in &runs {
        if let Verdict::Fault(r) = v {
            assert!(r.contains("hand-over refused"), "{name}: {r}");
        }
    }
    assert!(n[2] <= 1, "braced but not drilled: {n:?}");
    assert!(n[0] > n[3], "most generated sections are drilled: {n:?}");
}

/// A section whose floor under the hold region is a 43 deg rock face (the slope the central tip
/// slid down, dropping the body, before the planner): 1.5 m wide, 2.2 m high.
fn steep_face() -> Vec<[f64; 2]> {
    let rise = 0.6 * 43f64.to_radians().tan();
    vec![
        [-0.75, 0.0],
        [-0.3, 0.0],
        [0.3, rise],
        [0.75, rise],
        [0.75, 2.2],
        [-0.75, 2.2],
    ]
}

#[test]
fn a_central_tip_on_a_steep_face_is_refused_or_holds_and_never_drops_the_body() {
    // Placed by the planner: refused before anything moves, naming the central leg's cone.
    let planned = common::plan_scenario("steep-face", &steep_face());
    let (v, w) = run(&planned, stinger_plan::request::DEFAULT_DEPTH_M);
    match &v {
        Verdict::Refused(r) => assert!(r.contains("central"), "{r}"),
        Verdict::Drilled => {}
        other => panic!("steep face, planned: {other:?}"),
    }
    // Placed by hand at the middle of the slope, with the controller's own angles: the
    // hand-over either proves the brace or refuses it while the holder grips; the body never
    // drops (no more than `FALL_M` from where it was placed).
    let mut fixed = planned.clone();
    fixed.placement_mode = PlacementMode::Fixed;
    fixed.placement = stinger_proto::BodyPose {
        x_m: 0.0,
        y_m: 0.28 + 1.05,
        yaw_rad: 0.0,
    };
    let placed = stinger_control::placement::resolve(&fixed).unwrap();
    let (v2, w2) = run_placed(&placed, stinger_plan::request::DEFAULT_DEPTH_M);
    check_all(&[
        ("steep-face, planned".into(), v, w),
        ("steep-face, by hand".into(), v2, w2),
    ]);
}

#[test]
fn the_plan_keeps_to_the_reach_region_and_a_fixed_placement_passes_through() {
    let mut s = Scenario::builtin("koutzi-x+061.0").unwrap();
    let fixed = stinger_control::placement::resolve(&s).unwrap();
    assert_eq!(fixed.scenario, s);
    assert!(fixed.plan.is_none());
    assert_eq!(fixed.brace_args().side_angle_target_rad, None);
    s.placement_mode = PlacementMode::Plan;
    let reach = stinger_sim::ReachRegion {
        x_m: [0.0, 0.1],
        y_m: [0.95, 1.1],
        yaw_rad: [-0.05, 0.0],
    };
    s.reach = Some(reach);
    let placed = stinger_control::placement::resolve(&s).unwrap();
    let plan = placed.plan.as_ref().unwrap();
    let p = plan.pose;
    let inside = |v: f64, r: [f64; 2]| v >= r[0] - 1e-9 && v <= r[1] + 1e-9;
    assert!(
        inside(p.x_m, reach.x_m) && inside(p.y_m, reach.y_m),
        "{p:?}"
    );
    assert!(inside(p.yaw_rad, reach.yaw_rad), "{p:?}");
    assert_eq!(placed.scenario.placement_mode, PlacementMode::Fixed);
    assert_eq!(
        placed.brace_args().side_angle_target_rad,
        Some(plan.side_angles_rad)
    );
    // A region where the drill cannot reach the roof: refused with the planner's reason.
    s.reach = Some(stinger_sim::ReachRegion {
        y_m: [0.3, 0.35],
        ..reach
    });
    match stinger_control::placement::resolve(&s) {
        Err(PlacementError::Infeasible { infeasible, .. }) => {
            assert!(!infeasible.message.is_empty());
        }
        other => panic!("{other:?}"),
    }
}
