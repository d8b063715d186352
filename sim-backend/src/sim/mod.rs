//! [`Simulator`]: the stepping core. Each step: fire due faults, move the actuators (from last
//! step's loads), compute the contact, holder and gravity forces, integrate the body
//! (semi-implicit Euler on x, y, yaw), drill, account energy, and read the sensors.
//!
//! Pure: no clock, no I/O, no threads; time advances only through [`Simulator::step`].

use stinger_proto::{BodyPose, Leg, RobotSpec, SensorFrame, Setpoints, Side, Vec2};

mod drill;
mod power;
mod supplies;

use crate::actuator::{prismatic_step, worm_joint_step};
use crate::contact::{ContactLaw, ContactResult, TipContact};
use crate::error::SimError;
use crate::fault::{FaultEvent, FaultKind, ScheduledFault};
use crate::scenario::{HolderSpec, PowerSpec, RockSpec, Scenario};
use crate::sensors::{ForceFault, SensorModel};
use crate::truth::GroundTruth;
use crate::tunnel::Tunnel;

/// Top speed of the drill's alignment joint (the spec gives none; a small worm-geared joint).
pub const DRILL_ALIGN_SPEED_RAD_S: f64 = 0.5;
/// Largest step the integrator accepts (stability with the default rock needs <= 1 ms; 10 ms
/// is allowed for stiff-free checks such as joint motion in the air).
pub const MAX_DT_S: f64 = 0.01;
/// A contact counts as touching (for fault events) above this normal force.
const CONTACT_EVENT_N: f64 = 1.0;

/// Rates of the joints during one step.
#[derive(Debug, Clone, Copy, Default)]
struct JointRates {
    leg_mps: [f64; 3],
    side_rad_s: [f64; 2],
    drill_mps: f64,
}

/// The internal dynamics simulator of one Stinger in one tunnel.
#[derive(Debug, Clone)]
pub struct Simulator {
    spec: RobotSpec,
    tunnel: Tunnel,
    rock: RockSpec,
    holder_spec: HolderSpec,
    power: PowerSpec,
    gravity: Vec2,
    law: ContactLaw,
    time_s: f64,
    pos: Vec2,
    vel: Vec2,
    yaw: f64,
    omega: f64,
    actuator_len: [f64; 3],
    side_angle: [f64; 2],
    drill_align: f64,
    drill_ext: f64,
    hole_mouth: Option<Vec2>,
    /// Clearance of the bit at `bit_probe_at`, to skip wall queries while it is far from rock.
    bit_clearance_m: f64,
    bit_probe_at: Vec2,
    depth_m: f64,
    wear: f64,
    fluid_l: f64,
    energy_j: f64,
    /// `energy_j` when the battery in use was swapped in (0: the first battery).
    battery_swapped_at_j: f64,
    tips: [TipContact; 3],
    holder_engaged: bool,
    /// The share of its full grip the holder carries (1 grips, eased below, 0 let go).
    holder_load_fraction: f64,
    /// The holder's load (force, torque magnitudes) when it began to ease: an eased grip carries
    /// at most its fraction of that.
    holder_ease_base: Option<(f64, f64)>,
    /// Where the body was when the holder last gripped it or began to ease.
    holder_origin: Vec2,
    holder_release_at_s: Option<f64>,
    holder_anchor: (Vec2, f64),
    stall_fault: [bool; 3],
    /// Leg forces one step before the truth's, for the actuators' stall anticipation.
    prev_axial: [f64; 3],
    voltage_drop: Option<(f64, f64)>,
    sensors: SensorModel,
    pending: Vec<ScheduledFault>,
    seen: [bool; 5],
    fault_log: Vec<(f64, FaultKind)>,
    truth: GroundTruth,
    frame: SensorFrame,
}

pub(crate) fn cross(r: Vec2, f: Vec2) -> f64 {
    r.x * f.y - r.y * f.x
}

