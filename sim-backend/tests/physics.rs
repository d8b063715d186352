//! Physics guarantees: equilibrium both ways, force rating, friction cone, self-locking joints,
//! the paper's step response and tension test, stability at 1 kHz.

mod common;
use common::*;
use std::f64::consts::FRAC_PI_2;
use stinger_proto::{Setpoints, Vec2};
use stinger_sim::{Scenario, Simulator, TunnelSource};

/// Checks the per-step invariants: friction inside its cone, and (when `rating`) every leg's
/// push within its rating + 10 %. The margin: a stalled leg holds its length (its screw is not
/// back-drivable), so the other legs of the closed chain, still pushing until they stall too,
/// load it a few per cent past its rating. A body falling onto a stalled leg can load it far
/// more, so a slipping body is checked for friction only.
fn invariants(sim: &Simulator, rating: bool) {
    let t = sim.truth();
    let mu = sim.rock().friction_mu;
    for c in &t.legs {
        assert!(
            c.tangential_force_n.abs() <= mu * c.normal_force_n * (1.0 + 1e-9) + 1e-9,
            "friction outside the cone: {c:?}"
        );
    }
    let rated = sim.spec().legs.max_force_n;
    if rating {
        assert!(
            t.max_leg_force_n() <= rated * 1.1,
            "{:?}",
            t.leg_axial_force_n
        );
    }
}

#[test]
fn braced_with_gravity_off_the_body_is_in_equilibrium() {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    brace(&mut sim, 75f64.to_radians());
    sim.release_holder();
    run(&mut sim, &Setpoints::STOP, 1000);
    let t = sim.truth();
    let fmax = t.max_leg_force_n();
    assert!(fmax > 100.0, "{:?}", t.leg_axial_force_n);
    // Net force and moment from the three tips alone (no holder, no gravity).
    let net: Vec2 = t.leg_force_sum_n() + t.bit.force_n;
    let p = t.pose.position();
    let moment: f64 = t
        .legs
        .iter()
        .map(|c| {
            let r = c.point_m - p;
            r.x * c.force_n.y - r.y * c.force_n.x
        })
        .sum();
    assert!(net.norm() < 0.01 * fmax, "net force {net:?} vs {fmax}");
    assert!(moment.abs() < 0.01 * fmax, "net moment {moment} vs {fmax}");
}

/// The rectangle with side legs at 60 deg on the roof: braced, then let go under real gravity.
#[test]
fn with_gravity_on_and_the_holder_released_the_legs_carry_the_weight() {
    let mut sim = Simulator::new(&Scenario::builtin("rectangle").unwrap()).unwrap();
    brace(&mut sim, 60f64.to_radians());
    let before = sim.truth().pose.position();
    sim.release_holder();
    for _ in 0..2000 {
        sim.step(&Setpoints::STOP, DT);
        invariants(&sim, true);
    }
    let t = sim.truth();
    let weight = sim.spec().body.mass_kg * 9.81;
    let carried = t.leg_force_sum_n();
    assert!(
        (carried.y - weight).abs() < 0.01 * weight && carried.x.abs() < 0.01 * weight,
        "legs carry {carried:?}, weight {weight}"
    );
    assert!((t.pose.position() - before).norm() < 2e-3);
    assert!(
        t.velocity_mps.norm() < 1e-4,
        "settled: {:?}",
        t.velocity_mps
    );
}

/// A controller that never stops pushing: the legs stall at their rating.
#[test]
fn pushing_on_and_on_never_exceeds_the_rating_and_the_legs_stall() {
    let mut sim = Simulator::new(&Scenario::builtin("rectangle").unwrap()).unwrap();
    open(&mut sim, 60f64.to_radians());
    push_until(&mut sim, 0.01, 10.0, 60.0);
    sim.release_holder();
    let sp = Setpoints {
        leg_velocity_mps: [0.01; 3],
        ..Setpoints::STOP
    };
    let mut peak: f64 = 0.0;
    let mut stalled = [false; 3];
    for _ in 0..6000 {
        sim.step(&sp, DT);
        invariants(&sim, true);
        peak = peak.max(sim.truth().max_leg_force_n());
        for (s, now) in stalled.iter_mut().zip(sim.truth().actuator_stalled) {
            *s |= now;
        }
    }
    assert!(peak > 950.0, "the legs should reach their rating: {peak}");
    assert!(stalled.iter().any(|s| *s), "{stalled:?}");
}

