//! Where the controller starts, and what the robot's firmware says about itself: the first
//! frame decides the starting phase (never `stowed` while a leg is out), and a firmware that
//! stopped its motors by itself while the controller commands motion is a fault.

use stinger_proto::mission::{EventKind, FaultReason, FirmwareBit, Phase};
use stinger_proto::{Leg, SensorFrame};

use super::Controller;

/// How far past its shortest a leg may stand and still count as retracted.
const LEG_IN_MARGIN_M: f64 = 0.01;

/// Whether a leg is out (longer than stowed) or loaded (pressing on rock) in the latest frame.
pub(super) fn leg_out_or_loaded(c: &Controller) -> bool {
    let Some(f) = c.last_frame.as_ref() else {
        return false;
    };
    let out = f
        .leg_length_m
        .iter()
        .any(|l| *l > c.spec.legs.min_length_m + LEG_IN_MARGIN_M);
    let loaded = c
        .legs
        .iter()
        .any(|l| l.force_n > c.config.contact_threshold_n);
    out || loaded
}

/// The side legs stand at the targets the next brace opens them to.
pub(super) fn sides_open(c: &Controller) -> bool {
    c.last_frame.is_some_and(|f| {
        f.side_angle_rad
            .iter()
            .zip(c.side_targets_rad)
            .all(|(a, t)| (a - t).abs() <= c.config.angle_tolerance_rad)
    })
}

/// On the first frame of a fresh controller with no goal: all three legs at their hard-brace
/// force is `Braced` (drill and release work); any leg out or loaded is `Held`; otherwise the
/// usual rest phase. Returns true when it chose a phase.
pub(super) fn from_sensed_state(c: &mut Controller, frame: &SensorFrame) -> bool {
    if c.phase != Phase::Stowed || c.goal.is_some() {
        return false;
    }
    let cfg = &c.config;
    let hard = frame.leg_force_n.iter().all(|f| *f >= cfg.hard_threshold_n);
    let loaded = frame
        .leg_force_n
        .iter()
        .any(|f| *f > cfg.contact_threshold_n);
    let out = frame
        .leg_length_m
        .iter()
        .any(|l| *l > c.spec.legs.min_length_m + LEG_IN_MARGIN_M);
    for leg in Leg::ALL {
        let i = leg.index();
        let s = &mut c.legs[i];
        s.contact = frame.leg_force_n[i] > cfg.contact_threshold_n;
        s.hard_braced = hard;
        s.held_length_m = hard.then_some(frame.leg_length_m[i]);
    }
    let phase = if hard {
        Phase::Braced
    } else if loaded || out {
        Phase::Held
    } else {
        c.rest_phase()
    };
    if phase != Phase::Stowed {
        tracing::info!(
            "started from the sensed state: {phase} (legs {:?} m, {:?} N)",
            frame.leg_length_m,
            frame.leg_force_n
        );
        for leg in Leg::ALL {
            if c.legs[leg.index()].contact {
                c.emit(EventKind::LegContact {
                    leg,
                    force_n: frame.leg_force_n[leg.index()],
                });
            }
        }
    }
    c.set_phase(phase);
    phase != Phase::Stowed
}

/// How long the firmware's watchdog bit may stay set while moving: one late command (a
/// stalled loop on a loaded machine) trips it and the next setpoints clear it; a watchdog that
/// stays tripped means the commands do not get through.
const WATCHDOG_GRACE_S: f64 = 0.1;

/// The firmware's own stop bits, while the controller commands motion. At rest and in the safe
/// phases they are expected (a watchdog that tripped while no agent ran, the e-stop latch the
/// controller itself set).
pub(super) fn firmware_fault(
    c: &mut Controller,
    frame: &SensorFrame,
    time_s: f64,
) -> Option<FaultReason> {
    let fw = frame.firmware;
    c.watchdog_since_s = if fw.watchdog_tripped {
        Some(c.watchdog_since_s.unwrap_or(time_s))
    } else {
        None
    };
    if !c.phase.is_moving() {
        return None;
    }
    let watchdog_held = c
        .watchdog_since_s
        .is_some_and(|since| time_s - since >= WATCHDOG_GRACE_S);
    let bit = if fw.estop_latched {
        FirmwareBit::Estop
    } else if fw.motors_disabled {
        FirmwareBit::MotorsDisabled
    } else if watchdog_held {
        tracing::warn!("the firmware's watchdog stays tripped while moving");
        FirmwareBit::Watchdog
    } else {
        if fw.watchdog_tripped {
            tracing::warn!("the firmware's watchdog tripped (a late command)");
        }
        return None;
    };
    Some(FaultReason::Firmware {
        bit,
        phase: c.phase,
    })
}

/// Whether a firmware fault's cause is still there in the latest frame. The e-stop latch and
/// the watchdog are cleared by the reset itself (the stepper sends `ClearEStop`, the next
/// setpoints feed the watchdog); disabled drivers must come back first.
pub(super) fn firmware_bit_set(frame: &SensorFrame, bit: FirmwareBit) -> bool {
    let fw = frame.firmware;
    match bit {
        FirmwareBit::Estop | FirmwareBit::Watchdog => false,
        FirmwareBit::MotorsDisabled => fw.motors_disabled,
    }
}