fn event_index(e: FaultEvent) -> usize {
    match e {
        FaultEvent::AnyLegContact => 0,
        FaultEvent::AllLegsContact => 1,
        FaultEvent::BitContact => 2,
        FaultEvent::Drilling => 3,
        FaultEvent::HolderReleased => 4,
    }
}

impl Simulator {
    /// Places the robot as the scenario says (legs at their initial lengths, holder gripping).
    pub fn new(scenario: &Scenario) -> Result<Simulator, SimError> {
        scenario.validate()?;
        let spec = scenario.robot.clone();
        let rock = scenario.rock.clone();
        let k_leg = spec.legs.stiffness_n_per_m;
        let k_rock = rock.stiffness_n_per_m;
        let law = ContactLaw {
            stiffness_n_per_m: k_leg * k_rock / (k_leg + k_rock),
            damping_s_per_m: rock.damping_s_per_m,
            max_damping_n_s_per_m: rock.max_damping_n_s_per_m,
            tangential_stiffness_n_per_m: rock.tangential_stiffness_n_per_m,
            friction_damping_n_s_per_m: rock.friction_damping_n_s_per_m,
            mu: rock.friction_mu,
        };
        let lmin = spec.legs.min_length_m;
        let p = scenario.placement;
        let mut sim = Simulator {
            actuator_len: scenario.initial.leg_length_m.unwrap_or([lmin; 3]),
            side_angle: scenario
                .initial
                .side_angle_rad
                .unwrap_or([spec.side_joints.min_angle_rad; 2]),
            spec,
            tunnel: scenario.tunnel.clone(),
            rock,
            holder_spec: scenario.holder.clone(),
            power: scenario.power.clone(),
            gravity: Vec2::new(scenario.gravity_mps2[0], scenario.gravity_mps2[1]),
            law,
            time_s: 0.0,
            pos: p.position(),
            vel: Vec2::zeros(),
            yaw: p.yaw_rad,
            omega: 0.0,
            drill_align: 0.0,
            drill_ext: 0.0,
            hole_mouth: None,
            bit_clearance_m: 0.0,
            bit_probe_at: Vec2::zeros(),
            depth_m: 0.0,
            wear: 0.0,
            fluid_l: scenario.power.drilling_fluid_l,
            energy_j: 0.0,
            battery_swapped_at_j: 0.0,
            tips: [TipContact::new(); 3],
            holder_engaged: scenario.holder.engaged,
            holder_load_fraction: if scenario.holder.engaged { 1.0 } else { 0.0 },
            holder_ease_base: None,
            holder_origin: p.position(),
            holder_release_at_s: scenario.holder.release_at_s,
            holder_anchor: (p.position(), p.yaw_rad),
            stall_fault: [false; 3],
            prev_axial: [0.0; 3],
            voltage_drop: None,
            sensors: SensorModel::new(&scenario.sensors, scenario.seed),
            pending: scenario.faults.clone(),
            seen: [false; 5],
            fault_log: Vec::new(),
            truth: GroundTruth::default(),
            frame: SensorFrame::default(),
        };
        if sim.holder_release_at_s.is_some_and(|t| t <= 0.0) {
            sim.holder_engaged = false;
        }
        let (f, m) = sim.forces(&JointRates::default());
        sim.finish_truth(f, m, 0.0, &JointRates::default());
        sim.frame = sim.read_sensors();
        Ok(sim)
    }

    /// Advances by `dt_s` under `setpoints` and returns the new sensor frame.
    ///
    /// Bad input (dt outside (0, [`MAX_DT_S`]], a non-finite setpoint) changes nothing and
    /// returns the last frame again; [`Simulator::try_step`] says why.
    pub fn step(&mut self, setpoints: &Setpoints, dt_s: f64) -> SensorFrame {
        self.try_step(setpoints, dt_s).unwrap_or(self.frame)
    }

