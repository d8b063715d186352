//! [`Stepper`]: the one control step every driver takes (the headless runner, the live agent
//! loop, the tests over the firmware emulator): read the backend, step the controller at the
//! frame's time, write the setpoints, hand over the events. It also holds the one rule for time
//! and carries the controller's e-stop to the robot. No clock inside: the driver paces it
//! ([`Pacing`]) and the stepper only counts periods.
//!
//! # Time
//!
//! The controller's time is the newest frame's clock (plus an offset that only grows, so a
//! rebooted board's clock never takes time backwards). While no frame arrives (a step with no
//! new frame, or the link down) time advances by the nominal period per step, so link time-outs
//! fire after the same mission time in every driver.

use stinger_proto::mission::{Command, GoalId, Phase, Rejection};
use stinger_proto::{SensorFrame, Setpoints};

use crate::backend::{Backend, BackendError, SensorTraits};
use crate::controller::{Controller, Input, Logged};
use crate::derive::DepthFromContact;

/// How a driver paces the stepper; the driver reads this, the stepper never waits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// Step as fast as the CPU allows; every read makes a frame (the simulator in lockstep).
    Lockstep,
    /// Poll the backend every `1 / poll_hz` s of wall time, one step per poll: the controller's
    /// phase logic runs once per new frame, with dt from the frame's clock (serial hardware).
    PerFrame {
        /// Polling rate of the loop.
        poll_hz: f64,
    },
    /// `steps_per_tick` steps every `1 / tick_hz` s of wall time (the live simulator, possibly
    /// faster than real time).
    WallClock {
        /// Tick rate of the loop.
        tick_hz: f64,
        /// Control steps per tick (fractional: carried over).
        steps_per_tick: f64,
    },
}

impl Pacing {
    /// Wall-clock tick rate of a paced loop (`None` for lockstep).
    pub fn tick_hz(&self) -> Option<f64> {
        match self {
            Pacing::Lockstep => None,
            Pacing::PerFrame { poll_hz } => Some(*poll_hz),
            Pacing::WallClock { tick_hz, .. } => Some(*tick_hz),
        }
    }

    /// Control steps per tick (1 for lockstep and per-frame pacing).
    pub fn steps_per_tick(&self) -> f64 {
        match self {
            Pacing::WallClock { steps_per_tick, .. } => *steps_per_tick,
            _ => 1.0,
        }
    }
}

/// What one step did.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Mission time of the step.
    pub time_s: f64,
    /// The new frame read, if the backend had one.
    pub frame: Option<SensorFrame>,
    /// The setpoints the controller returned.
    pub setpoints: Setpoints,
    /// The read failed: the backend reports its link down.
    pub link_error: Option<BackendError>,
}

/// The one read-step-write cycle and the time rule.
#[derive(Debug, Clone)]
pub struct Stepper {
    nominal_dt_s: f64,
    time_s: f64,
    offset_s: f64,
    /// The newest frame, read into place (valid once `has_frame`).
    frame: SensorFrame,
    has_frame: bool,
    last_written: Option<Setpoints>,
    estop_sent: bool,
    steps: u64,
    depth: Option<DepthFromContact>,
}

impl Stepper {
    /// A stepper whose time advances `nominal_dt_s` per step without a frame.
    pub fn new(nominal_dt_s: f64) -> Self {
        Self {
            nominal_dt_s,
            time_s: 0.0,
            offset_s: 0.0,
            frame: SensorFrame::default(),
            has_frame: false,
            last_written: None,
            estop_sent: false,
            steps: 0,
            depth: None,
        }
    }

    /// Configure and activate `backend`, and give the controller what it declares about its
    /// sensors. The first step then reads the first frame (the controller starts from it).
    pub fn start<B: Backend + ?Sized>(
        &mut self,
        backend: &mut B,
        controller: &mut Controller,
    ) -> Result<SensorTraits, BackendError> {
        let traits = backend.configure()?;
        controller.take_sensor_traits(&traits);
        self.depth = (!traits.measures_drill_depth)
            .then(|| DepthFromContact::new(controller.config().bit_contact_n));
        backend.activate()?;
        // The holder (where the backend has one) says from the start whether it carries the body.
        if let Some(report) = backend.holder(None) {
            controller.holder_reported(report);
        }
        Ok(traits)
    }

