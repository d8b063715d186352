//! One step's mechanics on a [`SimState`] under its [`SimModel`]: the actuators move (from last
//! step's loads), the contact, bit, holder and gravity forces at the new joint state, the truth
//! they leave, the events the scheduled faults wait for, the sensors' reading.

use stinger_proto::{BodyPose, Leg, Setpoints, Side, Vec2};

use super::model::SimModel;
use super::state::SimState;
use super::{cross, JointRates, DRILL_ALIGN_SPEED_RAD_S};
use crate::actuator::{prismatic_step, worm_joint_step};
use crate::contact::ContactResult;

/// A contact counts as touching (for fault events) above this normal force.
const CONTACT_EVENT_N: f64 = 1.0;

impl SimState {
    pub(super) fn move_actuators(&mut self, m: &SimModel, sp: &Setpoints, dt_s: f64) -> JointRates {
        let mut rates = JointRates::default();
        let legs = &m.spec.legs;
        let range = (legs.min_length_m, legs.max_length_m);
        for leg in Leg::ALL {
            let i = leg.index();
            let cmd = if self.stall_fault[i] {
                0.0
            } else {
                sp.leg_velocity_mps[i]
            };
            // The actuator's current limit sees the load rising and stops early by the same
            // amount, so a leg pushed at full speed stalls at (not past) its rating.
            let f = self.truth.leg_axial_force_n[i];
            let rising = (f - self.prev_axial[i]).max(0.0);
            self.prev_axial[i] = f;
            let (l, stalled) = prismatic_step(
                self.actuator_len[i],
                cmd,
                legs.max_speed_mps,
                range,
                f + rising,
                legs.max_force_n,
                m.law.stiffness_n_per_m,
                dt_s,
            );
            rates.leg_mps[i] = (l - self.actuator_len[i]) / dt_s;
            self.actuator_len[i] = l;
            self.truth.actuator_stalled[i] =
                stalled || (self.stall_fault[i] && sp.leg_velocity_mps[i] != 0.0);
        }
        let j = &m.spec.side_joints;
        for side in Side::ALL {
            let i = side.index();
            let (a, w, stalled) = worm_joint_step(
                self.side_angle[i],
                sp.side_angle_target_rad[i],
                j.max_speed_rad_s,
                (j.min_angle_rad, j.max_angle_rad),
                self.truth.side_load_torque_nm[i],
                j.output_torque_nm(),
                dt_s,
            );
            self.side_angle[i] = a;
            rates.side_rad_s[i] = w;
            self.truth.side_stalled[i] = stalled;
        }
        let d = &m.spec.drill;
        let (a, _, _) = worm_joint_step(
            self.drill_align,
            sp.drill_align_target_rad,
            DRILL_ALIGN_SPEED_RAD_S,
            (-d.max_align_rad, d.max_align_rad),
            0.0,
            f64::INFINITY,
            dt_s,
        );
        self.drill_align = a;
        let (e, _) = prismatic_step(
            self.drill_ext,
            sp.drill_velocity_mps,
            d.max_speed_mps,
            (0.0, d.stroke_m),
            self.truth.bit_force_n,
            d.max_thrust_n,
            m.law.stiffness_n_per_m,
            dt_s,
        );
        rates.drill_mps = (e - self.drill_ext) / dt_s;
        self.drill_ext = e;
        rates
    }

    pub(super) fn pose(&self) -> BodyPose {
        BodyPose {
            x_m: self.pos.x,
            y_m: self.pos.y,
            yaw_rad: self.yaw,
        }
    }