    /// [`Simulator::step`], refusing bad input with a typed error (and no state change).
    pub fn try_step(&mut self, sp: &Setpoints, dt_s: f64) -> Result<SensorFrame, SimError> {
        check_input(sp, dt_s)?;
        self.fire_due_faults();
        if self.holder_engaged && self.holder_release_at_s.is_some_and(|t| self.time_s >= t) {
            self.release_holder();
        }
        let rates = self.move_actuators(sp, dt_s);
        let (force, moment) = self.forces(&rates);
        // Semi-implicit Euler: velocities from this step's forces, then positions.
        self.vel += force * (dt_s / self.spec.body.mass_kg);
        self.pos += self.vel * dt_s;
        self.omega += moment * dt_s / self.spec.body.inertia_kg_m2;
        self.yaw += self.omega * dt_s;
        let advance = self.drill(sp.drill_spin, dt_s);
        self.time_s += dt_s;
        self.account_energy(&rates, sp.drill_spin, advance, dt_s);
        self.finish_truth(force, moment, advance, &rates);
        self.truth.drill_spinning = sp.drill_spin;
        self.note_events();
        self.frame = self.read_sensors();
        Ok(self.frame)
    }

    /// The deployment robot grips the body where it is now, carrying its full load.
    pub fn grip(&mut self) {
        self.engage_holder();
    }

    /// The deployment robot eases its grip to carry `load_fraction` (0 to 1) of the load (force
    /// and torque) it carried when it began to ease: 0 lets go, 1 grips fully again; a grip taken
    /// while released closes where the body is now. Bad input changes nothing.
    pub fn ease(&mut self, load_fraction: f64) -> Result<(), SimError> {
        if !(0.0..=1.0).contains(&load_fraction) {
            return Err(SimError::OutOfRange {
                field: "load_fraction",
                value: load_fraction,
                allowed: "0 ..= 1".into(),
            });
        }
        if load_fraction == 0.0 {
            self.release_holder();
            return Ok(());
        }
        if !self.holder_engaged {
            self.engage_holder();
        }
        if load_fraction >= 1.0 {
            self.holder_ease_base = None;
        } else if self.holder_ease_base.is_none() {
            self.holder_origin = self.pos;
            self.holder_ease_base = Some((
                self.truth.holder_force_n.norm(),
                self.truth.holder_torque_nm.abs(),
            ));
        }
        self.holder_load_fraction = load_fraction;
        Ok(())
    }

    /// The deployment robot lets go of the body.
    pub fn release(&mut self) {
        self.release_holder();
    }

    /// The deployment robot lets go of the body.
    pub fn release_holder(&mut self) {
        if self.holder_engaged {
            self.holder_engaged = false;
            self.holder_load_fraction = 0.0;
            self.holder_ease_base = None;
            self.truth.holder_engaged = false;
            self.seen[event_index(FaultEvent::HolderReleased)] = true;
        }
    }

    /// The deployment robot grips the body again where it is now.
    pub fn engage_holder(&mut self) {
        self.holder_engaged = true;
        self.holder_load_fraction = 1.0;
        self.holder_ease_base = None;
        self.holder_origin = self.pos;
        self.holder_release_at_s = None;
        self.holder_anchor = (self.pos, self.yaw);
        self.truth.holder_engaged = true;
    }

    /// True while the deployment robot grips the body.
    pub fn holder_engaged(&self) -> bool {
        self.holder_engaged
    }

    /// How far the body has moved from where the holder last gripped it or began to ease (what
    /// the deployment robot's arm encoders see), 0 when released.
    pub fn holder_moved_m(&self) -> f64 {
        if self.holder_engaged {
            (self.pos - self.holder_origin).norm()
        } else {
            0.0
        }
    }

    /// The share of its full grip the holder carries now (0 when released).
    pub fn holder_load_fraction(&self) -> f64 {
        if self.holder_engaged {
            self.holder_load_fraction
        } else {
            0.0
        }
    }