#[test]
fn worm_gear_never_back_drives_and_stalls_against_more_than_its_torque() {
    let mut sim = Simulator::new(&Scenario::builtin("rectangle").unwrap()).unwrap();
    brace(&mut sim, 60f64.to_radians());
    let angles = sim.truth().side_angle_rad;
    // Load the side legs hard (push to the rating) with the motors off.
    let sp = Setpoints {
        leg_velocity_mps: [0.0, 0.01, 0.01],
        ..Setpoints::STOP
    };
    for _ in 0..5000 {
        sim.step(&sp, DT);
        assert_eq!(sim.truth().side_angle_rad, angles, "back-driven");
    }
    assert!(sim
        .truth()
        .side_load_torque_nm
        .iter()
        .any(|t| t.abs() > 1.0));
    // Drive the left joint upward: the tip is stuck on the roof, friction loads the joint past
    // T_out and it stalls well short of its target.
    let sp = Setpoints {
        side_angle_target_rad: [Some(FRAC_PI_2), None],
        ..Setpoints::STOP
    };
    let mut stalled = false;
    for _ in 0..3000 {
        sim.step(&sp, DT);
        stalled |= sim.truth().side_stalled[0];
    }
    let limit = sim.spec().side_joints.output_torque_nm();
    assert!(stalled, "torque {:?}", sim.truth().side_load_torque_nm);
    assert!(
        sim.truth().side_angle_rad[0] < 1.2,
        "{:?}",
        sim.truth().side_angle_rad
    );
    assert!(sim.truth().side_load_torque_nm[0].abs() > limit * 0.9);
}

#[test]
fn step_of_1_57_rad_takes_about_two_seconds_and_the_encoder_stays_within_0_02_rad() {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    assert!(
        sim.frame().side_limit_min[0] && !sim.frame().side_limit_max[0],
        "folded"
    );
    let start = sim.truth().side_angle_rad[0];
    let target = start + 1.57;
    let sp = Setpoints {
        side_angle_target_rad: [Some(target), None],
        ..Setpoints::STOP
    };
    let mut reached = None;
    for _ in 0..4000 {
        let f = sim.step(&sp, DT);
        let truth = sim.truth().side_angle_rad[0];
        assert!((f.side_angle_rad[0] - truth).abs() <= 0.02, "encoder");
        if reached.is_none() && (truth - target).abs() < 0.02 {
            reached = Some(sim.time_s());
        }
    }
    assert!(!sim.frame().side_limit_min[0] && sim.frame().side_limit_min[1]);
    let t = reached.expect("never reached the target");
    assert!((1.6..=2.4).contains(&t), "reached after {t} s");
    assert!((sim.truth().side_angle_rad[0] - target).abs() < 1e-3);
}

/// The paper's tension test: a Y braced sideways in a square frame (central leg on the left
/// wall, side legs on the right wall), so the weight hangs on friction alone.
fn tension(mu: f64) -> (f64, bool) {
    let holds = mu >= 0.5;
    let mut s = Scenario::builtin("rectangle").unwrap();
    s.tunnel_source = TunnelSource::Rectangle {
        width_m: 1.6,
        height_m: 1.6,
    };
    s.tunnel = stinger_sim::shapes::rectangle(1.6, 1.6).unwrap();
    s.placement.y_m = 0.8;
    s.placement.yaw_rad = -FRAC_PI_2;
    s.rock.friction_mu = mu;
    let mut sim = Simulator::new(&s).unwrap();
    // Braced harder than the paper's 140 N so the frame's friction can carry the 294 N weight.
    open(&mut sim, 60f64.to_radians());
    push_until(&mut sim, 0.002, 10.0, 200.0);
    push_until(&mut sim, 0.002, 400.0, 200.0);
    run(&mut sim, &Setpoints::STOP, 500);
    let before = sim.truth().pose.position();
    sim.release_holder();
    let mut slipped = false;
    for _ in 0..1000 {
        sim.step(&Setpoints::STOP, DT);
        invariants(&sim, holds);
        slipped |= sim.truth().legs.iter().any(|c| c.slipping);
    }
    ((sim.truth().pose.position() - before).norm(), slipped)
}

#[test]
fn tension_test_holds_with_friction_and_slips_without() {
    let (moved, _) = tension(0.8);
    assert!(moved < 2e-3, "moved {moved} m with mu 0.8");
    let (moved, slipped) = tension(0.1);
    assert!(slipped && moved > 0.02, "moved {moved} m with mu 0.1");
}

