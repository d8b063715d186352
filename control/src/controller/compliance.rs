//! How far each leg may re-extend during a hand-over, from the brace's compliance model.
//!
//! As the holder eases, the body's weight moves onto the brace and the body settles by the
//! compliance of the legs and of the rock under their tips: the leg's own axial compliance
//! (`legs.stiffness_n_per_m`), the rock's normal compliance, and the tip's tangential compliance
//! (a stuck tip's bending and the rock's shear: in the simulator 1e-5 m/N by default, 5e-5 m/N in
//! the paper's scenario, far above the other two). A leg whose force the settling takes off
//! re-extends to keep it. What compliance explains is at most the load the leg takes on times the
//! sum of the three compliances; the check allows `rebrace_margin` times that, so a real
//! hand-over passes with room and only a tip that keeps moving (a slide) exceeds it.
//!
//! The load a leg takes on: the body's weight, at standard gravity (the most the section's plane
//! can carry of it), in the direction that loads that leg most, shared by the three legs as a
//! brace of equally stiff two-force members does (the least-squares balance: the pseudo-inverse
//! of the legs' directions). The controller does not know which way gravity points in the body
//! frame (no IMU on the paper's robot), so it takes the worst.

use stinger_proto::kinematics::leg_direction_body;
use stinger_proto::{Leg, RobotSpec};

use super::handover_config::HandOverConfig;

/// Standard gravity: the most of the body's weight the section's plane can carry.
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;

/// The brace's series compliance at one tip: leg, rock normal, rock tangential (m/N).
pub fn tip_compliance_m_per_n(cfg: &HandOverConfig, spec: &RobotSpec) -> f64 {
    1.0 / spec.legs.stiffness_n_per_m
        + cfg.rock_normal_compliance_m_per_n
        + cfg.rock_tangential_compliance_m_per_n
}

/// The most load each leg takes on as the body's weight moves onto the brace (N), for the side
/// angles the legs stand at: `weight * |row i of pinv(A)|`, A's columns the legs' directions.
pub fn leg_load_n(spec: &RobotSpec, side_angles_rad: [f64; 2]) -> [f64; 3] {
    let weight_n = spec.body.mass_kg * STANDARD_GRAVITY_MPS2;
    let dirs = Leg::ALL.map(|leg| leg_direction_body(leg, side_angles_rad));
    // A A^T (2x2, symmetric) and its inverse.
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for d in &dirs {
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let det = sxx * syy - sxy * sxy;
    if det.is_nan() || det.abs() <= 1e-9 {
        // Legs all along one line carry nothing across it: every leg may take the whole
        // weight times the worst amplification a brace of the spec's angles shows.
        return [weight_n * 10.0; 3];
    }
    let (ixx, ixy, iyy) = (syy / det, -sxy / det, sxx / det);
    dirs.map(|d| {
        // Row i of pinv(A) = a_i^T (A A^T)^-1.
        let rx = d.x * ixx + d.y * ixy;
        let ry = d.x * ixy + d.y * iyy;
        weight_n * rx.hypot(ry)
    })
}

/// The re-extension each leg may make over the whole hand-over before it counts as chasing a
/// moving tip: `rebrace_margin * compliance * load`, per leg (m).
pub fn allowed_rebrace_m(
    cfg: &HandOverConfig,
    spec: &RobotSpec,
    side_angles_rad: [f64; 2],
) -> [f64; 3] {
    let c = tip_compliance_m_per_n(cfg, spec);
    leg_load_n(spec, side_angles_rad).map(|load_n| cfg.rebrace_margin * c * load_n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_load_follows_the_geometry_and_balances_the_weight() {
        let spec = RobotSpec::default();
        let w = spec.body.mass_kg * STANDARD_GRAVITY_MPS2;
        let open = 75f64.to_radians();
        let load = leg_load_n(&spec, [open, open]);
        // Near-vertical side legs resist a push across the body poorly: they take the most.
        assert!(load[1] > 1.5 * w && load[2] > 1.5 * w, "{load:?}");
        assert!((load[1] - load[2]).abs() < 1e-9, "{load:?}");
        assert!(load[0] < 0.5 * w, "{load:?}");
        // Flatter side legs share a vertical load less evenly with the central leg but resist a
        // sideways one better.
        let flat = leg_load_n(&spec, [0.2, 0.2]);
        assert!(flat[1] < load[1], "{flat:?} vs {load:?}");
    }

    #[test]
    fn the_allowance_grows_with_the_rock_compliance_and_the_margin() {
        let spec = RobotSpec::default();
        let angles = [1.2, 1.1];
        let stiff = HandOverConfig {
            rock_tangential_compliance_m_per_n: 1e-5,
            ..Default::default()
        };
        let soft = HandOverConfig {
            rock_tangential_compliance_m_per_n: 5e-5,
            ..Default::default()
        };
        let wide = HandOverConfig {
            rebrace_margin: 2.0 * stiff.rebrace_margin,
            ..stiff.clone()
        };
        let (a, b, c) = (
            allowed_rebrace_m(&stiff, &spec, angles),
            allowed_rebrace_m(&soft, &spec, angles),
            allowed_rebrace_m(&wide, &spec, angles),
        );
        for i in 0..3 {
            assert!(b[i] > 3.0 * a[i], "{a:?} {b:?}");
            assert!((c[i] - 2.0 * a[i]).abs() < 1e-12, "{a:?} {c:?}");
        }
    }
}
