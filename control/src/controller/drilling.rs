//! The drill phases: align, approach, drill, retract. While the bit cuts, the thrust is held
//! below what the brace can take: the plan's capacity (less a margin) or, without a plan, the
//! headroom left on the most loaded leg below the safety limit (less a margin), capped again by
//! what the brace showed it takes. The side legs are held at their pre-drill force (an up-pointing
//! one by the central leg moving the body back along the line the thrust pushed it). The bit
//! stops, and the feed backs off, before any leg falls to twice the contact threshold. The safety
//! limit still halts. After each hole the thrust comes off at the rate it went on, then the legs
//! give back what the drill added to the preload, so the next hole starts from the same brace.

use stinger_proto::mission::{EventKind, FaultReason, GoalOutcome, Phase, SafetyHalt};
use stinger_proto::{Leg, SensorFrame, Setpoints};

use super::Controller;

/// The bit must advance at least this far within `STALL_WINDOW_S`, or the drill has stalled.
const STALL_ADVANCE_M: f64 = 0.5e-3;
/// How long the thrust may stay capped by the brace with no advance before the drill halts.
const STALL_WINDOW_S: f64 = 30.0;
/// A depth reading within this of the last hole's has not moved (a depth sensor's resolution).
const STALE_DEPTH_M: f64 = 1e-4;
/// Gain from a side leg's shortfall below `drill_side_min_n` to the thrust taken off.
const SIDE_BACKOFF_N_PER_N: f64 = 5.0;

/// What the controller tracks during one drill goal.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DrillState {
    /// Filtered leg forces when the drill goal started: the brace to come back to.
    pub preload_n: Option<[f64; 3]>,
    /// Deepest depth reported in this goal.
    pub depth_m: f64,
    /// The depth and time the stall check last saw progress.
    pub progress: Option<(f64, f64)>,
    /// The thrust the brace allowed on the last step.
    pub allowed_thrust_n: f64,
    /// When giving the preload back started (the drill is home).
    pub restore_since_s: Option<f64>,
    /// The bit is stopped and the feed backs off because a leg ran down towards the contact
    /// threshold: it turns again once every leg holds `drill_side_min_n`.
    pub paused: bool,
    /// The thrust the brace showed it can take: below the bit force at which a leg last ran
    /// down to the pause level (less the capacity margin). Learned from the live forces.
    pub shown_cap_n: Option<f64>,
    /// When the drill began to take its thrust off the rock after a hole, and the bit force then.
    pub unload_from: Option<(f64, f64)>,
    /// The depth reading when the goal started, while it has not changed: the last hole's
    /// (the simulator's depth is "in this hole" and resets only once the bit collars a new
    /// one), so it is not this hole's until the bit cuts (a new hole reads from 0, the same hole
    /// deepened reads on from it).
    pub stale_depth_m: Option<f64>,
}

/// A drill goal starts: remember the brace it starts from.
pub(super) fn start(c: &mut Controller) {
    let stale = c.last_frame.map(|f| f.drill.depth_m).filter(|d| *d > 0.0);
    let preload = *c.brace_preload_n.get_or_insert(c.legs.map(|l| l.force_n));
    c.drill = DrillState {
        preload_n: Some(preload),
        stale_depth_m: stale,
        ..DrillState::default()
    };
    c.halt = None;
}

/// This hole's depth from the frame: 0 while the reading is still the last hole's.
fn hole_depth_m(c: &mut Controller, frame: &SensorFrame) -> f64 {
    let d = frame.drill.depth_m;
    if let Some(stale) = c.drill.stale_depth_m {
        if (d - stale).abs() < STALE_DEPTH_M {
            return 0.0;
        }
        c.drill.stale_depth_m = None;
    }
    d
}

/// The highest force the regulator lets any leg reach.
fn leg_ceiling_n(c: &Controller) -> f64 {
    c.config.safety_limit_n * (1.0 - c.config.drill_leg_margin)
}

/// The thrust the brace allows now: the plan's capacity (or, without one, the headroom the
/// most loaded leg had when drilling started, all of it assumed to land on that leg), capped
/// on every step by the headroom measured now, and cut back while a side leg runs low.
fn allowed_thrust_n(c: &Controller) -> f64 {
    let forces = c.legs.map(|l| l.force_n);
    let max_leg = forces.iter().copied().fold(0.0, f64::max);
    let ceiling = leg_ceiling_n(c);
    let capacity = c.thrust_capacity_n.unwrap_or_else(|| {
        let pre = c.drill.preload_n.unwrap_or(forces);
        ceiling - pre.iter().copied().fold(0.0, f64::max)
    }) * (1.0 - c.config.thrust_capacity_margin);
    let headroom = c.bit_force_n + (ceiling - max_leg);
    let side_min = forces[1].min(forces[2]);
    let side_cut = if side_min < c.config.drill_side_min_n {
        c.bit_force_n - SIDE_BACKOFF_N_PER_N * (c.config.drill_side_min_n - side_min)
    } else {
        f64::INFINITY
    };
    let shown = c.drill.shown_cap_n.unwrap_or(f64::INFINITY);
    capacity.min(headroom).min(side_cut).min(shown).max(0.0)
}

