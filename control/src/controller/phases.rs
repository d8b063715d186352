//! What each phase commands and when it ends: the paper's four-phase policy (opening, initial
//! bracing, hard bracing, drilling) plus release and abort. Also the phase-aware checks: limit
//! switches, time-outs, overload, contact loss and leg slip.

use stinger_proto::mission::{EventKind, FaultReason, GoalOutcome, LimitEnd, Phase, SafetyHalt};
use stinger_proto::{Leg, SensorFrame, Setpoints, Side};

use super::{Controller, LegState};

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
    c.set_phase(Phase::InitialBracing);
}

fn timeout_s(c: &Controller, phase: Phase) -> Option<f64> {
    let t = &c.config.timeouts;
    Some(match phase {
        Phase::Opening => t.opening_s,
        Phase::InitialBracing => t.initial_bracing_s,
        Phase::HardBracing => t.hard_bracing_s,
        Phase::DrillAligning => t.drill_aligning_s,
        Phase::DrillApproaching => t.drill_approaching_s,
        Phase::Drilling => t.drilling_s,
        Phase::DrillRetracting => t.drill_retracting_s,
        Phase::Releasing => t.releasing_s,
        Phase::Aborting => t.aborting_s,
        _ => return None,
    })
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

/// Overload, contact loss and slip of legs that should be braced.
fn check_braced_legs(c: &Controller, frame: &SensorFrame) -> Option<FaultReason> {
    let phase = c.phase;
    let drilling = matches!(
        phase,
        Phase::DrillAligning | Phase::DrillApproaching | Phase::Drilling | Phase::DrillRetracting
    );
    for leg in Leg::ALL {
        let i = leg.index();
        let s = &c.legs[i];
        let raw = frame.leg_force_n[i];
        // While drilling an overload halts the drill instead (see `step_drilling`).
        if !drilling && raw > c.config.safety_limit_n {
            return Some(FaultReason::Overload {
                leg,
                phase,
                force_n: raw,
            });
        }
        // In hard bracing a leg that is still pushing recovers a sag by itself (the deployment
        // robot letting go shifts the body's weight); only hard-braced legs must hold.
        let watched = match phase {
            Phase::HardBracing => s.hard_braced,
            Phase::Braced => true,
            _ => drilling,
        };
        if !watched {
            continue;
        }
        if s.force_n < c.config.contact_lost_n {
            return Some(FaultReason::ContactLost {
                leg,
                phase,
                force_n: s.force_n,
            });
        }
        // Retracting the drill unloads the legs fast by design: not a slip.
        let falling_fast = phase != Phase::DrillRetracting
            && s.force_rate_n_per_s < -c.config.slip_force_rate_n_per_s;
        let creep_m = s
            .held_length_m
            .map_or(0.0, |held| frame.leg_length_m[i] - held);
        if falling_fast || creep_m.abs() > c.config.slip_creep_m {
            return Some(FaultReason::LegSlipping {
                leg,
                phase,
                force_rate_n_per_s: s.force_rate_n_per_s,
                creep_m,
            });
        }
    }
    None
}

/// One step of the current phase.
pub(super) fn step(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    let fault = check_limits(c, frame)
        .or_else(|| check_braced_legs(c, frame))
        .or_else(|| {
            timeout_s(c, c.phase)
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
        Phase::DrillAligning | Phase::DrillApproaching | Phase::Drilling => step_drilling(c, frame),
        Phase::DrillRetracting | Phase::Aborting => step_retract_drill(c, frame),
        Phase::Releasing => step_releasing(c, frame),
        Phase::Stowed | Phase::Held | Phase::Open | Phase::Braced | Phase::EStop | Phase::Fault => {
            Setpoints::STOP
        }
    };
    // Remember where each stopped leg stands, so creep under load shows as slip.
    for (i, leg) in c.legs.iter_mut().enumerate() {
        if setpoints.leg_velocity_mps[i] != 0.0 {
            leg.held_length_m = None;
        } else if leg.hard_braced && leg.held_length_m.is_none() {
            leg.held_length_m = Some(frame.leg_length_m[i]);
        }
    }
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
    for leg in Leg::ALL {
        let i = leg.index();
        let force_n = c.legs[i].force_n;
        let above = force_n > c.config.contact_threshold_n;
        if !c.legs[i].contact && above {
            c.legs[i].contact = true;
            c.emit(EventKind::LegContact { leg, force_n });
        }
        // Before every leg touches, a leg that touched stays stopped. While the body settles,
        // a leg whose force relaxed below the threshold creeps on at the hard-bracing speed.
        let extend = if settling { !above } else { !c.legs[i].contact };
        if !extend {
            continue;
        }
        if frame.leg_length_m[i] >= max_len - 1e-3 {
            c.go_fault(FaultReason::NoContact {
                leg,
                phase: Phase::InitialBracing,
            });
            return Setpoints::STOP;
        }
        sp.leg_velocity_mps[i] = if settling {
            c.config.hard_speed_mps
        } else {
            c.config.contact_speed_mps
        };
    }
    if c.legs.iter().all(|l| l.contact) {
        if !sp.is_stopped() {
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
        c.finish_goal(GoalOutcome::Succeeded);
        c.set_phase(Phase::Braced);
    }
    sp
}

/// While the drill pushes the body back onto the central leg, the side legs unload: a side leg
/// that sags below the hard threshold re-extends slowly until it holds it again, so the robot
/// stays braced, but never towards the safety limit.
fn rebrace_side_legs(c: &mut Controller, frame: &SensorFrame, sp: &mut Setpoints) {
    let hard = c.config.hard_threshold_n;
    for leg in [Leg::Left, Leg::Right] {
        let i = leg.index();
        let s = &mut c.legs[i];
        if s.force_n < hard {
            s.rebracing = true;
        } else if s.force_n > 1.1 * hard {
            s.rebracing = false;
        }
        let room = frame.leg_length_m[i] < c.spec.legs.max_length_m - 1e-3;
        let safe = frame
            .leg_force_n
            .iter()
            .all(|f| *f < 0.9 * c.config.safety_limit_n);
        if s.rebracing && room && safe {
            sp.leg_velocity_mps[i] = c.config.rebrace_speed_mps;
        }
    }
}

fn step_drilling(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    let Some(args) = c.goal.and_then(|g| g.drill) else {
        // A drilling phase without a drill goal cannot happen; stop the drill safely.
        c.set_phase(Phase::DrillRetracting);
        return Setpoints::STOP;
    };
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
        let halt = SafetyHalt::LegOverload {
            leg,
            force_n: frame.leg_force_n[leg.index()],
        };
        c.halt = Some(halt);
        c.emit(EventKind::SafetyHalt { halt });
        c.set_phase(Phase::DrillRetracting);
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
        _ => {
            if frame.drill.depth_m >= args.depth_m {
                c.emit(EventKind::DrillDepthReached {
                    depth_m: frame.drill.depth_m,
                });
                c.set_phase(Phase::DrillRetracting);
                return sp;
            }
            // Feed to hold a thrust target that ramps up to the requested thrust; never pull
            // back while the bit cuts.
            let ramp_s = c.time_s - c.bit_contact_s.unwrap_or(c.time_s);
            let target = (c.config.bit_contact_n + c.config.drill_thrust_rate_n_per_s * ramp_s)
                .min(args.thrust_n);
            let v = c.config.drill_feed_gain_mps_per_n * (target - c.bit_force_n);
            sp.drill_velocity_mps = v.clamp(0.0, c.config.drill_feed_max_mps);
            sp.drill_spin = c.phase.is_braced_family();
        }
    }
    sp
}

fn step_retract_drill(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    if frame.drill.extension_m > c.config.drill_home_m {
        return Setpoints {
            drill_velocity_mps: -c.config.drill_retract_speed_mps,
            ..Setpoints::STOP
        };
    }
    if c.phase == Phase::DrillRetracting {
        let outcome = match c.halt.take() {
            Some(halt) => GoalOutcome::Halted { halt },
            None => GoalOutcome::Succeeded,
        };
        c.finish_goal(outcome);
        c.set_phase(Phase::Braced);
    } else {
        let rest = c.rest_phase();
        c.set_phase(rest);
    }
    Setpoints::STOP
}

fn step_releasing(c: &mut Controller, frame: &SensorFrame) -> Setpoints {
    // The legs lose their contacts on purpose here.
    for leg in c.legs.iter_mut() {
        leg.contact = false;
        leg.hard_braced = false;
        leg.rebracing = false;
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