    /// Injects a fault now (scheduled faults come from the scenario).
    pub fn inject(&mut self, fault: FaultKind) {
        match fault {
            FaultKind::ForceSensorDropout { sensor } => {
                self.sensors.force_fault[sensor.index()] = ForceFault::Dropout
            }
            FaultKind::ForceSensorFreeze { sensor } => {
                self.sensors.force_fault[sensor.index()] = ForceFault::Frozen
            }
            FaultKind::ForceSensorNan { sensor } => {
                self.sensors.force_fault[sensor.index()] = ForceFault::Nan
            }
            FaultKind::ActuatorStall { leg } => self.stall_fault[leg.index()] = true,
            FaultKind::TipSlip { leg, depth_m } => {
                let tip = &mut self.tips[leg.index()];
                tip.recess_m += depth_m.clamp(0.0, 0.5);
                tip.mu_scale = 0.1;
            }
            FaultKind::EncoderGlitch {
                side,
                offset_rad,
                duration_s,
            } => {
                self.sensors.glitch[side.index()] =
                    Some((offset_rad, self.time_s + duration_s.max(0.0)))
            }
            FaultKind::SupplyVoltageDrop { drop_v, duration_s } => {
                let until = duration_s.map_or(f64::INFINITY, |d| self.time_s + d.max(0.0));
                self.voltage_drop = Some((drop_v, until));
            }
        }
        self.fault_log.push((self.time_s, fault));
    }

    /// Every fault fired so far, with its time.
    pub fn fault_log(&self) -> &[(f64, FaultKind)] {
        &self.fault_log
    }

    /// The true state after the last step.
    pub fn truth(&self) -> &GroundTruth {
        &self.truth
    }

    /// The last sensor frame (after `new`, the frame at placement).
    pub fn frame(&self) -> &SensorFrame {
        &self.frame
    }

    /// Simulated time.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The robot being simulated.
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// The tunnel wall.
    pub fn tunnel(&self) -> &Tunnel {
        &self.tunnel
    }

    /// The rock properties in use.
    pub fn rock(&self) -> &RockSpec {
        &self.rock
    }

    fn fire_due_faults(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        let now = self.time_s;
        let seen = self.seen;
        let mut due = Vec::new();
        self.pending.retain(|f| {
            let time_ok = f.at_s.is_none_or(|t| now >= t);
            let event_ok = f.on_event.is_none_or(|e| seen[event_index(e)]);
            let fire = time_ok && event_ok;
            if fire {
                due.push(f.fault);
            }
            !fire
        });
        for f in due {
            self.inject(f);
        }
    }