/// The force below which a leg is about to leave the rock: twice the contact threshold (the
/// planner's contact floor). The bit must have stopped before any leg gets there.
fn pause_below_n(c: &Controller) -> f64 {
    2.0 * c.config.contact_threshold_n
}

/// The force each side leg is held at while drilling: its force when the drill goal started
/// (the planned preload), less the preload tolerance, and never under `drill_side_min_n`.
/// Kept up, a side contact keeps the normal force its friction needs while the thrust unloads it.
fn side_hold_n(c: &Controller, i: usize) -> f64 {
    let pre = c.drill.preload_n.map_or(0.0, |p| p[i]);
    (pre * (1.0 - c.config.preload_tolerance)).max(c.config.drill_side_min_n)
}

/// A side leg sagging below its hold force (`side_hold_n`) is brought back to its pre-drill
/// force, never while a leg is near the ceiling. The thrust pushes the body back along its up
/// axis (the drill is coaxial with the central leg), so a side leg that points up sags because
/// the body moved away from its rock: the central leg re-extends and moves the body back along
/// the same line, so that leg's tip returns to where it was on the rock instead of being pushed
/// along the face (its own re-extension, along its axis, would load its contact sideways, towards
/// the edge of its friction cone). A side leg pointing down re-extends itself. The thrust backs
/// off meanwhile when a leg runs low (see `allowed_thrust_n`).
fn rebrace_side_legs(c: &mut Controller, frame: &SensorFrame, sp: &mut Setpoints) {
    let ceiling = leg_ceiling_n(c);
    let safe = c.legs.iter().all(|l| l.force_n < ceiling);
    let room = |i: usize| frame.leg_length_m[i] < c.spec.legs.max_length_m - 1e-3;
    let mut raise_body = false;
    for leg in [Leg::Left, Leg::Right] {
        let i = leg.index();
        let hold = side_hold_n(c, i);
        let back = c.drill.preload_n.map_or(hold, |p| p[i]).max(hold);
        let s = &mut c.legs[i];
        if s.force_n < hold {
            s.rebracing = true;
        } else if s.force_n >= back {
            s.rebracing = false;
        }
        if !s.rebracing || !safe {
            continue;
        }
        let points_up = leg
            .side()
            .is_some_and(|side| frame.side_angle_rad[side.index()] > 0.0);
        let running_low = s.force_n < c.config.drill_side_min_n;
        if points_up && room(Leg::Central.index()) {
            raise_body = true;
        }
        if (!points_up || running_low) && room(i) {
            sp.leg_velocity_mps[i] = c.config.rebrace_speed_mps;
        }
    }
    if raise_body {
        sp.leg_velocity_mps[Leg::Central.index()] = c.config.rebrace_speed_mps;
    }
}

fn halt(c: &mut Controller, halt: SafetyHalt) {
    c.halt = Some(halt);
    c.emit(EventKind::SafetyHalt { halt });
    c.set_phase(Phase::DrillRetracting);
}