    /// Contact, holder and gravity forces at the current state; fills the truth's contacts.
    pub(super) fn forces(&mut self, m: &SimModel, rates: &JointRates) -> (Vec2, f64) {
        let mut force = m.gravity * m.spec.body.mass_kg;
        let mut moment = 0.0;
        // One sin/cos of the yaw and of each joint per step: the hot path of the simulator.
        let (sy, cy) = self.yaw.sin_cos();
        let rot = |v: Vec2| Vec2::new(cy * v.x - sy * v.y, sy * v.x + cy * v.y);
        let spin = |r: Vec2, w: f64| Vec2::new(-r.y, r.x) * w;
        let joints = [
            self.side_trig[0].of(self.side_angle[0]),
            self.side_trig[1].of(self.side_angle[1]),
        ];
        for leg in Leg::ALL {
            let i = leg.index();
            // Body-frame direction of the leg and its derivative by the joint angle (see
            // `stinger_proto::kinematics::leg_direction_body` for the convention).
            let (dir_b, ddir_b) = match leg.side() {
                None => (Vec2::new(0.0, -1.0), None),
                Some(side) => {
                    let (st, ct) = joints[side.index()];
                    let o = side.outward_sign();
                    (Vec2::new(o * ct, st), Some((side, Vec2::new(-o * st, ct))))
                }
            };
            let dir = rot(dir_b);
            let hip = self.pos + rot(m.spec.hip_offsets_m.of(leg));
            let len = self.actuator_len[i];
            let tip = hip + dir * len;
            let mut v_tip = self.vel + spin(tip - self.pos, self.omega) + dir * rates.leg_mps[i];
            let ddir = ddir_b.map(|(side, d)| {
                let d = rot(d);
                v_tip += d * (len * rates.side_rad_s[side.index()]);
                (side, d)
            });
            let r: ContactResult = self.tips[i].update(&m.tunnel, &m.law, tip, v_tip);
            let axial = -r.force_n.dot(&dir);
            self.truth.legs[i].set(tip, &r, self.tips[i].slip_total_m);
            self.truth.leg_axial_force_n[i] = axial;
            self.truth.leg_length_m[i] = len - axial / m.spec.legs.stiffness_n_per_m;
            if let Some((side, d)) = ddir {
                self.truth.side_load_torque_nm[side.index()] = len * r.force_n.dot(&d);
            }
            force += r.force_n;
            moment += cross(tip - self.pos, r.force_n);
        }
        let (f_bit, m_bit) = self.bit_force(m, rot, rates);
        force += f_bit;
        moment += m_bit;
        if self.holder_engaged {
            let (f, torque) = self.holder_force(m);
            self.truth.holder_force_n = f;
            self.truth.holder_torque_nm = torque;
            force += f;
            moment += torque;
        } else {
            self.truth.holder_force_n = Vec2::zeros();
            self.truth.holder_torque_nm = 0.0;
        }
        (force, moment)
    }

    pub(super) fn finish_truth(&mut self, m: &SimModel, force: Vec2, moment: f64) {
        let t = &mut self.truth;
        t.time_s = self.time_s;
        t.pose = BodyPose {
            x_m: self.pos.x,
            y_m: self.pos.y,
            yaw_rad: self.yaw,
        };
        t.velocity_mps = self.vel;
        t.yaw_rate_rad_s = self.omega;
        t.actuator_length_m = self.actuator_len;
        t.side_angle_rad = self.side_angle;
        t.drill_align_rad = self.drill_align;
        t.drill_extension_m = self.drill_ext;
        t.drill_depth_m = self.depth_m;
        t.bit_wear = self.wear;
        t.drilling_fluid_l = self.fluid_l;
        t.energy_used_j = self.energy_j;
        t.battery_energy_j =
            (m.power.battery_energy_j - (self.energy_j - self.battery_swapped_at_j)).max(0.0);
        if t.supply_voltage_v == 0.0 && self.time_s == 0.0 {
            t.supply_voltage_v = m.power.nominal_voltage_v;
        }
        t.holder_engaged = self.holder_engaged;
        t.net_force_n = force;
        t.net_moment_nm = moment;
    }

    pub(super) fn note_events(&mut self) {
        let t = &self.truth;
        let touching = t.legs.map(|c| c.normal_force_n > CONTACT_EVENT_N);
        self.seen[0] |= touching.iter().any(|&b| b);
        self.seen[1] |= touching.iter().all(|&b| b);
        self.seen[2] |= t.bit.normal_force_n > CONTACT_EVENT_N;
        self.seen[3] |= t.drill_depth_m > 0.0;
        self.seen[4] |= !t.holder_engaged;
    }

    /// The sensors read the truth into the state's frame.
    pub(super) fn read_sensors(&mut self, m: &SimModel) {
        let j = &m.spec.side_joints;
        self.sensors.read_into(
            &m.sensors,
            &self.truth,
            (j.min_angle_rad, j.max_angle_rad),
            &mut self.frame,
        );
    }
}
