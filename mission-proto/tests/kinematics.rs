//! Forward then inverse kinematics round-trips, with and without hip offsets.

use proptest::prelude::*;
use stinger_proto::kinematics::{forward, inverse};
use stinger_proto::{BodyPose, RobotSpec};

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

fn spec_with_hips(hips: [[f64; 2]; 3]) -> RobotSpec {
    let mut spec = RobotSpec::default();
    spec.hip_offsets_m.central = hips[0];
    spec.hip_offsets_m.left = hips[1];
    spec.hip_offsets_m.right = hips[2];
    spec
}

proptest! {
    #[test]
    fn forward_then_inverse_recovers_the_joints(
        x in -1.0f64..1.0, y in -1.0f64..1.0, yaw in -3.0f64..3.0,
        tl in -1.5f64..1.5, tr in -1.5f64..1.5,
        lc in 0.63f64..1.12, ll in 0.63f64..1.12, lr in 0.63f64..1.12,
        hx in -0.1f64..0.1, hy in -0.1f64..0.1, offsets in any::<bool>(),
    ) {
        let hips = if offsets { [[hx, hy], [-0.08, hy], [0.08, -hx]] } else { [[0.0; 2]; 3] };
        let spec = spec_with_hips(hips);
        let pose = BodyPose { x_m: x, y_m: y, yaw_rad: yaw };
        let f = forward(&spec, &pose, [tl, tr], [lc, ll, lr]);
        let inv = inverse(&spec, pose.position(), f.tips);
        prop_assert!(inv.is_reachable(), "{:?}", inv.violations);
        prop_assert!(angle_diff(inv.pose.yaw_rad, yaw) < 1e-9);
        for (got, want) in inv.leg_lengths_m.iter().zip([lc, ll, lr]) {
            prop_assert!((got - want).abs() < 1e-9);
        }
        for (got, want) in inv.side_angles_rad.iter().zip([tl, tr]) {
            prop_assert!(angle_diff(*got, want) < 1e-9);
        }
    }

    #[test]
    fn lengths_outside_the_stroke_are_reported(
        lc in 0.2f64..0.6, ll in 1.2f64..2.0, tl in -1.5f64..1.5, tr in -1.5f64..1.5,
    ) {
        let spec = RobotSpec::default();
        let pose = BodyPose::default();
        let f = forward(&spec, &pose, [tl, tr], [lc, ll, 0.9]);
        let inv = inverse(&spec, pose.position(), f.tips);
        prop_assert_eq!(inv.violations.len(), 2, "{:?}", inv.violations);
    }
}
