//! [`Simulator`]: the stepping core, a [`SimModel`] (what a run holds fixed: robot, section,
//! rock, contact law) and a [`SimState`] (everything a step changes), kept apart as MuJoCo's
//! `mjModel` and `mjData`. Each step: fire due faults, move the actuators (from last step's
//! loads), compute the contact, holder and gravity forces, integrate the body (semi-implicit
//! Euler on x, y, yaw), drill, account energy, and read the sensors.
//!
//! - [`model`]: [`SimModel`]; [`state`]: [`SimState`] and its step.
//! - `dynamics`: actuators, forces, truth and sensors of one step; `drill` the bit and cutting
//!   (`path` what it keeps between steps: the line's room, the hole);
//!   `holder` the deployment robot's grip; `power` the electrical side; `supplies` the
//!   consumables; `faults` injected and scheduled faults; `place` another section.
//!
//! Pure: no clock, no I/O, no threads; time advances only through [`Simulator::step`].

use stinger_proto::{RobotSpec, SensorFrame, Setpoints, Vec2};

mod drill;
mod dynamics;
mod faults;
mod holder;
pub mod model;
mod path;
mod place;
mod power;
pub mod state;
mod supplies;

pub use model::SimModel;
pub use state::SimState;

use crate::error::SimError;
use crate::fault::{FaultEvent, FaultKind};
use crate::scenario::{PowerSpec, RockSpec, Scenario};
use crate::truth::GroundTruth;
use crate::tunnel::Tunnel;
use stinger_proto::fleet::Supply;
use stinger_proto::Consumables;

/// Top speed of the drill's alignment joint (the spec gives none; a small worm-geared joint).
pub const DRILL_ALIGN_SPEED_RAD_S: f64 = 0.5;
/// Largest step the integrator accepts (stability with the default rock needs <= 1 ms; 10 ms
/// is allowed for stiff-free checks such as joint motion in the air).
pub const MAX_DT_S: f64 = 0.01;

/// Rates of the joints during one step.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct JointRates {
    leg_mps: [f64; 3],
    side_rad_s: [f64; 2],
    drill_mps: f64,
}