/// One step of `DrillAligning`, `DrillApproaching` or `Drilling`.
pub(super) fn step(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    let Some(args) = c.goal.and_then(|g| g.drill) else {
        // A drilling phase without a drill goal cannot happen; stop the drill safely.
        c.set_phase(Phase::DrillRetracting);
        return Setpoints::STOP;
    };
    let depth_m = hole_depth_m(c, frame);
    c.drill.depth_m = c.drill.depth_m.max(depth_m);
    let align = args.align_rad.unwrap_or(0.0);
    let mut sp = Setpoints {
        drill_align_target_rad: Some(align),
        ..Setpoints::STOP
    };
    // The safety limit halts the drill whatever it is doing.
    if let Some(leg) = Leg::ALL
        .into_iter()
        .find(|l| frame.leg_force_n[l.index()] > c.config.safety_limit_n)
    {
        halt(
            c,
            SafetyHalt::LegOverload {
                leg,
                force_n: frame.leg_force_n[leg.index()],
            },
        );
        return Setpoints::STOP;
    }
    rebrace_side_legs(c, frame, &mut sp);
    match c.phase {
        Phase::DrillAligning => {
            if (frame.drill.align_angle_rad - align).abs() <= c.config.angle_tolerance_rad {
                c.set_phase(Phase::DrillApproaching);
            }
        }
        Phase::DrillApproaching => {
            if c.bit_force_n > c.config.bit_contact_n {
                c.emit(EventKind::DrillContact {
                    force_n: c.bit_force_n,
                });
                c.bit_contact_s = Some(c.time_s);
                c.set_phase(Phase::Drilling);
            } else if frame.drill.extension_m >= c.spec.drill.stroke_m - 1e-3 {
                c.go_fault(FaultReason::DrillNoContact {
                    phase: Phase::DrillApproaching,
                });
                return Setpoints::STOP;
            } else {
                sp.drill_velocity_mps = c.config.drill_approach_speed_mps;
            }
        }
        _ => return step_cutting(c, frame, args, sp),
    }
    sp
}

fn step_cutting(
    c: &mut Controller,
    frame: &SensorFrame,
    args: stinger_proto::mission::DrillArgs,
    mut sp: Setpoints,
) -> Setpoints {
    let depth_m = hole_depth_m(c, frame);
    if depth_m >= args.depth_m {
        c.emit(EventKind::DrillDepthReached { depth_m });
        c.set_phase(Phase::DrillRetracting);
        return sp;
    }
    // A leg running down towards the contact threshold: stop the bit now (before the leg leaves
    // the rock, not after), back the feed off so the side re-braces, and remember the thrust the
    // brace showed it can take. The raw reading counts too: the filter must not delay a stop.
    let low = Leg::ALL
        .into_iter()
        .map(|l| l.index())
        .any(|i| c.legs[i].force_n.min(frame.leg_force_n[i]) < pause_below_n(c));
    if low && !c.drill.paused {
        let cap = c.bit_force_n * (1.0 - c.config.thrust_capacity_margin);
        c.drill.shown_cap_n = Some(c.drill.shown_cap_n.map_or(cap, |k| k.min(cap)));
        c.drill.paused = true;
        tracing::info!(
            forces_n = ?c.legs.map(|l| l.force_n),
            bit_force_n = c.bit_force_n,
            "a leg ran low while drilling: the bit stops and the thrust backs off"
        );
    }
    if c.drill.paused {
        let recovered = c
            .legs
            .iter()
            .all(|l| l.force_n >= c.config.drill_side_min_n);
        if !recovered {
            if c.bit_force_n > c.config.bit_contact_n {
                sp.drill_velocity_mps = -c.config.drill_feed_max_mps;
            }
            // A brace that never comes back ends the hole as a stall would.
            let since = c.drill.progress.map_or(c.time_s, |(_, t)| t);
            if c.time_s - since > STALL_WINDOW_S {
                halt(
                    c,
                    SafetyHalt::DrillStalled {
                        allowed_thrust_n: 0.0,
                        stalled_s: c.time_s - since,
                    },
                );
                return Setpoints::STOP;
            }
            return sp;
        }
        // Turn again, the thrust ramping up from contact to within what the brace showed.
        c.drill.paused = false;
        c.bit_contact_s = Some(c.time_s);
    }
    // Feed to hold a thrust target that ramps up to the requested thrust, never above what
    // the brace allows; never pull back while the bit cuts (cutting relieves the thrust).
    let ramp_s = c.time_s - c.bit_contact_s.unwrap_or(c.time_s);
    let ramp = c.config.bit_contact_n + c.config.drill_thrust_rate_n_per_s * ramp_s;
    let allowed = allowed_thrust_n(c);
    c.drill.allowed_thrust_n = allowed;
    let target = ramp.min(args.thrust_n).min(allowed);
    let v = c.config.drill_feed_gain_mps_per_n * (target - c.bit_force_n);
    sp.drill_velocity_mps = v.clamp(0.0, c.config.drill_feed_max_mps);
    sp.drill_spin = c.phase.is_braced_family();
    // A brace that allows too little thrust to cut this rock ends the hole with a reason.
    let (depth0, since) = *c.drill.progress.get_or_insert((depth_m, c.time_s));
    if depth_m - depth0 >= STALL_ADVANCE_M || allowed >= args.thrust_n {
        c.drill.progress = Some((depth_m, c.time_s));
    } else if c.time_s - since > STALL_WINDOW_S {
        halt(
            c,
            SafetyHalt::DrillStalled {
                allowed_thrust_n: allowed,
                stalled_s: c.time_s - since,
            },
        );
        return Setpoints::STOP;
    }
    sp
}

