//! What each phase commands and when it ends: the paper's four-phase policy (opening, initial
//! bracing, hard bracing, drilling) plus release and abort. Also the phase-aware checks: limit
//! switches and time-outs (contact loss and slip: `contact_watch`; the drill: `drilling`).

use stinger_proto::mission::{EventKind, FaultReason, GoalOutcome, LimitEnd, Phase};
use stinger_proto::{Leg, SensorFrame, Setpoints, Side};

use super::{contact_watch, drilling, Controller, LegState};

/// Start initial bracing: forget earlier contacts, every leg extends.
pub(super) fn start_bracing(c: &mut Controller) {
    for leg in c.legs.iter_mut() {
        *leg = LegState {
            force_n: leg.force_n,
            force_rate_n_per_s: leg.force_rate_n_per_s,
            ..LegState::default()
        };
    }
    c.all_contact_s = None;
    // A new brace: its first hole sets the preload the holes come back to.
    c.brace_preload_n = None;
    c.set_phase(Phase::InitialBracing);
}

/// A limit switch is expected only while the joint sits near that end, and only in the phases
/// where the side legs may be folded (a braced robot's joints never move).
fn check_limits(c: &Controller, frame: &SensorFrame) -> Option<FaultReason> {
    let may_be_folded = matches!(
        c.phase,
        Phase::Stowed
            | Phase::Held
            | Phase::Opening
            | Phase::Open
            | Phase::Releasing
            | Phase::Aborting
    );
    let sj = &c.spec.side_joints;
    let window = 2.0 * c.config.limit_margin_rad;
    for side in Side::ALL {
        let i = side.index();
        let angle = frame.side_angle_rad[i];
        for (pressed, end, limit) in [
            (frame.side_limit_min[i], LimitEnd::Min, sj.min_angle_rad),
            (frame.side_limit_max[i], LimitEnd::Max, sj.max_angle_rad),
        ] {
            if pressed && !(may_be_folded && (angle - limit).abs() <= window) {
                return Some(FaultReason::UnexpectedLimit {
                    side,
                    end,
                    phase: c.phase,
                });
            }
        }
    }
    None
}

/// One step of the current phase.
pub(super) fn step(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    let fault = check_limits(c, frame)
        .or_else(|| contact_watch::check(c, frame))
        .or_else(|| {
            c.config
                .timeout_s(&c.spec, c.phase)
                .filter(|limit| c.time_s - c.phase_start_s > *limit)
                .map(|limit_s| FaultReason::Timeout {
                    phase: c.phase,
                    limit_s,
                })
        });
    if let Some(reason) = fault {
        c.go_fault(reason);
        return Setpoints::STOP;
    }
    let setpoints = match c.phase {
        Phase::Opening => step_opening(c, frame),
        Phase::InitialBracing => step_initial_bracing(c, frame),
        Phase::HardBracing => step_hard_bracing(c, frame),
        Phase::HandingOver => super::handover::step(c, frame),
        Phase::DrillAligning | Phase::DrillApproaching | Phase::Drilling => {
            drilling::step(c, frame)
        }
        Phase::DrillRetracting | Phase::Aborting => drilling::step_retract(c, frame),
        Phase::Releasing => step_releasing(c, frame),
        Phase::Stowed | Phase::Held | Phase::Open | Phase::Braced | Phase::EStop | Phase::Fault => {
            Setpoints::STOP
        }
    };
    contact_watch::track(c, frame, &setpoints);
    setpoints
}

fn sides_at(c: &Controller, frame: &SensorFrame, targets: [f64; 2]) -> bool {
    Side::ALL.iter().all(|s| {
        (frame.side_angle_rad[s.index()] - targets[s.index()]).abs() <= c.config.angle_tolerance_rad
    })
}