/// The internal dynamics simulator of one Stinger in one tunnel: its model and its state.
#[derive(Debug, Clone)]
pub struct Simulator {
    model: SimModel,
    state: SimState,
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
        let model = SimModel::new(scenario)?;
        let state = SimState::new(&model, scenario);
        Ok(Simulator { model, state })
    }

    /// A simulator of `state` under `model` (e.g. both taken apart with [`Simulator::into_parts`]).
    pub fn from_parts(model: SimModel, state: SimState) -> Simulator {
        Simulator { model, state }
    }

    /// The model and the state, apart.
    pub fn into_parts(self) -> (SimModel, SimState) {
        (self.model, self.state)
    }

    /// What the run holds fixed.
    pub fn model(&self) -> &SimModel {
        &self.model
    }

    /// Everything a step changes.
    pub fn state(&self) -> &SimState {
        &self.state
    }

    /// Advances by `dt_s` under `setpoints` and returns the new sensor frame.
    ///
    /// Bad input (dt outside (0, [`MAX_DT_S`]], a non-finite setpoint) changes nothing and
    /// returns the last frame again; [`Simulator::try_step`] says why.
    pub fn step(&mut self, setpoints: &Setpoints, dt_s: f64) -> SensorFrame {
        // Refused input leaves the state, and so its frame, as they were.
        let _ = self.state.advance(&self.model, setpoints, dt_s);
        self.state.frame
    }

    /// [`Simulator::step`], refusing bad input with a typed error (and no state change).
    pub fn try_step(&mut self, sp: &Setpoints, dt_s: f64) -> Result<SensorFrame, SimError> {
        self.state.step(&self.model, sp, dt_s)
    }

    /// [`Simulator::try_step`], lending the new frame instead of copying it out (a lockstep
    /// loop copies it once, where it keeps it).
    pub fn advance(&mut self, sp: &Setpoints, dt_s: f64) -> Result<&SensorFrame, SimError> {
        self.state.advance(&self.model, sp, dt_s)?;
        Ok(&self.state.frame)
    }

    /// The deployment robot grips the body where it is now, carrying its full load.
    pub fn grip(&mut self) {
        self.state.grip();
    }

    /// The deployment robot eases its grip (see [`SimState::ease`]). Bad input changes nothing.
    pub fn ease(&mut self, load_fraction: f64) -> Result<(), SimError> {
        self.state.ease(load_fraction)
    }

    /// The deployment robot lets go of the body.
    pub fn release(&mut self) {
        self.state.release_holder();
    }

    /// The deployment robot lets go of the body.
    pub fn release_holder(&mut self) {
        self.state.release_holder();
    }

    /// The deployment robot grips the body again where it is now.
    pub fn engage_holder(&mut self) {
        self.state.engage_holder();
    }

    /// True while the deployment robot grips the body.
    pub fn holder_engaged(&self) -> bool {
        self.state.holder_engaged()
    }

    /// How far the body has moved from where the holder last gripped it or began to ease, 0
    /// when released.
    pub fn holder_moved_m(&self) -> f64 {
        self.state.holder_moved_m()
    }

    /// The share of its full grip the holder carries now (0 when released).
    pub fn holder_load_fraction(&self) -> f64 {
        self.state.holder_load_fraction()
    }

    /// Injects a fault now (scheduled faults come from the scenario).
    pub fn inject(&mut self, fault: FaultKind) {
        self.state.inject(fault);
    }

    /// Battery energy left, drilling fluid left and bit wear now.
    pub fn consumables(&self) -> Consumables {
        self.state.consumables(&self.model)
    }

    /// The full levels: a charged battery, a full tank, a new bit.
    pub fn full_consumables(&self) -> Consumables {
        self.model.full_consumables()
    }

    /// A support robot swaps in a charged battery, fills the tank or fits a new bit.
    pub fn refill(&mut self, supply: Supply) {
        self.state.refill(&self.model, supply);
    }

    /// Every fault fired so far, with its time.
    pub fn fault_log(&self) -> &[(f64, FaultKind)] {
        self.state.fault_log()
    }

    /// The true state after the last step.
    pub fn truth(&self) -> &GroundTruth {
        self.state.truth()
    }

    /// The last sensor frame (after `new`, the frame at placement).
    pub fn frame(&self) -> &SensorFrame {
        self.state.frame()
    }

    /// Simulated time.
    pub fn time_s(&self) -> f64 {
        self.state.time_s()
    }

    /// The robot being simulated.
    pub fn spec(&self) -> &RobotSpec {
        self.model.spec()
    }

    /// The tunnel wall.
    pub fn tunnel(&self) -> &Tunnel {
        self.model.tunnel()
    }

    /// The rock properties in use.
    pub fn rock(&self) -> &RockSpec {
        self.model.rock()
    }

    /// Battery and consumable figures in use.
    pub fn power(&self) -> &PowerSpec {
        self.model.power()
    }
}

fn check_input(sp: &Setpoints, dt_s: f64) -> Result<(), SimError> {
    // Every step asks: one sum answers for all the setpoints (`v * 0.0` is zero for a finite
    // `v`, NaN for NaN or an infinity, and NaN stays in a sum); the slow path below, which
    // names the field, runs only when it fails.
    let [l0, l1, l2] = sp.leg_velocity_mps;
    let [s0, s1] = sp.side_angle_target_rad.map(|a| a.unwrap_or(0.0));
    let align = sp.drill_align_target_rad.unwrap_or(0.0);
    let zero = [l0, l1, l2, s0, s1, align, sp.drill_velocity_mps]
        .iter()
        .fold(0.0, |sum, v| sum + v * 0.0);
    let finite = zero == 0.0;
    if finite && dt_s > 0.0 && dt_s <= MAX_DT_S {
        return Ok(());
    }
    check_input_slowly(sp, dt_s)
}

fn check_input_slowly(sp: &Setpoints, dt_s: f64) -> Result<(), SimError> {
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
