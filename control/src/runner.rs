//! [`Runner`]: the headless mission runner. It drives the [`Stepper`] in lockstep (as fast as
//! the CPU allows), feeds a plan of commands one after another, and records phases, events and a
//! force time series. No Tokio, no Zenoh, no clock: a 120 s mission runs in well under a second.

use std::collections::VecDeque;

use serde::Serialize;
use stinger_proto::mission::{Command, DrillArgs, Event, FaultReason, Phase, Rejection};
use stinger_proto::{SensorFrame, Setpoints};

use crate::backend::Backend;
use crate::controller::{Controller, Logged};
use crate::stepper::Stepper;

/// How a run is stepped and recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Nominal control period: time advances by it per step without a frame (link lost).
    pub dt_s: f64,
    /// Give up (outcome `TimedOut`) after this much mission time.
    pub max_time_s: f64,
    /// Record one sample every this many steps (0: no time series).
    pub sample_every: u32,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            max_time_s: 600.0,
            sample_every: 10,
        }
    }
}

/// The paper's autonomous sequence: brace (opening first), then drill until the target depth or
/// the safety limit.
pub fn paper_plan() -> Vec<Command> {
    vec![
        Command::Brace(Default::default()),
        Command::Drill(DrillArgs {
            depth_m: 0.1,
            thrust_n: 1200.0,
            align_rad: None,
        }),
    ]
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "outcome")]
pub enum Outcome {
    /// Every command of the plan finished and the robot rests (`Braced`, `Open` or `Stowed`).
    Done {
        /// The phase it rests in.
        phase: Phase,
    },
    /// The controller went to `Fault`.
    Fault {
        /// Why.
        reason: FaultReason,
        /// Its human-readable text.
        text: String,
    },
    /// The controller refused a command of the plan.
    Rejected {
        /// The refusal.
        rejection: Rejection,
    },
    /// The robot is in `EStop`.
    EStopped,
    /// The run reached `max_time_s` first.
    TimedOut {
        /// The phase it was in.
        phase: Phase,
    },
}

/// One phase as it happened, with the forces when it ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhaseSpan {
    /// The phase.
    pub phase: Phase,
    /// When it started.
    pub start_s: f64,
    /// How long it lasted.
    pub duration_s: f64,
    /// Leg forces (sensor readings) at its end, indexed by `Leg`.
    pub leg_force_n: [f64; 3],
    /// Bit force at its end.
    pub bit_force_n: f64,
}

/// One recorded instant of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Mission time.
    pub time_s: f64,
    /// Phase after the step.
    pub phase: Phase,
    /// Leg force readings, indexed by `Leg`.
    pub leg_force_n: [f64; 3],
    /// Bit force reading.
    pub bit_force_n: f64,
    /// Leg lengths, indexed by `Leg`.
    pub leg_length_m: [f64; 3],
    /// Side joint angles, indexed by `Side`.
    pub side_angle_rad: [f64; 2],
    /// Drill extension.
    pub drill_extension_m: f64,
    /// Depth drilled.
    pub drill_depth_m: f64,
    /// The bit was commanded to spin.
    pub drill_spin: bool,
}

/// Everything a run produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionReport {
    /// How it ended.
    pub outcome: Outcome,
    /// The phases in order, the last one still open at the end of the run.
    pub phases: Vec<PhaseSpan>,
    /// Every controller event.
    pub events: Vec<Event>,
    /// The force time series.
    pub samples: Vec<Sample>,
    /// Control steps run.
    pub steps: u64,
    /// Mission time at the end.
    pub end_time_s: f64,
}

/// What one step did, for observers (safety invariants, live display).
#[derive(Debug, Clone, Copy)]
pub struct StepView<'a> {
    /// Mission time of the step.
    pub time_s: f64,
    /// The frame read, if the link delivered one.
    pub frame: Option<&'a SensorFrame>,
    /// The setpoints written.
    pub setpoints: &'a Setpoints,
    /// Phase after the step.
    pub phase: Phase,
}

/// Called after every step by a paced run (e.g. a sleep until the next poll of a hardware link);
/// the runner itself never reads a clock.
pub type Pacer = Box<dyn FnMut()>;

