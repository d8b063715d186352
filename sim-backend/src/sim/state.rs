//! [`SimState`]: everything a step changes, as MuJoCo's `mjData`: the body's pose and velocity,
//! the joints, the tips' contacts, the hole, the consumables, the holder's grip, the sensors'
//! noise stream and faults, the clock, the truth and the last frame. [`SimState::step`] advances
//! it under a [`SimModel`].

use stinger_proto::{SensorFrame, Setpoints, Vec2};

use super::model::SimModel;
use super::path::{DrillPath, Hole};
use super::{check_input, JointRates};
use crate::contact::TipContact;
use crate::error::SimError;
use crate::fault::{FaultKind, ScheduledFault};
use crate::scenario::Scenario;
use crate::sensors::SensorModel;
use crate::truth::GroundTruth;

/// The mutable part of a simulated world.
#[derive(Debug, Clone)]
pub struct SimState {
    pub(super) time_s: f64,
    pub(super) pos: Vec2,
    pub(super) vel: Vec2,
    pub(super) yaw: f64,
    pub(super) omega: f64,
    pub(super) actuator_len: [f64; 3],
    pub(super) side_angle: [f64; 2],
    pub(super) drill_align: f64,
    pub(super) drill_ext: f64,
    /// The hole being drilled, fixed in the rock once collared.
    pub(super) hole: Option<Hole>,
    /// The bit is inside `hole` (set by the bit's contact each step).
    pub(super) bit_in_hole: bool,
    /// Clearance of the bit at `bit_probe_at`, to skip wall queries while it is far from rock.
    pub(super) bit_clearance_m: f64,
    pub(super) bit_probe_at: Vec2,
    /// Room around the body point and the bit, to skip the ray cast after a hole.
    pub(super) drill_path: DrillPath,
    pub(super) depth_m: f64,
    pub(super) wear: f64,
    pub(super) fluid_l: f64,
    pub(super) energy_j: f64,
    /// `energy_j` when the battery in use was swapped in (0: the first battery).
    pub(super) battery_swapped_at_j: f64,
    pub(super) tips: [TipContact; 3],
    pub(super) holder_engaged: bool,
    /// The share of its full grip the holder carries (1 grips, eased below, 0 let go).
    pub(super) holder_load_fraction: f64,
    /// The holder's load (force, torque magnitudes) when it began to ease: an eased grip carries
    /// at most its fraction of that.
    pub(super) holder_ease_base: Option<(f64, f64)>,
    /// Where the body was when the holder last gripped it or began to ease.
    pub(super) holder_origin: Vec2,
    pub(super) holder_release_at_s: Option<f64>,
    pub(super) holder_anchor: (Vec2, f64),
    pub(super) stall_fault: [bool; 3],
    /// Leg forces one step before the truth's, for the actuators' stall anticipation.
    pub(super) prev_axial: [f64; 3],
    pub(super) voltage_drop: Option<(f64, f64)>,
    pub(super) sensors: SensorModel,
    pub(super) pending: Vec<ScheduledFault>,
    pub(super) seen: [bool; 5],
    pub(super) fault_log: Vec<(f64, FaultKind)>,
    pub(super) truth: GroundTruth,
    pub(super) frame: SensorFrame,
    /// sin/cos of the side joints and of the drill's alignment (they rest most of a run).
    pub(super) side_trig: [SinCos; 2],
    pub(super) drill_trig: SinCos,
}

/// The sine and cosine of an angle, kept while the angle stays the same bit for bit.
#[derive(Debug, Clone, Copy)]
pub(super) struct SinCos {
    angle: f64,
    sin: f64,
    cos: f64,
}

impl SinCos {
    /// Knows no angle yet (NaN's own sine and cosine are NaN, so even NaN is answered right).
    pub(super) const NONE: SinCos = SinCos {
        angle: f64::NAN,
        sin: f64::NAN,
        cos: f64::NAN,
    };

    /// `angle.sin_cos()`, computed only when the angle changed.
    pub(super) fn of(&mut self, angle: f64) -> (f64, f64) {
        if angle.to_bits() != self.angle.to_bits() {
            let (sin, cos) = angle.sin_cos();
            *self = SinCos { angle, sin, cos };
        }
        (self.sin, self.cos)
    }
}

