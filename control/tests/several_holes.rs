//! Several holes from one brace (issue 19): a Koutzi section placed by the planner, braced and
//! handed over once, then a pattern of holes at different alignment angles, each checked by the
//! planner from that brace (`placement::plan_hole`: the drill meeting its face inside the
//! friction cone, the statics and the load path along the hole's line) and drilled at its own
//! capacity; a hole the brace cannot take is refused with the planner's reason. Between holes the
//! brace comes back to its preload (each hole starts from the forces the first started from,
//! within the preload tolerance); each hole is cut to its own depth (the depth reading of the last
//! hole is not this one's); no fault follows the hand-over, the body stays put. About 3 s.

use stinger_control::placement::{plan_hole, resolve_for_depth, HoleError};
use stinger_control::runner::{Outcome, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_plan::HoleRefused;
use stinger_proto::mission::{Command, DrillArgs, EventKind, GoalOutcome, Phase, Verb};
use stinger_sim::{PlacementMode, Scenario};

/// Depth of each hole of the pattern.
const HOLE_M: f64 = 0.03;
/// The pattern: alignment angles from the up axis, within the drill's range (30 deg). The
/// planner braces this section with the body turned 18 deg (statics (5) refuses the nearer
/// yaws, where a roof tip lands by a roof step): on the up axis the drill meets the roof 25 deg
/// off its normal, from +0.05 rad beyond the cone less its margin, and holes turned the other
/// way load the left tip past its friction margin (`HOLES_SCAN=1` prints the range).
const PATTERN_RAD: [f64; 3] = [0.0, 0.015, 0.03];
/// Largest body motion from the planned pose that is not a fall.
const FALL_M: f64 = 0.02;

#[test]
fn a_pattern_of_holes_is_drilled_from_one_brace_back_at_its_preload_between_holes() {
    let mut s = Scenario::builtin("koutzi-x+061.0").unwrap();
    s.placement_mode = PlacementMode::Plan;
    let placed = resolve_for_depth(&s, HOLE_M).unwrap();
    let plan = placed.plan.clone().unwrap();
    let config = ControllerConfig::default();
    let tolerance = config.preload_tolerance;
    let mut controller = Controller::new(config, placed.scenario.robot.clone()).unwrap();
    controller
        .set_thrust_capacity_n(placed.thrust_capacity_n())
        .unwrap();
    // A hole the brace cannot take is refused before anything moves, with the planner's reason:
    // at 0.12 rad this section's roof meets the drill 71 deg off its normal (drilled anyway,
    // with the up axis's capacity, the bit skidded and the right tip slid off: "right leg lost
    // contact during drilling (force 3.6 N)").
    match plan_hole(&placed, HOLE_M, 0.12) {
        Err(HoleError::Refused(HoleRefused::Checks { reasons, .. })) => {
            assert!(reasons.contains("skid"), "{reasons}")
        }
        other => panic!("{other:?}"),
    }
    if std::env::var("HOLES_SCAN").is_ok() {
        for k in -10..=10 {
            let a = k as f64 * 0.01;
            match plan_hole(&placed, HOLE_M, a) {
                Ok(h) => eprintln!("scan {a:+.2}: {:.0} N", h.thrust_capacity_n),
                Err(e) => eprintln!("scan {a:+.2}: {e}"),
            }
        }
    }
    let mut commands = vec![Command::Brace(placed.brace_args())];
    for a in PATTERN_RAD {
        // Each hole's own capacity (its line's statics and load path from this brace), as the
        // thrust asked: the up axis's capacity is not an off-axis hole's.
        let hole = plan_hole(&placed, HOLE_M, a).unwrap();
        eprintln!(
            "hole at {a:+.2} rad: capacity {:.0} N ({:?})",
            hole.thrust_capacity_n, hole.thrust_limited_by
        );
        commands.push(Command::Drill(DrillArgs {
            depth_m: HOLE_M,
            thrust_n: hole.thrust_capacity_n.min(1200.0),
            align_rad: Some(a),
        }));
    }
    let backend = SimBackend::new(&placed.scenario, 1e-3).unwrap();
    let options = RunOptions {
        max_time_s: 1500.0,
        sample_every: 0,
        ..Default::default()
    };
    let mut runner = Runner::new(backend, controller, commands, options).unwrap();
    let pose = placed.scenario.placement;
    // Leg forces (filtered, as the controller holds them) when each drill goal starts.
    let mut at_start: Vec<[f64; 3]> = Vec::new();
    let mut last_phase = runner.controller().phase();
    let mut last_goal = None;
    let mut bit_max_n = 0.0f64;
    let mut thrusts = Vec::new();
    let outcome = loop {
        let done = runner.step().cloned();
        let phase = runner.controller().phase();
        let truth = runner.backend().simulator().truth();
        let moved = (truth.pose.x_m - pose.x_m).hypot(truth.pose.y_m - pose.y_m);
        assert!(
            moved < FALL_M,
            "body moved {:.1} mm in {phase}",
            moved * 1e3
        );
        let status = runner.controller().status();
        let goal = status.goal.filter(|g| g.verb == Verb::Drill).map(|g| g.id);
        if goal.is_some() && goal != last_goal {
            at_start.push(status.leg_force_n);
        }
        last_goal = goal.or(last_goal);
        if phase == Phase::Drilling {
            bit_max_n = bit_max_n.max(runner.controller().status().bit_force_n);
        }
        if phase != Phase::DrillRetracting && last_phase == Phase::DrillRetracting {
            thrusts.push(bit_max_n);
            bit_max_n = 0.0;
        }
        last_phase = phase;
        if let Some(o) = done {
            break o;
        }
    };
    assert!(
        matches!(
            outcome,
            Outcome::Done {
                phase: Phase::Braced
            }
        ),
        "{outcome:?}"
    );
    let report = runner.into_report();
    let depths: Vec<f64> = report
        .events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::DrillDepthReached { depth_m } => Some(depth_m),
            _ => None,
        })
        .collect();
    let drilled = report
        .events
        .iter()
        .filter(|e| {
            matches!(
                e.kind,
                EventKind::GoalFinished {
                    verb: Verb::Drill,
                    outcome: GoalOutcome::Succeeded,
                    ..
                }
            )
        })
        .count();
    for (i, (d, t)) in depths.iter().zip(&thrusts).enumerate() {
        eprintln!(
            "hole {i} at {:+.2} rad: {:.1} mm at up to {t:.0} N, started from {:.0?} N",
            PATTERN_RAD[i],
            d * 1e3,
            at_start[i]
        );
    }
    assert_eq!(drilled, PATTERN_RAD.len(), "every hole succeeded");
    assert_eq!(depths.len(), PATTERN_RAD.len());
    assert!(depths.iter().all(|d| *d >= HOLE_M - 1e-4), "{depths:?}");
    // Each hole was cut: its bit pressed above the rock's cutting threshold (a hole ended by
    // the last one's depth reading ends at bit contact, near 10 N).
    let cuts_above = placed.scenario.rock.drill_threshold_n;
    assert!(thrusts.iter().all(|t| *t > cuts_above), "{thrusts:?}");
    // Each hole starts from the brace the first started from (the planner's own preload is not
    // what the controller braces to: see docs/bracing.md, Drilling, several holes).
    eprintln!(
        "the plan's preload: {:.0?} N (the LP's), {:.0?} N (the controller's hard brace after \
         the hand-over, statics (5))",
        plan.preload_n, plan.brace_preload_n
    );
    for start in &at_start[1..] {
        for leg in 0..3 {
            let first = at_start[0][leg];
            assert!(
                (start[leg] / first - 1.0).abs() <= tolerance,
                "leg {leg}: {start:?} against {:?}",
                at_start[0]
            );
        }
    }
}