/// Steps a backend and a controller through a plan of commands: in lockstep, or paced by the
/// driver's [`Pacer`].
pub struct Runner<B: Backend> {
    pacer: Option<Pacer>,
    backend: B,
    controller: Controller,
    stepper: Stepper,
    plan: VecDeque<Command>,
    options: RunOptions,
    step_events: Vec<Logged>,
    issued_any: bool,
    phases: Vec<PhaseSpan>,
    events: Vec<Event>,
    samples: Vec<Sample>,
    outcome: Option<Outcome>,
}

impl<B: Backend + std::fmt::Debug> std::fmt::Debug for Runner<B> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runner")
            .field("backend", &self.backend)
            .field("phase", &self.controller.phase())
            .field("time_s", &self.stepper.time_s())
            .field("paced", &self.pacer.is_some())
            .finish_non_exhaustive()
    }
}

impl<B: Backend> Runner<B> {
    /// A runner over `backend` (configured and activated here); the plan's first command is
    /// sent on the first step.
    pub fn new(
        mut backend: B,
        mut controller: Controller,
        plan: Vec<Command>,
        options: RunOptions,
    ) -> Result<Self, crate::backend::BackendError> {
        let mut stepper = Stepper::new(options.dt_s);
        stepper.start(&mut backend, &mut controller)?;
        let phase = controller.phase();
        Ok(Self {
            pacer: None,
            backend,
            controller,
            stepper,
            plan: plan.into(),
            options,
            step_events: Vec::new(),
            issued_any: false,
            phases: vec![PhaseSpan {
                phase,
                start_s: 0.0,
                duration_s: 0.0,
                leg_force_n: [0.0; 3],
                bit_force_n: 0.0,
            }],
            events: Vec::new(),
            samples: Vec::new(),
            outcome: None,
        })
    }

    /// Pace the run: `pacer` runs after every step (hardware: wait for the next poll, so steps
    /// without a frame advance time by the nominal period at the wall clock's pace).
    pub fn paced(mut self, pacer: Pacer) -> Self {
        self.pacer = Some(pacer);
        self
    }

    /// The backend (to inject faults, read ground truth).
    pub fn backend(&self) -> &B {
        &self.backend
    }

    /// The backend, mutably.
    pub fn backend_mut(&mut self) -> &mut B {
        &mut self.backend
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// Send a command now, outside the plan (abort, estop, ...).
    pub fn command(
        &mut self,
        command: Command,
    ) -> Result<Option<stinger_proto::mission::GoalId>, Rejection> {
        let r = self.stepper.command(
            &mut self.backend,
            &mut self.controller,
            command,
            &mut self.step_events,
        );
        self.collect_events();
        r
    }

    /// Mission time.
    pub fn time_s(&self) -> f64 {
        self.stepper.time_s()
    }

    /// The controller's events so far, in their order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Control steps run so far.
    pub fn steps(&self) -> u64 {
        self.stepper.steps()
    }

    /// The outcome, once the run has ended.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    fn at_rest(&self) -> bool {
        self.controller.phase().is_at_rest() && self.controller.status().goal.is_none()
    }

    /// One control step; returns the outcome if the run has ended by now. Stepping on after an
    /// end is allowed (the controller keeps running in its rest or safe phase, so a test can
    /// reset a fault and go on); the outcome is judged afresh at every step.
    pub fn step(&mut self) -> Option<&Outcome> {
        self.step_with(&mut |_| {})
    }