    /// Mission time of the last step.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The newest frame seen.
    pub fn last_frame(&self) -> Option<&SensorFrame> {
        self.has_frame.then_some(&self.frame)
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The nominal period.
    pub fn nominal_dt_s(&self) -> f64 {
        self.nominal_dt_s
    }

    /// One step: read, step the controller, write, and append the controller's events.
    pub fn step<B: Backend + ?Sized>(
        &mut self,
        backend: &mut B,
        controller: &mut Controller,
        events: &mut Vec<Logged>,
    ) -> Step {
        // The frame is read straight into the stepper's own (it is the newest frame from here
        // on): the step's hot path copies it once, into the returned `Step`.
        let (new_frame, link_error) = match backend.read_into(&mut self.frame) {
            Ok(new_frame) => (new_frame, None),
            Err(e) => (false, Some(e)),
        };
        if new_frame {
            self.has_frame = true;
            if let Some(depth) = self.depth.as_mut() {
                depth.derive(&mut self.frame);
            }
            let f = &self.frame;
            if f.time_s + self.offset_s <= self.time_s && self.steps > 0 {
                self.offset_s = self.time_s + self.nominal_dt_s - f.time_s;
            }
            self.time_s = f.time_s + self.offset_s;
        } else {
            self.time_s += self.nominal_dt_s;
        }
        let input = match (new_frame, &link_error) {
            (true, _) => Input::Frame(&self.frame),
            (false, Some(_)) => Input::LinkLost,
            (false, None) => Input::NoFrame,
        };
        let setpoints = controller.step(self.time_s, input);
        // Write on every frame (it also feeds the firmware's watchdog) and whenever the command
        // changes; between frames the robot keeps the last command, so a slow link is not
        // flooded with repeats.
        if new_frame || link_error.is_some() || self.last_written != Some(setpoints) {
            // A failed write is seen by the next read as a lost link.
            if backend.write(&setpoints).is_ok() {
                self.last_written = Some(setpoints);
            } else {
                self.last_written = None;
            }
        }
        // The controller's request to the deployment robot's grip, and the grip's answer.
        if let Some(report) = backend.holder(controller.holder_request()) {
            controller.holder_reported(report);
        }
        self.steps += 1;
        self.sync_estop(backend, controller);
        events.extend(controller.drain_logged());
        Step {
            time_s: self.time_s,
            frame: if new_frame { Some(self.frame) } else { None },
            setpoints,
            link_error,
        }
    }

    /// Apply a command now, carry an e-stop (or its reset) to the robot at once, and append the
    /// events it produced.
    pub fn command<B: Backend + ?Sized>(
        &mut self,
        backend: &mut B,
        controller: &mut Controller,
        command: Command,
        events: &mut Vec<Logged>,
    ) -> Result<Option<GoalId>, Rejection> {
        let reset = command == Command::Reset;
        let result = controller.command(self.time_s, command);
        if reset && result.is_ok() {
            // A reset releases the robot's own latch too, whoever set it.
            match backend.clear_estop() {
                Ok(()) => self.estop_sent = false,
                Err(e) => tracing::warn!("e-stop clear not delivered: {e}"),
            }
        }
        self.sync_estop(backend, controller);
        events.extend(controller.drain_logged());
        result
    }

    /// The end of a run: stop every motor through the backend's lifecycle.
    pub fn stop<B: Backend + ?Sized>(&mut self, backend: &mut B) {
        if let Err(e) = backend.deactivate() {
            tracing::warn!("deactivate failed: {e}; stopping by any means");
            backend.on_error();
        }
    }

    /// The robot's own e-stop latch follows the controller into `EStop` (it is released by
    /// the reset, see [`Stepper::command`]).
    fn sync_estop<B: Backend + ?Sized>(&mut self, backend: &mut B, controller: &Controller) {
        if controller.phase() != Phase::EStop || self.estop_sent {
            return;
        }
        match backend.estop() {
            Ok(()) => self.estop_sent = true,
            Err(e) => {
                // Tried again at the next step; meanwhile the controller sends STOP.
                tracing::warn!("e-stop latch not delivered: {e}");
                backend.on_error();
            }
        }
    }
}