impl SimState {
    /// The state at placement: the body where the scenario puts it, at rest, the joints at
    /// their initial values, the holder as the scenario says, full consumables, the truth and
    /// frame at placement.
    pub fn new(model: &SimModel, scenario: &Scenario) -> SimState {
        let m = model;
        let p = scenario.placement;
        let holder = &m.holder;
        let mut state = SimState {
            time_s: 0.0,
            pos: p.position(),
            vel: Vec2::zeros(),
            yaw: p.yaw_rad,
            omega: 0.0,
            actuator_len: scenario
                .initial
                .leg_length_m
                .unwrap_or([m.spec.legs.min_length_m; 3]),
            side_angle: scenario
                .initial
                .side_angle_rad
                .unwrap_or([m.spec.side_joints.min_angle_rad; 2]),
            drill_align: 0.0,
            drill_ext: 0.0,
            hole: None,
            bit_in_hole: false,
            bit_clearance_m: 0.0,
            bit_probe_at: Vec2::zeros(),
            drill_path: DrillPath::default(),
            depth_m: 0.0,
            wear: 0.0,
            fluid_l: m.power.drilling_fluid_l,
            energy_j: 0.0,
            battery_swapped_at_j: 0.0,
            tips: [TipContact::new(); 3],
            holder_engaged: holder.engaged && !holder.release_at_s.is_some_and(|t| t <= 0.0),
            holder_load_fraction: if holder.engaged { 1.0 } else { 0.0 },
            holder_ease_base: None,
            holder_origin: p.position(),
            holder_release_at_s: holder.release_at_s,
            holder_anchor: (p.position(), p.yaw_rad),
            stall_fault: [false; 3],
            prev_axial: [0.0; 3],
            voltage_drop: None,
            sensors: SensorModel::new(scenario.seed),
            pending: scenario.faults.clone(),
            seen: [false; 5],
            fault_log: Vec::new(),
            truth: GroundTruth::default(),
            frame: SensorFrame::default(),
            side_trig: [SinCos::NONE; 2],
            drill_trig: SinCos::NONE,
        };
        state.settle(m);
        state
    }

    /// The truth and the frame of the state as it stands (no time passes).
    pub(super) fn settle(&mut self, m: &SimModel) {
        let rest = JointRates::default();
        let (f, moment) = self.forces(m, &rest);
        self.finish_truth(m, f, moment);
        self.read_sensors(m);
    }

    /// Advances by `dt_s` under `setpoints` and the model `m`; returns the new sensor frame.
    /// Bad input (dt outside (0, [`super::MAX_DT_S`]], a non-finite setpoint) is refused with
    /// a typed error and changes nothing.
    pub fn step(
        &mut self,
        m: &SimModel,
        sp: &Setpoints,
        dt_s: f64,
    ) -> Result<SensorFrame, SimError> {
        self.advance(m, sp, dt_s)?;
        Ok(self.frame)
    }

    /// [`SimState::step`] without handing the frame back: the new frame is [`SimState::frame`]
    /// (a lockstep loop reads it there instead of copying it out by value).
    pub fn advance(&mut self, m: &SimModel, sp: &Setpoints, dt_s: f64) -> Result<(), SimError> {
        check_input(sp, dt_s)?;
        self.fire_due_faults();
        if self.holder_engaged && self.holder_release_at_s.is_some_and(|t| self.time_s >= t) {
            self.release_holder();
        }
        let rates = self.move_actuators(m, sp, dt_s);
        let (force, moment) = self.forces(m, &rates);
        // Semi-implicit Euler: velocities from this step's forces, then positions.
        self.vel += force * (dt_s / m.spec.body.mass_kg);
        self.pos += self.vel * dt_s;
        self.omega += moment * dt_s / m.spec.body.inertia_kg_m2;
        self.yaw += self.omega * dt_s;
        let advance = self.drill(m, sp.drill_spin, dt_s);
        self.time_s += dt_s;
        self.account_energy(m, &rates, sp.drill_spin, advance, dt_s);
        self.finish_truth(m, force, moment);
        self.truth.drill_spinning = sp.drill_spin;
        self.note_events();
        self.read_sensors(m);
        Ok(())
    }

    /// The true state after the last step.
    pub fn truth(&self) -> &GroundTruth {
        &self.truth
    }

    /// The last sensor frame (at placement, before any step).
    pub fn frame(&self) -> &SensorFrame {
        &self.frame
    }

    /// Simulated time.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Every fault fired so far, with its time.
    pub fn fault_log(&self) -> &[(f64, FaultKind)] {
        &self.fault_log
    }
}
