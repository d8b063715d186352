//! The hand-over: the load-transfer check between the deployment robot's grip and the brace.
//!
//! A body braced while it is held has not proved that its legs alone carry it: with gravity in
//! the section's plane, or a tip near the edge of its friction cone, the brace may hold only
//! because the holder does. So once every leg is hard-braced, the controller asks the holder to
//! ease its load in steps (`HolderRequested`). After the holder reports each step, the legs the
//! transfer unloaded push back to the hard threshold (the body's weight moves onto the brace a
//! share at a time, so no step can take a side leg off the rock), and the controller watches for
//! a dwell: a force falling below what it must keep, a force falling fast for longer than a load
//! settles (a tip sliding) or the body turning (where an IMU is fitted) refuses the hand-over:
//! the holder is asked to grip fully again and the controller faults with the cause, motors
//! stopped, before anything has let go for good. Each step that holds is an event
//! (`LoadStepHeld`); when the holder reports it has let go and the last dwell holds, the brace is
//! verified (`BraceVerified`) and the brace goal succeeds: `Braced`.
//!
//! Without a holder report (a robot placed by hand, or a real robot whose deployment robot does
//! not speak to it), there is nothing to hand over: hard bracing ends in `Braced` as before.

use stinger_proto::mission::{EventKind, FaultReason, GoalOutcome, HandOverCause, Phase};
use stinger_proto::{compliance, Leg, SensorFrame, Setpoints};

pub use super::handover_config::HandOverConfig;
use super::Controller;

/// What the holder is asked and what it reports.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HolderLink {
    /// The load fraction the holder last reported (`None`: no holder speaks to this robot).
    pub reported: Option<f64>,
    /// How far the holder last felt the body move from where it gripped or began to ease.
    pub moved_m: f64,
    /// The load fraction asked of it, and since when.
    pub requested: Option<(f64, f64)>,
}

/// A hand-over under way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct HandOver {
    /// Leg forces when it began: the reference for the force check.
    ref_force_n: [f64; 3],
    /// Leg lengths when it began: the reference for the re-extension check.
    ref_length_m: [f64; 3],
    /// How far each leg may re-extend, from the compliance model at the legs' angles.
    allowed_rebrace_m: [f64; 3],
    /// Body attitude when it began, where an IMU is fitted.
    ref_attitude_rad: Option<f64>,
    /// When the holder reported the current step.
    confirmed_s: Option<f64>,
    /// Since when each leg's force has been falling faster than the slip rate.
    falling_since_s: [Option<f64>; 3],
}

/// Whether a hand-over is due: a holder reports that it carries some of the body.
pub(super) fn due(c: &Controller) -> bool {
    c.holder.reported.is_some_and(|f| f > 0.0)
}

/// Begin the hand-over from hard bracing.
pub(super) fn start(c: &mut Controller, frame: &SensorFrame) {
    let held = c.holder.reported.unwrap_or(1.0);
    c.handover = Some(HandOver {
        ref_force_n: c.legs.map(|l| l.force_n),
        ref_length_m: frame.leg_length_m,
        allowed_rebrace_m: super::compliance::allowed_rebrace_m(
            &c.config.handover,
            &c.spec,
            frame.side_angle_rad,
        ),
        ref_attitude_rad: frame.imu.map(|i| i.attitude_rad),
        confirmed_s: None,
        falling_since_s: [None; 3],
    });
    c.set_phase(Phase::HandingOver);
    let next = next_step(c, held);
    request(c, next);
}

fn next_step(c: &Controller, held: f64) -> f64 {
    let step = c.config.handover.step_fraction;
    // Snap to the step grid so rounding never leaves a sliver of grip.
    let next = held - step;
    if next < 1e-6 {
        0.0
    } else {
        next
    }
}

/// Ask the holder for `fraction` of its grip (an event when it changes).
pub(super) fn request(c: &mut Controller, fraction: f64) {
    if c.holder.requested.map(|(f, _)| f) == Some(fraction) {
        return;
    }
    c.holder.requested = Some((fraction, c.time_s));
    c.emit(EventKind::HolderRequested {
        load_fraction: fraction,
    });
}

/// The hand-over is left before it finished (fault, estop, abort): the holder grips again.
pub(super) fn interrupted(c: &mut Controller) {
    if c.handover.take().is_some() {
        request(c, 1.0);
    }
}

fn holder_caught_up(c: &Controller) -> bool {
    match (c.holder.requested, c.holder.reported) {
        (Some((asked, _)), Some(reported)) => (reported - asked).abs() < 1e-6,
        (None, _) => true,
        (Some(_), None) => false,
    }
}

/// The fault when the holder does not report what was asked in time.
pub(super) fn holder_silent(c: &Controller) -> Option<FaultReason> {
    let (asked, since) = c.holder.requested?;
    let waited_s = c.time_s - since;
    (!holder_caught_up(c) && waited_s > c.config.handover.holder_timeout_s).then_some(
        FaultReason::HolderSilent {
            asked,
            waited_s,
            phase: c.phase,
        },
    )
}