    /// One control step, showing it to `observe`.
    pub fn step_with(&mut self, observe: &mut dyn FnMut(&StepView<'_>)) -> Option<&Outcome> {
        if matches!(self.outcome, Some(Outcome::Rejected { .. })) {
            return self.outcome.as_ref();
        }
        if self.at_rest() {
            if let Some(command) = self.plan.pop_front() {
                self.issued_any = true;
                if let Err(rejection) = self.command(command) {
                    self.outcome = Some(Outcome::Rejected { rejection });
                    self.close_last_phase();
                    return self.outcome.as_ref();
                }
            }
        }
        let step = self.stepper.step(
            &mut self.backend,
            &mut self.controller,
            &mut self.step_events,
        );
        if let Some(pace) = self.pacer.as_mut() {
            pace();
        }
        self.collect_events();
        let phase = self.controller.phase();
        observe(&StepView {
            time_s: step.time_s,
            frame: step.frame.as_ref(),
            setpoints: &step.setpoints,
            phase,
        });
        if self.options.sample_every > 0
            && self
                .stepper
                .steps()
                .is_multiple_of(u64::from(self.options.sample_every))
        {
            // The stepper keeps the newest frame (the runner keeps no copy of its own).
            if let Some(f) = self.stepper.last_frame() {
                self.samples.push(Sample {
                    time_s: step.time_s,
                    phase,
                    leg_force_n: f.leg_force_n,
                    bit_force_n: f.drill.bit_force_n,
                    leg_length_m: f.leg_length_m,
                    side_angle_rad: f.side_angle_rad,
                    drill_extension_m: f.drill.extension_m,
                    drill_depth_m: f.drill.depth_m,
                    drill_spin: step.setpoints.drill_spin,
                });
            }
        }
        self.outcome = match phase {
            Phase::Fault => self.controller.fault().map(|reason| Outcome::Fault {
                text: reason.to_string(),
                reason,
            }),
            Phase::EStop => Some(Outcome::EStopped),
            _ if self.issued_any && self.plan.is_empty() && self.at_rest() => {
                Some(Outcome::Done { phase })
            }
            _ if step.time_s >= self.options.max_time_s => Some(Outcome::TimedOut { phase }),
            _ => None,
        };
        if self.outcome.is_some() {
            self.close_last_phase();
        }
        self.outcome.as_ref()
    }

    /// Run until the plan is done, a fault, an estop or the time limit.
    pub fn run(self) -> MissionReport {
        self.run_with(&mut |_| {})
    }

    /// [`Runner::run`], showing every step to `observe`.
    pub fn run_with(mut self, observe: &mut dyn FnMut(&StepView<'_>)) -> MissionReport {
        while self.step_with(observe).is_none() {}
        self.into_report()
    }

    /// The report so far (the outcome is `TimedOut` if the run has not ended). The backend is
    /// deactivated: every motor stopped.
    pub fn into_report(mut self) -> MissionReport {
        self.stepper.stop(&mut self.backend);
        self.close_last_phase();
        let phase = self.controller.phase();
        MissionReport {
            outcome: self.outcome.take().unwrap_or(Outcome::TimedOut { phase }),
            phases: self.phases,
            events: self.events,
            samples: self.samples,
            steps: self.stepper.steps(),
            end_time_s: self.stepper.time_s(),
        }
    }

    fn forces_now(&self) -> ([f64; 3], f64) {
        self.stepper
            .last_frame()
            .map(|f| (f.leg_force_n, f.drill.bit_force_n))
            .unwrap_or(([0.0; 3], 0.0))
    }

    fn close_last_phase(&mut self) {
        let (legs, bit) = self.forces_now();
        if let Some(last) = self.phases.last_mut() {
            last.duration_s = self.stepper.time_s() - last.start_s;
            last.leg_force_n = legs;
            last.bit_force_n = bit;
        }
    }

    fn collect_events(&mut self) {
        // Most steps have none (asked every control step).
        if self.step_events.is_empty() {
            return;
        }
        let (legs, bit) = self.forces_now();
        // The runner has no notes of its own; the controller's events are its record.
        let events = std::mem::take(&mut self.step_events)
            .into_iter()
            .filter_map(|l| match l {
                Logged::Controller(e) => Some(e),
                Logged::Agent(_) => None,
            });
        for event in events {
            if let stinger_proto::mission::EventKind::PhaseChanged { to, .. } = event.kind {
                if let Some(last) = self.phases.last_mut() {
                    last.duration_s = event.time_s - last.start_s;
                    last.leg_force_n = legs;
                    last.bit_force_n = bit;
                }
                self.phases.push(PhaseSpan {
                    phase: to,
                    start_s: event.time_s,
                    duration_s: 0.0,
                    leg_force_n: legs,
                    bit_force_n: bit,
                });
            }
            self.events.push(event);
        }
    }
}