/// Gives back, one leg at a time (the one furthest off), what the hole added to (or took from)
/// each leg's pre-drill force, until all are within half the tolerance. Returns true when done.
fn restore_preload(c: &mut Controller, frame: &SensorFrame, sp: &mut Setpoints) -> bool {
    let Some(pre) = c.drill.preload_n else {
        return true;
    };
    let since = *c.drill.restore_since_s.get_or_insert(c.time_s);
    if c.time_s - since > c.config.preload_restore_max_s {
        tracing::warn!(
            forces_n = ?c.legs.map(|l| l.force_n),
            preload_n = ?pre,
            "the preload did not come back within {} s; the brace is kept as it is",
            c.config.preload_restore_max_s
        );
        return true;
    }
    let band = 0.5 * c.config.preload_tolerance;
    let worst = Leg::ALL
        .into_iter()
        .map(|leg| {
            let i = leg.index();
            (
                i,
                c.legs[i].force_n / pre[i].max(c.config.contact_threshold_n) - 1.0,
            )
        })
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
    let Some((i, err)) = worst.filter(|(_, e)| e.abs() > band) else {
        return true;
    };
    let below_ceiling = c.legs.iter().all(|l| l.force_n < leg_ceiling_n(c));
    if err > 0.0 && frame.leg_length_m[i] > c.spec.legs.min_length_m + 1e-3 {
        sp.leg_velocity_mps[i] = -c.config.rebrace_speed_mps;
    } else if err < 0.0 && below_ceiling && frame.leg_length_m[i] < c.spec.legs.max_length_m - 1e-3
    {
        sp.leg_velocity_mps[i] = c.config.rebrace_speed_mps;
    } else {
        return true;
    }
    false
}

/// Takes the thrust off the rock at the rate it went on. Freed of the thrust, the body rises
/// along its up axis (the central leg pushes it back), unloading a side leg that points down:
/// while one sags below its hold force the central leg shortens, lowering the body back.
fn unload(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    let (t0, f0) = *c.drill.unload_from.get_or_insert((c.time_s, c.bit_force_n));
    let target = (f0 - c.config.drill_thrust_rate_n_per_s * (c.time_s - t0)).max(0.0);
    let v = c.config.drill_feed_gain_mps_per_n * (target - c.bit_force_n);
    let mut sp = Setpoints {
        drill_velocity_mps: v.clamp(-c.config.drill_retract_speed_mps, 0.0),
        ..Setpoints::STOP
    };
    let central = Leg::Central.index();
    let sagging = [Leg::Left, Leg::Right].into_iter().any(|leg| {
        let down = leg
            .side()
            .is_some_and(|side| frame.side_angle_rad[side.index()] <= 0.0);
        down && c.legs[leg.index()].force_n < side_hold_n(c, leg.index())
    });
    if sagging && frame.leg_length_m[central] > c.spec.legs.min_length_m + 1e-3 {
        sp.leg_velocity_mps[central] = -c.config.rebrace_speed_mps;
    }
    sp
}

/// One step of `DrillRetracting` (then the preload comes back) or `Aborting`.
pub(super) fn step_retract(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    let depth_m = hole_depth_m(c, frame);
    c.drill.depth_m = c.drill.depth_m.max(depth_m);
    if frame.drill.extension_m > c.config.drill_home_m {
        // After a hole the thrust comes off as gently as it went on, the body lowered back as it
        // rises (see `unload`); after an overload, or when aborting, the drill backs off at once.
        let overload = matches!(c.halt, Some(SafetyHalt::LegOverload { .. }));
        if c.phase == Phase::DrillRetracting && !overload && c.bit_force_n > c.config.bit_contact_n
        {
            return unload(c, frame);
        }
        return Setpoints {
            drill_velocity_mps: -c.config.drill_retract_speed_mps,
            ..Setpoints::STOP
        };
    }
    c.drill.unload_from = None;
    if c.phase == Phase::DrillRetracting {
        let mut sp = Setpoints::STOP;
        if !restore_preload(c, frame, &mut sp) {
            return sp;
        }
        let outcome = match c.halt.take() {
            Some(halt) => GoalOutcome::Halted {
                halt,
                depth_m: c.drill.depth_m,
            },
            None => GoalOutcome::Succeeded,
        };
        c.drill.restore_since_s = None;
        c.finish_goal(outcome);
        c.set_phase(Phase::Braced);
    } else {
        let rest = c.rest_phase();
        c.set_phase(rest);
    }
    Setpoints::STOP
}