fn check(c: &Controller, h: &mut HandOver, frame: &SensorFrame) -> Option<HandOverCause> {
    let cfg = &c.config.handover;
    for leg in Leg::ALL {
        let s = &c.legs[leg.index()];
        let min_n = (cfg.min_force_ratio * h.ref_force_n[leg.index()])
            .max(2.0 * c.config.contact_threshold_n);
        if s.force_n < min_n {
            return Some(HandOverCause::ForceFell {
                leg,
                force_n: s.force_n,
                min_n,
            });
        }
        let extended_m = frame.leg_length_m[leg.index()] - h.ref_length_m[leg.index()];
        let limit_m = h.allowed_rebrace_m[leg.index()];
        if extended_m > limit_m {
            return Some(HandOverCause::LegChased {
                leg,
                extended_m,
                limit_m,
            });
        }
        let falling = &mut h.falling_since_s[leg.index()];
        if s.force_rate_n_per_s < -c.config.slip_force_rate_n_per_s {
            let since = *falling.get_or_insert(c.time_s);
            if c.time_s - since > cfg.falling_s {
                return Some(HandOverCause::ForceFalling {
                    leg,
                    force_rate_n_per_s: s.force_rate_n_per_s,
                });
            }
        } else {
            *falling = None;
        }
    }
    if c.holder.moved_m > cfg.max_body_motion_m {
        return Some(HandOverCause::BodyMoved {
            moved_m: c.holder.moved_m,
            limit_m: cfg.max_body_motion_m,
        });
    }
    if let (Some(reference), Some(imu)) = (h.ref_attitude_rad, frame.imu) {
        let change_rad = (imu.attitude_rad - reference).abs();
        if change_rad > cfg.tilt_limit_rad {
            return Some(HandOverCause::BodyTilted {
                change_rad,
                limit_rad: cfg.tilt_limit_rad,
            });
        }
    }
    None
}

/// One step of `HandingOver`: every motor holds while the grip eases.
pub(super) fn step(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    let Some(mut h) = c.handover else {
        c.set_phase(Phase::Braced);
        return Setpoints::STOP;
    };
    let asked = c.holder.requested.map_or(0.0, |(f, _)| f);
    let verdict = check(c, &mut h, frame);
    c.handover = Some(h);
    if let Some(cause) = verdict {
        c.handover = None;
        request(c, 1.0);
        // Not a verified brace: after a reset the robot rests `Open` (legs out, held) and may
        // only be released, never drilled.
        for leg in c.legs.iter_mut() {
            leg.hard_braced = false;
        }
        c.go_fault(FaultReason::HandOverRefused {
            load_fraction: asked,
            cause,
        });
        return Setpoints::STOP;
    }
    if let Some(fault) = holder_silent(c) {
        interrupted(c);
        c.go_fault(fault);
        return Setpoints::STOP;
    }
    if !holder_caught_up(c) {
        return Setpoints::STOP;
    }
    let sp = match rebrace(c, frame) {
        Ok(sp) => sp,
        Err(fault) => {
            interrupted(c);
            c.go_fault(fault);
            return Setpoints::STOP;
        }
    };
    if !sp.is_stopped() {
        // The dwell counts only once every leg holds its force again.
        h.confirmed_s = None;
        c.handover = Some(h);
        return sp;
    }
    let since = *h.confirmed_s.get_or_insert(c.time_s);
    c.handover = Some(h);
    if c.time_s - since < c.config.handover.dwell_s {
        return Setpoints::STOP;
    }
    c.emit(EventKind::LoadStepHeld {
        load_fraction: asked,
    });
    if asked > 0.0 {
        h.confirmed_s = None;
        c.handover = Some(h);
        let next = next_step(c, asked);
        request(c, next);
        return Setpoints::STOP;
    }
    c.handover = None;
    c.emit(EventKind::BraceVerified);
    c.finish_goal(GoalOutcome::Succeeded);
    c.set_phase(Phase::Braced);
    Setpoints::STOP
}

/// Legs the last easing step unloaded push back to the hard threshold; a leg that has sagged a
/// tenth below it starts, and pushes until it holds it again (the hysteresis keeps sensor noise
/// from restarting the dwell). `Err` when a leg has no stroke left to push with.
fn rebrace(c: &mut Controller, frame: &SensorFrame) -> Result<Setpoints, FaultReason> {
    let hard = c.config.hard_threshold_n;
    let max_len = c.spec.legs.max_length_m;
    let mut sp = Setpoints::STOP;
    for leg in Leg::ALL {
        let i = leg.index();
        let s = &mut c.legs[i];
        if s.force_n < compliance::HANDOVER_REBRACE_FRACTION * hard {
            s.rebracing = true;
        } else if s.force_n >= hard {
            s.rebracing = false;
        }
        if !s.rebracing {
            continue;
        }
        if frame.leg_length_m[i] >= max_len - 1e-3 {
            return Err(FaultReason::NoContact {
                leg,
                phase: Phase::HandingOver,
            });
        }
        sp.leg_velocity_mps[i] = c.config.hard_speed_mps;
    }
    Ok(sp)
}

/// Before `Releasing` retracts a leg, the holder must grip fully again (the body would fall);
/// `true` once it does (or when no holder speaks to this robot and none is required). Where a
/// holder is required, one that fell silent or left mid-release stops the legs until it is
/// heard again or the holder time-out faults.
pub(super) fn held_for_release(c: &mut Controller) -> bool {
    if c.holder.reported.is_none() && !(c.holder_required && super::start::leg_out_or_loaded(c)) {
        return true;
    }
    request(c, 1.0);
    holder_caught_up(c)
}