#[test]
fn braced_robot_stays_still_for_ten_seconds_at_1_khz() {
    let mut sim = Simulator::new(&Scenario::builtin("rectangle").unwrap()).unwrap();
    brace(&mut sim, 60f64.to_radians());
    sim.release_holder();
    run(&mut sim, &Setpoints::STOP, 500);
    let p0 = sim.truth().pose;
    let mut vmax: f64 = 0.0;
    for _ in 0..10000 {
        sim.step(&Setpoints::STOP, DT);
        vmax = vmax.max(sim.truth().velocity_mps.norm());
    }
    let p1 = sim.truth().pose;
    assert!(vmax < 1e-3, "{vmax}");
    assert!(
        (p1.position() - p0.position()).norm() < 1e-4 && (p1.yaw_rad - p0.yaw_rad).abs() < 1e-4
    );
}

#[test]
fn the_upper_limit_switch_reports_when_hit() {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    let sp = Setpoints {
        side_angle_target_rad: [None, Some(3.0)], // past the limit: stops at +90 deg
        ..Setpoints::STOP
    };
    let f = run(&mut sim, &sp, 6000);
    assert!(f.side_limit_max[1] && !f.side_limit_max[0]);
    let a = sim.truth().side_angle_rad[1];
    assert!((a - FRAC_PI_2).abs() < 1e-9, "{a}");
}

#[test]
fn the_scenario_can_release_the_holder_at_a_time() {
    let mut s = Scenario::builtin("rectangle").unwrap();
    s.holder.release_at_s = Some(0.5);
    let mut sim = Simulator::new(&s).unwrap();
    run(&mut sim, &Setpoints::STOP, 400);
    assert!(sim.holder_engaged());
    let y = sim.truth().pose.y_m;
    run(&mut sim, &Setpoints::STOP, 200);
    assert!(!sim.holder_engaged());
    // Nothing holds it now: the body falls under gravity.
    assert!(sim.truth().pose.y_m < y - 0.01 && sim.truth().velocity_mps.y < -0.5);
}

#[test]
fn the_drill_aligns_at_its_speed_within_its_range() {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    let max = sim.spec().drill.max_align_rad;
    let sp = Setpoints {
        drill_align_target_rad: Some(1.0), // beyond the range: stops at its limit
        ..Setpoints::STOP
    };
    let f = run(&mut sim, &sp, 500);
    assert!(
        (f.drill.align_angle_rad - 0.25).abs() < 0.01,
        "{}",
        f.drill.align_angle_rad
    );
    let f = run(&mut sim, &sp, 2000);
    assert!((f.drill.align_angle_rad - max).abs() < 1e-9);
    let f = run(&mut sim, &Setpoints::STOP, 100);
    assert!(
        (f.drill.align_angle_rad - max).abs() < 1e-9,
        "holds when not driven"
    );
}

#[test]
fn a_grip_repeated_on_a_held_body_keeps_where_it_holds_it() {
    // The stowed body hangs in the grip under its weight: the spring's sag.
    let mut sim = Simulator::new(&Scenario::builtin("rectangle").unwrap()).unwrap();
    run(&mut sim, &Setpoints::STOP, 2000);
    let hung = sim.truth().pose;
    let weight_n = sim.model().gravity_mps2()[1].abs() * sim.spec().body.mass_kg;
    let held_n = sim.truth().holder_force_n.y;
    assert!(
        (held_n - weight_n).abs() < 0.01 * weight_n,
        "the grip carries the weight: {held_n} N of {weight_n} N"
    );
    // The deployer's `grip` again (the Stinger asks a full grip before `release`): the arm
    // already grips, so the body stays where it hangs rather than sinking its sag once more.
    sim.grip();
    run(&mut sim, &Setpoints::STOP, 2000);
    let now = sim.truth().pose;
    let sank_m = hung.y_m - now.y_m;
    assert!(
        sank_m.abs() < 1e-4 && (now.x_m - hung.x_m).abs() < 1e-4,
        "the body moved {:.2} mm down, {:.2} mm across on a repeated grip",
        sank_m * 1e3,
        (now.x_m - hung.x_m) * 1e3
    );
    assert_eq!(sim.holder_load_fraction(), 1.0);
    // Let go and gripped again, it is gripped where it is then.
    sim.release_holder();
    sim.grip();
    assert!(sim.holder_engaged());
    assert_eq!(sim.holder_moved_m(), 0.0);
}