fn step_opening(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    let targets = c.side_targets_rad;
    // A side leg that meets rock while swinging would be driven into it by the worm gear.
    for side in Side::ALL {
        let i = side.index();
        let force_n = c.legs[side.leg().index()].force_n;
        let err = (targets[i] - frame.side_angle_rad[i]).abs();
        let best = c.opening_best_err_rad[i].get_or_insert((err, c.time_s));
        if err < best.0 - 0.01 {
            *best = (err, c.time_s);
        }
        let stuck = err > c.config.angle_tolerance_rad && c.time_s - best.1 > 1.0;
        if force_n > c.config.contact_threshold_n || stuck {
            c.go_fault(FaultReason::SideBlocked {
                side,
                angle_rad: frame.side_angle_rad[i],
                force_n,
                phase: Phase::Opening,
            });
            return Setpoints::STOP;
        }
    }
    if sides_at(c, frame, targets) {
        let bracing = c
            .goal
            .is_some_and(|g| g.verb == stinger_proto::mission::Verb::Brace);
        if bracing {
            start_bracing(c);
        } else {
            c.finish_goal(GoalOutcome::Succeeded);
            c.set_phase(Phase::Open);
        }
        return Setpoints::STOP;
    }
    Setpoints {
        side_angle_target_rad: targets.map(Some),
        ..Setpoints::STOP
    }
}

fn step_initial_bracing(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    let mut sp = Setpoints::STOP;
    let max_len = c.spec.legs.max_length_m;
    let settling = c.all_contact_s.is_some();
    let lags = c.force_lag_s > 0.0;
    // Whether a leg still wants to move (paced creeps rest between moves).
    let mut moving = false;
    for leg in Leg::ALL {
        let i = leg.index();
        let force_n = c.legs[i].force_n;
        let above = force_n > c.config.contact_threshold_n;
        if !c.legs[i].contact && above {
            c.legs[i].contact = true;
            c.legs[i].touched_at_s = Some(c.time_s);
            c.emit(EventKind::LegContact { leg, force_n });
        }
        // A lagging force reading stops a leg late, past the contact band: until every leg
        // touched (each leg's force is then its own), a touched leg above the band eases back.
        let band_n = c.config.contact_threshold_n * (1.0 + c.config.contact_band);

        if lags && !settling && c.legs[i].contact && force_n > band_n {
            moving = true;
            sp.leg_velocity_mps[i] = lag_paced(c, i, -c.config.rebrace_speed_mps);
            continue;
        }
        // Before every leg touches, a leg that touched stays stopped. While the body settles,
        // a leg whose force relaxed below the threshold creeps on at the hard-bracing speed
        // (in paced steps when the readings lag).
        let extend = if settling { !above } else { !c.legs[i].contact };
        if !extend {
            continue;
        }
        if settling && lags && !earlier_touches_hold(c, i) {
            // Waits its turn (see `earlier_touches_hold`).
            moving = true;
            continue;
        }
        if frame.leg_length_m[i] >= max_len - 1e-3 {
            c.go_fault(FaultReason::NoContact {
                leg,
                phase: Phase::InitialBracing,
            });
            return Setpoints::STOP;
        }
        moving = true;
        sp.leg_velocity_mps[i] = match (settling, lags) {
            // Off the rock a step may be larger: one step's force stays far below the band.
            (true, true) if force_n < c.config.contact_lost_n => {
                lag_paced(c, i, c.config.hard_speed_mps)
            }
            (true, true) => {
                let speed_mps = near_band_speed(c, force_n);
                lag_paced(c, i, speed_mps)
            }
            (true, false) => c.config.hard_speed_mps,
            (false, _) => c.config.contact_speed_mps,
        };
    }
    if c.legs.iter().all(|l| l.contact) {
        if moving && !settling && lags {
            // The last leg to touch still eases back: the body settles once it is in the band.
            return sp;
        }
        if moving {
            // A leg still moves: the settle dwell restarts once all are still.
            c.all_contact_s = Some(c.time_s);
        }
        let since = *c.all_contact_s.get_or_insert(c.time_s);
        if c.time_s - since >= c.config.settle_s {
            c.set_phase(Phase::HardBracing);
            return Setpoints::STOP;
        }
    }
    sp
}

/// On lagging readings the legs' contacts are restored in the order they first touched: leg
/// `i` creeps only once every leg that touched before it is back at the contact force. A leg
/// that settles later then loads the earlier ones through the body, as when they first
/// touched one after another (the paper's 20/10/10 N: the central leg touches first, and the
/// side legs' contact doubles its force); legs creeping together would share that load by
/// whichever reached its threshold first.
fn earlier_touches_hold(c: &Controller, i: usize) -> bool {
    let Some(mine) = c.legs[i].touched_at_s else {
        return true;
    };
    c.legs.iter().all(|l| match l.touched_at_s {
        Some(t) if t < mine => l.force_n > c.config.contact_threshold_n,
        _ => true,
    })
}

