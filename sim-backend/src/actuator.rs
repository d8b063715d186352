//! Actuator laws: the prismatic legs and drill feed (velocity control, speed limit, stall at the
//! rated force, never back-driven) and the worm-geared rotary joints (position control, speed
//! limit, torque limit, self-locking).

/// Gain of the joints' position loop: the speed asked per radian of error.
pub(crate) const JOINT_GAIN_PER_S: f64 = 6.0;
/// Slowest speed the joints' position loop asks for, so a joint reaches its target exactly.
pub(crate) const MIN_JOINT_SPEED_RAD_S: f64 = 0.02;

/// One step of a velocity-controlled prismatic actuator.
///
/// Returns the new length and whether an extension was refused. Not commanded, the actuator
/// holds its length under any load (its screw is not back-drivable). Commanded to extend, it
/// pushes at most `rated_n`: it extends only as far as keeps its push (`force_n`, last step's,
/// plus its trend) within the rating, and when the rest of the closed chain loads it past the
/// rating its overload clutch gives way, at most at its top speed, until the push is back at
/// the rating.
#[allow(clippy::too_many_arguments)]
pub(crate) fn prismatic_step(
    length_m: f64,
    cmd_mps: f64,
    max_speed_mps: f64,
    range_m: (f64, f64),
    force_n: f64,
    rated_n: f64,
    stiffness_n_per_m: f64,
    dt_s: f64,
) -> (f64, bool) {
    let v = cmd_mps.clamp(-max_speed_mps, max_speed_mps);
    let mut dl = v * dt_s;
    let mut stalled = false;
    if dl > 0.0 {
        let room = (rated_n - force_n) / stiffness_n_per_m;
        if dl > room {
            dl = room.max(-max_speed_mps * dt_s);
            stalled = true;
        }
    }
    let new = (length_m + dl).clamp(range_m.0, range_m.1);
    (new, stalled)
}

/// One step of a position-controlled, self-locking worm-geared joint.
///
/// `target` `None` means the motor is off: the worm gear holds whatever the load. A driven joint
/// moves only if the load torque against its motion is within `torque_limit_nm`
/// (T_out = T_in * R * eta). Returns the new angle and whether the joint stalled.
pub(crate) fn worm_joint_step(
    angle_rad: f64,
    target: Option<f64>,
    max_speed_rad_s: f64,
    range_rad: (f64, f64),
    load_torque_nm: f64,
    torque_limit_nm: f64,
    dt_s: f64,
) -> (f64, f64, bool) {
    let Some(target) = target else {
        return (angle_rad, 0.0, false);
    };
    let target = target.clamp(range_rad.0, range_rad.1);
    let err = target - angle_rad;
    // Proportional near the target, with a creep speed so it arrives (and then rests) exactly.
    let w = (JOINT_GAIN_PER_S * err).clamp(-max_speed_rad_s, max_speed_rad_s);
    let w = if w.abs() < MIN_JOINT_SPEED_RAD_S {
        MIN_JOINT_SPEED_RAD_S.copysign(err)
    } else {
        w
    };
    if err == 0.0 {
        return (angle_rad, 0.0, false);
    }
    if w * load_torque_nm < 0.0 && load_torque_nm.abs() > torque_limit_nm {
        return (angle_rad, 0.0, true);
    }
    let new = if (w * dt_s).abs() >= err.abs() {
        target
    } else {
        (angle_rad + w * dt_s).clamp(range_rad.0, range_rad.1)
    };
    (new, (new - angle_rad) / dt_s, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prismatic_stalls_at_rating_and_is_not_back_driven() {
        let r = (0.625, 1.125);
        let (l, s) = prismatic_step(0.8, 0.05, 0.05, r, 996.0, 1000.0, 1.0e5, 1e-3);
        assert!(s && (l - 0.80004).abs() < 1e-12, "only 4 N of room: {l}");
        let (l, s) = prismatic_step(0.8, 0.05, 0.05, r, 1002.0, 1000.0, 1.0e5, 1e-3);
        assert!(
            s && (l - 0.79998).abs() < 1e-12,
            "overloaded while pushing: gives way"
        );
        let (l, _) = prismatic_step(0.8, 0.05, 0.05, r, 9000.0, 1000.0, 1.0e5, 1e-3);
        assert!(
            (l - 0.79995).abs() < 1e-12,
            "gives way at most at top speed"
        );
        let (l, _) = prismatic_step(0.8, 0.0, 0.05, r, 5000.0, 1000.0, 1.0e5, 1e-3);
        assert_eq!(l, 0.8, "not back-driven");
        let (l, s) = prismatic_step(0.8, -1.0, 0.05, r, 2000.0, 1000.0, 1.0e5, 1e-3);
        assert!(
            !s && (l - 0.79995).abs() < 1e-12,
            "retracts at the speed limit"
        );
    }

    #[test]
    fn worm_joint_holds_and_stalls_against_excess_torque() {
        let r = (-1.57, 1.57);
        assert_eq!(worm_joint_step(0.3, None, 0.8, r, 1.0e4, 53.0, 1e-3).0, 0.3);
        let (a, _, s) = worm_joint_step(0.3, Some(1.0), 0.8, r, -60.0, 53.0, 1e-3);
        assert!(s && a == 0.3);
        let (a, _, s) = worm_joint_step(0.3, Some(1.0), 0.8, r, 60.0, 53.0, 1e-3);
        assert!(
            !s && (a - 0.3008).abs() < 1e-12,
            "an aiding load does not speed it up"
        );
    }
}
