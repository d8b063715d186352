//! Contact loss and slip, watched in every bracing phase (initial bracing once a leg touched,
//! the settle dwell, hard bracing, braced, drilling): a leg whose force falls below
//! `contact_lost_n`, a force collapsing faster than `slip_force_rate_n_per_s`, a stopped leg
//! whose length creeps, and an extending leg whose force does not rise (its tip slides along the
//! rock instead of pressing on it). Also the overload fault outside drilling.
//!
//! Detection times, with the paper's filter (3 ms): a leg whose contact drops to nothing is seen
//! in about 5 ms (in the settle dwell, when it falls within `collapse_window_s`) (the filtered force crossing `contact_lost_n`); a leg still pushing
//! that loses its force is given `reseat_m` of extension to find the rock again (1.5 s at the
//! hard-bracing speed: the holder letting go settles the body by under a millimetre); a slide
//! within `slip_slide_m` of extension with no force rise (2 s at the hard-bracing speed).

use stinger_proto::mission::{FaultReason, Phase};
use stinger_proto::{Leg, SensorFrame, Setpoints};

use super::Controller;

/// A contact must have held this long for its sudden loss to count as a collapse in the settle
/// dwell (a free body bounces off a first touch within a few milliseconds).
const COLLAPSE_HELD_S: f64 = 0.1;

/// Whether `leg` must hold its contact in the current phase.
fn watched(c: &Controller) -> bool {
    match c.phase {
        // Until every leg touched the body may be free (a yielding holder): a touched leg's
        // force relaxes as the body drifts and is taken up again in the settle dwell.
        Phase::InitialBracing => c.all_contact_s.is_some(),
        Phase::HardBracing | Phase::HandingOver | Phase::Braced => true,
        p => {
            matches!(
                p,
                Phase::DrillAligning
                    | Phase::DrillApproaching
                    | Phase::Drilling
                    | Phase::DrillRetracting
            )
        }
    }
}

/// Overload, contact loss and slip of the legs that should hold; the first found.
pub(super) fn check(c: &Controller, frame: &SensorFrame) -> Option<FaultReason> {
    let phase = c.phase;
    let drilling = matches!(
        phase,
        Phase::DrillAligning | Phase::DrillApproaching | Phase::Drilling | Phase::DrillRetracting
    );
    for leg in Leg::ALL {
        let i = leg.index();
        let s = &c.legs[i];
        let raw = frame.leg_force_n[i];
        // While drilling an overload halts the drill instead (see `drilling::step`).
        if !drilling && raw > c.config.safety_limit_n {
            return Some(FaultReason::Overload {
                leg,
                phase,
                force_n: raw,
            });
        }
        if !watched(c) {
            continue;
        }
        // A leg still pushing may re-seat within `reseat_m` (its partners' push or the holder
        // letting go shifts the body by a fraction of a millimetre); a stopped leg may not.
        let extended_m = s
            .slide_ref
            .map_or(0.0, |(len, _)| frame.leg_length_m[i] - len);
        // Only hard bracing re-seats (the holder letting go settles the body by a fraction
        // of a millimetre); a leg re-bracing at the slow drilling speed has no such excuse.
        let pushing = phase == Phase::HardBracing && c.last_setpoints.leg_velocity_mps[i] > 0.0;
        let low = s.force_n < c.config.contact_lost_n;
        // A contact held for a while whose force falls to nothing within the collapse window is
        // rock giving way; a first touch that bounces off a free body is not.
        let collapsed = low
            && match (s.contact_since_s, s.in_contact_s) {
                (Some(since), Some(last)) => {
                    c.time_s - last <= c.config.collapse_window_s && last - since >= COLLAPSE_HELD_S
                }
                _ => false,
            };
        let lost = match phase {
            // In the settle dwell a relaxed leg is taken up again by design.
            Phase::InitialBracing => collapsed,
            _ if pushing => low && extended_m > c.config.reseat_m,
            _ => low,
        };
        if lost {
            return Some(FaultReason::ContactLost {
                leg,
                phase,
                force_n: s.force_n,
            });
        }
        // Retracting the drill (and giving the preload back) unloads legs fast by design; in a
        // hand-over each easing step moves load between holder and legs in a moment, and the
        // hand-over's own check tells a settling force from a sliding tip (a fall that goes on).
        let falling_fast = !matches!(phase, Phase::DrillRetracting | Phase::HandingOver)
            && s.force_rate_n_per_s < -c.config.slip_force_rate_n_per_s;
        let creep_m = s
            .held_length_m
            .map_or(0.0, |held| frame.leg_length_m[i] - held);
        let slide_m = extended_m;
        if falling_fast || creep_m.abs() > c.config.slip_creep_m || slide_m > c.config.slip_slide_m
        {
            return Some(FaultReason::LegSlipping {
                leg,
                phase,
                force_rate_n_per_s: s.force_rate_n_per_s,
                creep_m: if slide_m > c.config.slip_slide_m {
                    slide_m
                } else {
                    creep_m
                },
            });
        }
    }
    None
}

/// After the phase logic: remember where each stopped leg stands (creep under load shows as
/// slip) and, for each leg extending in contact, where its force last rose (an extension with
/// no rise shows as a slide).
pub(super) fn track(c: &mut Controller, frame: &SensorFrame, setpoints: &Setpoints) {
    let rise_n = c.config.slip_slide_rise_n;
    let watching = watched(c);
    for (i, leg) in c.legs.iter_mut().enumerate() {
        let v = setpoints.leg_velocity_mps[i];
        if v != 0.0 {
            leg.held_length_m = None;
        } else if leg.hard_braced && leg.held_length_m.is_none() {
            leg.held_length_m = Some(frame.leg_length_m[i]);
        }
        let pushing = v > 0.0 && watching;
        if leg.force_n >= c.config.contact_threshold_n {
            leg.in_contact_s = Some(c.time_s);
            leg.contact_since_s.get_or_insert(c.time_s);
        } else if leg.force_n < c.config.contact_lost_n {
            leg.contact_since_s = None;
        }
        leg.slide_ref = match leg.slide_ref {
            Some((_, f)) if pushing && leg.force_n < f + rise_n => leg.slide_ref,
            _ if pushing => Some((frame.leg_length_m[i], leg.force_n)),
            _ => None,
        };
    }
}