    fn move_actuators(&mut self, sp: &Setpoints, dt_s: f64) -> JointRates {
        let mut rates = JointRates::default();
        let legs = &self.spec.legs;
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
                self.law.stiffness_n_per_m,
                dt_s,
            );
            rates.leg_mps[i] = (l - self.actuator_len[i]) / dt_s;
            self.actuator_len[i] = l;
            self.truth.actuator_stalled[i] =
                stalled || (self.stall_fault[i] && sp.leg_velocity_mps[i] != 0.0);
        }
        let j = &self.spec.side_joints;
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
        let d = &self.spec.drill;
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
            self.law.stiffness_n_per_m,
            dt_s,
        );
        rates.drill_mps = (e - self.drill_ext) / dt_s;
        self.drill_ext = e;
        rates
    }

    fn pose(&self) -> BodyPose {
        BodyPose {
            x_m: self.pos.x,
            y_m: self.pos.y,
            yaw_rad: self.yaw,
        }
    }

    /// Contact, holder and gravity forces at the current state; fills the truth's contacts.
    fn forces(&mut self, rates: &JointRates) -> (Vec2, f64) {
        let pose = self.pose();
        let mut force = self.gravity * self.spec.body.mass_kg;
        let mut moment = 0.0;
        // One sin/cos of the yaw and of each joint per step: the hot path of the simulator.
        let (sy, cy) = self.yaw.sin_cos();
        let rot = |v: Vec2| Vec2::new(cy * v.x - sy * v.y, sy * v.x + cy * v.y);
        let spin = |r: Vec2, w: f64| Vec2::new(-r.y, r.x) * w;
        let joints = self.side_angle.map(f64::sin_cos);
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
            let hip = self.pos + rot(self.spec.hip_offsets_m.of(leg));
            let len = self.actuator_len[i];
            let tip = hip + dir * len;
            let mut v_tip = self.vel + spin(tip - self.pos, self.omega) + dir * rates.leg_mps[i];
            let ddir = ddir_b.map(|(side, d)| {
                let d = rot(d);
                v_tip += d * (len * rates.side_rad_s[side.index()]);
                (side, d)
            });
            let r: ContactResult = self.tips[i].update(&self.tunnel, &self.law, tip, v_tip);
            let axial = -r.force_n.dot(&dir);
            self.truth.legs[i].set(tip, &r, self.tips[i].slip_total_m);
            self.truth.leg_axial_force_n[i] = axial;
            self.truth.leg_length_m[i] = len - axial / self.spec.legs.stiffness_n_per_m;
            if let Some((side, d)) = ddir {
                self.truth.side_load_torque_nm[side.index()] = len * r.force_n.dot(&d);
            }
            force += r.force_n;
            moment += cross(tip - self.pos, r.force_n);
        }
        let (f_bit, m_bit) = self.bit_force(&pose, rates);
        force += f_bit;
        moment += m_bit;
        if self.holder_engaged {
            let (f, m) = self.holder_force();
            self.truth.holder_force_n = f;
            self.truth.holder_torque_nm = m;
            force += f;
            moment += m;
        } else {
            self.truth.holder_force_n = Vec2::zeros();
            self.truth.holder_torque_nm = 0.0;
        }
        (force, moment)
    }

    fn finish_truth(&mut self, force: Vec2, moment: f64, _advance: f64, _rates: &JointRates) {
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
            (self.power.battery_energy_j - (self.energy_j - self.battery_swapped_at_j)).max(0.0);
        if t.supply_voltage_v == 0.0 && self.time_s == 0.0 {
            t.supply_voltage_v = self.power.nominal_voltage_v;
        }
        t.holder_engaged = self.holder_engaged;
        t.net_force_n = force;
        t.net_moment_nm = moment;
    }

    fn note_events(&mut self) {
        let t = &self.truth;
        let touching = t.legs.map(|c| c.normal_force_n > CONTACT_EVENT_N);
        self.seen[0] |= touching.iter().any(|&b| b);
        self.seen[1] |= touching.iter().all(|&b| b);
        self.seen[2] |= t.bit.normal_force_n > CONTACT_EVENT_N;
        self.seen[3] |= t.drill_depth_m > 0.0;
        self.seen[4] |= !t.holder_engaged;
    }

    fn read_sensors(&mut self) -> SensorFrame {
        let j = &self.spec.side_joints;
        self.sensors
            .read(&self.truth, (j.min_angle_rad, j.max_angle_rad))
    }
}

fn check_input(sp: &Setpoints, dt_s: f64) -> Result<(), SimError> {
    if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= MAX_DT_S) {
        return Err(SimError::OutOfRange {
            field: "dt_s",
            value: dt_s,
            allowed: format!("(0, {MAX_DT_S}]"),
        });
    }
    let finite = |field: &'static str, v: f64| {
        if v.is_finite() {
            Ok(())
        } else {
            Err(SimError::OutOfRange {
                field,
                value: v,
                allowed: "a finite number".into(),
            })
        }
    };
    for v in sp.leg_velocity_mps {
        finite("leg_velocity_mps", v)?;
    }
    for a in sp.side_angle_target_rad.iter().flatten() {
        finite("side_angle_target_rad", *a)?;
    }
    if let Some(a) = sp.drill_align_target_rad {
        finite("drill_align_target_rad", a)?;
    }
    finite("drill_velocity_mps", sp.drill_velocity_mps)
}
