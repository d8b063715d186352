//! [`GroundTruth`]: what really happens in the simulator, for tests and plots (never for the
//! controller, which sees only sensor frames).

use stinger_proto::{BodyPose, Vec2};

use crate::contact::ContactResult;

/// The true state of one contact (a leg tip or the bit).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactTruth {
    /// The tip (or bit) point in the world.
    pub point_m: Vec2,
    /// The rock's force on the robot there, world frame.
    pub force_n: Vec2,
    /// Normal force, >= 0.
    pub normal_force_n: f64,
    /// Friction force along the wall tangent, signed.
    pub tangential_force_n: f64,
    /// Unit wall normal into the tunnel.
    pub normal: Vec2,
    /// Depth in the rock.
    pub penetration_m: f64,
    /// Pressing on the rock.
    pub in_contact: bool,
    /// Friction at its cap: sliding.
    pub slipping: bool,
    /// Distance slid along the wall since the start.
    pub slip_total_m: f64,
}

impl ContactTruth {
    pub(crate) fn set(&mut self, point: Vec2, r: &ContactResult, slip_total_m: f64) {
        *self = ContactTruth {
            point_m: point,
            force_n: r.force_n,
            normal_force_n: r.normal_force_n,
            tangential_force_n: r.tangential_force_n,
            normal: r.normal,
            penetration_m: r.penetration_m,
            in_contact: r.in_contact,
            slipping: r.slipping,
            slip_total_m,
        };
    }
}

/// The whole true state after the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GroundTruth {
    /// Simulated time.
    pub time_s: f64,
    /// Body pose.
    pub pose: BodyPose,
    /// Body point velocity.
    pub velocity_mps: Vec2,
    /// Yaw rate.
    pub yaw_rate_rad_s: f64,
    /// Leg tip contacts, indexed by `Leg`.
    pub legs: [ContactTruth; 3],
    /// The bit's contact (force along the drill axis only).
    pub bit: ContactTruth,
    /// True axial force in each leg, compression positive, by `Leg`.
    pub leg_axial_force_n: [f64; 3],
    /// True axial force on the bit, compression positive.
    pub bit_force_n: f64,
    /// Actuator lengths (what the actuator's own sensor sees), by `Leg`.
    pub actuator_length_m: [f64; 3],
    /// Hip-to-tip lengths under load (actuator length minus structural compression), by `Leg`.
    pub leg_length_m: [f64; 3],
    /// An actuator is commanded to extend but cannot (at its rated force or a stall fault).
    pub actuator_stalled: [bool; 3],
    /// Side joint angles, by `Side`.
    pub side_angle_rad: [f64; 2],
    /// Load torque on each side joint, in the joint's positive sense, by `Side`.
    pub side_load_torque_nm: [f64; 2],
    /// A side joint is driven but the load torque beats the gearbox, by `Side`.
    pub side_stalled: [bool; 2],
    /// Drill alignment angle.
    pub drill_align_rad: f64,
    /// Drill extension.
    pub drill_extension_m: f64,
    /// Depth drilled in the current hole.
    pub drill_depth_m: f64,
    /// The bit is rotating.
    pub drill_spinning: bool,
    /// Bit wear 0..1.
    pub bit_wear: f64,
    /// Drilling fluid left.
    pub drilling_fluid_l: f64,
    /// Electrical energy used since the start.
    pub energy_used_j: f64,
    /// Battery energy left.
    pub battery_energy_j: f64,
    /// True supply voltage.
    pub supply_voltage_v: f64,
    /// The holder grips the body.
    pub holder_engaged: bool,
    /// Force of the holder on the body.
    pub holder_force_n: Vec2,
    /// Torque of the holder on the body.
    pub holder_torque_nm: f64,
    /// Net force on the body (contacts, gravity, holder).
    pub net_force_n: Vec2,
    /// Net moment about the body point.
    pub net_moment_nm: f64,
}

impl GroundTruth {
    /// The largest true leg axial force.
    pub fn max_leg_force_n(&self) -> f64 {
        self.leg_axial_force_n
            .iter()
            .fold(0.0_f64, |m, f| m.max(f.abs()))
    }

    /// Sum of the rock's forces on the legs (what carries the body).
    pub fn leg_force_sum_n(&self) -> Vec2 {
        self.legs.iter().map(|c| c.force_n).sum()
    }
}