/// The settle's creep speed on a lagging sensor for a leg at `force_n` below the contact
/// threshold: the re-brace speed from `contact_lost_n` up, slowing in proportion to what is
/// left to the threshold within four bands' widths of it, to half (a slower step is lost in a
/// firmware's duty resolution: 0.25 mm/s is 4 of the Mega's 799 duty steps). One paced step's
/// force is then a fraction of the band where it lands, so the partner legs' push on the body
/// (which adds to each step) does not carry a side leg past the band.
fn near_band_speed(c: &Controller, force_n: f64) -> f64 {
    let threshold = c.config.contact_threshold_n;
    let band_n = threshold * c.config.contact_band;
    let left_n = (threshold - force_n).max(0.0);
    let share = (left_n / (4.0 * band_n)).clamp(0.5, 1.0);
    c.config.rebrace_speed_mps * share
}

/// A force-seeking creep on a lagging sensor: one control step of motion, then a rest as long
/// as the lag, so each decision sees the force the last move made (the overshoot is then one
/// step's worth, whatever the rock's stiffness).
fn lag_paced(c: &mut Controller, i: usize, velocity_mps: f64) -> f64 {
    match c.legs[i].creep_rest_until_s {
        Some(t) if c.time_s < t => 0.0,
        _ => {
            c.legs[i].creep_rest_until_s = Some(c.time_s + c.force_lag_s);
            velocity_mps
        }
    }
}

fn step_hard_bracing(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    let mut sp = Setpoints::STOP;
    let max_len = c.spec.legs.max_length_m;
    for leg in Leg::ALL {
        let i = leg.index();
        let s = c.legs[i];
        // A hard-braced leg stays stopped even when its partners push it further: that is how
        // the central leg ends at about twice the side legs' force.
        if s.hard_braced {
            continue;
        }
        if s.force_n > c.config.hard_threshold_n {
            // Hold still while the force proves it stays up for the sustain time.
            let since = *c.legs[i].above_hard_since_s.get_or_insert(c.time_s);
            if c.time_s - since >= c.config.hard_sustain_s {
                c.legs[i].hard_braced = true;
                c.emit(EventKind::LegHardBraced {
                    leg,
                    force_n: s.force_n,
                });
            }
        } else {
            c.legs[i].above_hard_since_s = None;
            if frame.leg_length_m[i] >= max_len - 1e-3 {
                c.go_fault(FaultReason::NoContact {
                    leg,
                    phase: Phase::HardBracing,
                });
                return Setpoints::STOP;
            }
            sp.leg_velocity_mps[i] = c.config.hard_speed_mps;
        }
    }
    if c.legs.iter().all(|l| l.hard_braced) {
        if super::handover::due(c) {
            super::handover::start(c, frame);
            return Setpoints::STOP;
        }
        c.finish_goal(GoalOutcome::Succeeded);
        c.set_phase(Phase::Braced);
    }
    sp
}

fn step_releasing(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    // Nothing retracts until the holder grips the body again: it would fall.
    if !super::handover::held_for_release(c) {
        if let Some(fault) = super::handover::holder_silent(c) {
            c.go_fault(fault);
        }
        return Setpoints::STOP;
    }
    // The legs lose their contacts on purpose here.
    for leg in c.legs.iter_mut() {
        leg.contact = false;
        leg.hard_braced = false;
        leg.rebracing = false;
        leg.in_contact_s = None;
        leg.contact_since_s = None;
    }
    let min_len = c.spec.legs.min_length_m;
    let mut sp = Setpoints::STOP;
    let mut legs_in = true;
    for i in 0..3 {
        if frame.leg_length_m[i] > min_len + 2e-3 {
            sp.leg_velocity_mps[i] = -c.config.release_speed_mps;
            legs_in = false;
        }
    }
    if frame.drill.extension_m > c.config.drill_home_m {
        sp.drill_velocity_mps = -c.config.drill_retract_speed_mps;
        legs_in = false;
    }
    if !legs_in {
        return sp;
    }
    let stow = [c.config.stow_angle_rad; 2];
    if sides_at(c, frame, stow) {
        c.finish_goal(GoalOutcome::Succeeded);
        c.set_phase(Phase::Stowed);
        return Setpoints::STOP;
    }
    Setpoints {
        side_angle_target_rad: stow.map(Some),
        ..Setpoints::STOP
    }
}
