//! The bracing and drilling controller: a pure, deterministic state machine (paper section
//! "Control Strategy"). It takes the time, a sensor frame and commands, and returns setpoints and
//! events; it never reads a clock, a socket or a file.
//!
//! - [`config`]: thresholds, speeds, margins, and their validation (each phase's motion time
//!   among them); `config_error` why one is refused, `handover_config` the hand-over's part.
//! - [`timeouts`]: each phase's time-out, derived from stroke and speed.
//! - `commands`: which command is valid in which phase, and what it starts.
//! - `phases`: what each phase commands and when it ends.
//! - `fleet`: what the fleet tells the controller: a holder required for `release`, resupplies,
//!   the needs (kept by [`needs`]).
//! - `drilling`: the drill phases: thrust regulated within the brace's capacity, the side legs
//!   held at their preload, the bit stopped before a leg leaves the rock, the preload given back
//!   after each hole (toy-plant tests in `drilling_tests`).
//! - `contact_watch`: contact loss, force collapse, creep and sliding tips in every bracing
//!   phase.
//! - [`faults`]: broken-sensor detection.
//! - [`needs`]: consumables below their thresholds, raised and met.
//! - [`events`]: the numbered event outbox, the one event counter of a run.
//!
//! The controller owns the goals: their ids, their states and outcomes (the current or last
//! goal's [`GoalStatus`] is in [`Status`]) and the sequence numbers of every event, its own and
//! the notes of the shell that drives it ([`Controller::note`]). A shell publishes these and keeps
//! no copy.
//! - [`handover`]: the load-transfer check while the deployment robot eases its grip.
//! - [`compliance`]: how far a leg may re-extend in a hand-over, from the compliance model.

pub mod compliance;
pub mod config;
mod config_error;
pub mod events;
pub mod faults;
pub mod handover;
mod handover_config;
pub mod needs;
pub mod timeouts;

mod commands;
mod contact_watch;
mod drilling;
#[cfg(test)]
mod drilling_tests;
mod fleet;
#[cfg(test)]
mod fleet_tests;
#[cfg(test)]
mod goal_tests;
#[cfg(test)]
mod handover_tests;
#[cfg(test)]
mod lag_tests;
mod phases;
mod start;
#[cfg(test)]
mod tests;

pub use config::{ConfigError, ControllerConfig};
pub use events::{EventLog, Logged, Note};
pub use faults::{MonitorSettings, SensorMonitor, SensorRanges};
pub use handover::{HandOverConfig, HolderLink};
pub use needs::NeedsConfig;
pub use timeouts::Timeouts;

use stinger_proto::fleet::Need;
use stinger_proto::mission::{
    Command, DrillArgs, Event, EventKind, FaultReason, GoalId, GoalOutcome, Phase, SafetyHalt, Verb,
};
use stinger_proto::wire::{AgentEvent, GoalStatus};
use stinger_proto::{Consumables, HolderReport, RobotSpec, SensorFrame, Setpoints};

/// What the backend delivered this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Input<'a> {
    /// A fresh sensor frame.
    Frame(&'a SensorFrame),
    /// The backend reports its link down.
    LinkLost,
    /// The link is up but no new frame arrived since the last step: only time advances (the
    /// link time-out runs), the robot keeps the last command.
    NoFrame,
}

/// A goal the controller is working on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveGoal {
    /// Its id.
    pub id: GoalId,
    /// The command that started it.
    pub verb: Verb,
    /// The drill's arguments, for a drill goal.
    pub drill: Option<DrillArgs>,
}

/// What the controller tracks for each leg.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegState {
    /// Low-pass filtered force.
    pub force_n: f64,
    /// Filtered rate of the filtered force.
    pub force_rate_n_per_s: f64,
    /// Touched rock in initial bracing (and stopped).
    pub contact: bool,
    /// When the leg first touched rock in this initial bracing.
    pub touched_at_s: Option<f64>,
    /// Held the hard threshold for the sustain time in hard bracing (and stopped).
    pub hard_braced: bool,
    /// When the force last rose above the hard threshold in hard bracing.
    pub above_hard_since_s: Option<f64>,
    /// Length when the leg last stopped, for creep detection.
    pub held_length_m: Option<f64>,
    /// Re-extending while drilling because the force sagged towards the contact threshold.
    pub rebracing: bool,
    /// While the leg extends in contact: the length and force where its force last rose, so
    /// an extension that gains no force shows as a tip sliding along the rock.
    pub slide_ref: Option<(f64, f64)>,
    /// When the filtered force was last at or above the contact threshold.
    pub in_contact_s: Option<f64>,
    /// Since when the force has held the contact (cleared once it falls to `contact_lost_n`).
    pub contact_since_s: Option<f64>,
    /// A paced creep (lagging force readings) rests until then before its next move.
    pub creep_rest_until_s: Option<f64>,
}

/// A read-only view of the controller, for status reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// Current phase.
    pub phase: Phase,
    /// When the phase started.
    pub phase_start_s: f64,
    /// The goal being worked on.
    pub goal: Option<ActiveGoal>,
    /// The current goal, or the last one once it ended, as status reports it.
    pub goal_status: Option<GoalStatus>,
    /// The fault that holds the controller in `Fault`.
    pub fault: Option<FaultReason>,
    /// Filtered leg forces, indexed by `Leg`.
    pub leg_force_n: [f64; 3],
    /// Filtered bit force.
    pub bit_force_n: f64,
    /// Legs in contact, indexed by `Leg`.
    pub leg_contact: [bool; 3],
    /// Legs hard-braced, indexed by `Leg`.
    pub leg_hard_braced: [bool; 3],
    /// Consumables below their thresholds now.
    pub needs: Vec<Need>,
}

/// The bracing and drilling state machine.
#[derive(Debug, Clone)]
pub struct Controller {
    config: ControllerConfig,
    spec: RobotSpec,
    phase: Phase,
    phase_start_s: f64,
    time_s: f64,
    goal: Option<ActiveGoal>,
    /// The current or last goal, with its state and outcome.
    goal_status: Option<GoalStatus>,
    next_goal: u64,
    side_targets_rad: [f64; 2],
    legs: [LegState; 3],
    bit_force_n: f64,
    filters_primed: bool,
    fault: Option<FaultReason>,
    halt: Option<SafetyHalt>,
    /// When the last leg touched in initial bracing (the settle dwell starts).
    all_contact_s: Option<f64>,
    /// Best (smallest) error of each side joint in opening and when it was reached.
    opening_best_err_rad: [Option<(f64, f64)>; 2],
    /// When the bit touched rock (the thrust ramp starts).
    bit_contact_s: Option<f64>,
    /// The drill state of the current drill goal.
    drill: drilling::DrillState,
    /// Thrust the brace can take, from the plan; `None`: the controller estimates it.
    thrust_capacity_n: Option<f64>,
    /// The capacity set for the agent's run (a planned scenario); a brace without its own
    /// capacity falls back to it.
    planned_thrust_capacity_n: Option<f64>,
    /// The brace's preload: the legs' forces when its first hole started (after the hand-over);
    /// every hole ends back at it, so the next starts from the same brace.
    brace_preload_n: Option<[f64; 3]>,
    /// `release` needs a holder's full grip while a leg is out or loaded (the holder reports
    /// over the fleet interface: nothing guarantees one holds the robot).
    holder_required: bool,
    /// Full levels of the consumables, from the backend (`None`: no needs).
    full_consumables: Option<Consumables>,
    /// How late the force readings arrive (the backend's `force_lag_s`; 0: current): touched
    /// legs then ease into the contact band in paced steps.
    force_lag_s: f64,
    /// Consumables below their thresholds now.
    needs: Vec<Need>,
    monitor: SensorMonitor,
    events: EventLog,
    last_frame: Option<SensorFrame>,
    last_fresh_s: f64,
    /// The last input was `LinkLost`.
    link_down: bool,
    last_setpoints: Setpoints,
    /// What the holder (the deployment robot's grip) is asked and reports.
    holder: HolderLink,
    /// The hand-over under way, if any.
    handover: Option<handover::HandOver>,
    /// The phase that returned `last_setpoints` (a command since then voids them).
    setpoints_phase: Phase,
    /// Since when the firmware's watchdog bit has been set in every frame.
    watchdog_since_s: Option<f64>,
}

impl Controller {
    /// A controller in `Stowed`, after validating `config` against `spec`.
    pub fn new(config: ControllerConfig, spec: RobotSpec) -> Result<Self, ConfigError> {
        config.validate(&spec)?;
        let monitor = SensorMonitor::new(MonitorSettings {
            ranges: SensorRanges::from_spec(&spec),
            freeze_s: config.sensor_freeze_s,
            force_noise_expected: config.force_noise_expected,
            force_freeze_frames: config.force_freeze_frames,
            encoder_jump_rad: config.encoder_jump_rad,
            min_supply_voltage_v: config.min_supply_voltage_v,
        });
        Ok(Self {
            side_targets_rad: config.open_angle_rad,
            config,
            spec,
            phase: Phase::Stowed,
            phase_start_s: 0.0,
            time_s: 0.0,
            goal: None,
            goal_status: None,
            next_goal: 1,
            legs: [LegState::default(); 3],
            bit_force_n: 0.0,
            filters_primed: false,
            fault: None,
            halt: None,
            all_contact_s: None,
            bit_contact_s: None,
            drill: drilling::DrillState::default(),
            thrust_capacity_n: None,
            planned_thrust_capacity_n: None,
            brace_preload_n: None,
            holder_required: false,
            full_consumables: None,
            force_lag_s: 0.0,
            needs: Vec::new(),
            opening_best_err_rad: [None; 2],
            monitor,
            events: EventLog::default(),
            last_frame: None,
            last_fresh_s: 0.0,
            link_down: false,
            last_setpoints: Setpoints::STOP,
            holder: HolderLink::default(),
            handover: None,
            setpoints_phase: Phase::Stowed,
            watchdog_since_s: None,
        })
    }

    /// Set the drill thrust the brace can take (the planner's statics), or `None` to let the
    /// controller estimate it from the measured leg forces. Refused: nothing changes.
    pub fn set_thrust_capacity_n(&mut self, capacity_n: Option<f64>) -> Result<(), ConfigError> {
        if let Some(v) = capacity_n {
            if !(v > 0.0 && v.is_finite()) {
                return Err(ConfigError::OutOfRange {
                    field: "thrust_capacity_n",
                    value: v,
                    allowed: "a finite number > 0".into(),
                });
            }
        }
        self.thrust_capacity_n = capacity_n;
        self.planned_thrust_capacity_n = capacity_n;
        Ok(())
    }

    /// The thrust capacity in force (the last brace's, else the plan's), if any.
    pub fn thrust_capacity_n(&self) -> Option<f64> {
        self.thrust_capacity_n
    }

    /// Depth drilled in the current (or last) drill goal.
    pub fn drill_depth_m(&self) -> f64 {
        self.drill.depth_m
    }

    /// The configuration in force.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The robot description in force.
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The fault holding the controller in `Fault`, if any.
    pub fn fault(&self) -> Option<FaultReason> {
        self.fault
    }

    /// A snapshot for status reports.
    pub fn status(&self) -> Status {
        Status {
            phase: self.phase,
            phase_start_s: self.phase_start_s,
            goal: self.goal,
            goal_status: self.goal_status.clone(),
            fault: self.fault,
            leg_force_n: self.legs.map(|l| l.force_n),
            bit_force_n: self.bit_force_n,
            leg_contact: self.legs.map(|l| l.contact),
            leg_hard_braced: self.legs.map(|l| l.hard_braced),
            needs: self.needs.clone(),
        }
    }

    /// The holder reports the share of its full grip it carries now (1 grips, 0 let go) and how
    /// far it felt the body move. A driver calls it whenever the holder (the simulator's, or the
    /// fleet's deployment robot) reports; a robot nobody reports for has no hand-over. A load
    /// fraction outside 0..=1 is clamped; a report with NaN in it is ignored.
    pub fn holder_reported(&mut self, report: HolderReport) {
        if report.load_fraction.is_nan() || report.moved_m.is_nan() {
            return;
        }
        self.holder.reported = Some(report.load_fraction.clamp(0.0, 1.0));
        self.holder.moved_m = report.moved_m.max(0.0);
        needs::update_hold(self);
    }

    /// The holder is gone (its last report no longer counts): as if none had reported. A
    /// `release` that needs a holder is refused again, and a hand-over waiting for the holder
    /// faults once its time-out passes (`HolderSilent`): nothing lets go on a dead holder's word.
    pub fn holder_lost(&mut self) {
        let carrying = self.holder.reported.is_some_and(|f| f > 0.0);
        self.holder.reported = None;
        self.holder.moved_m = 0.0;
        needs::update_hold(self);
        // Gone before the hand-over proved the brace holds without it: no bracing on as if
        // nobody had held the body (which would skip the hand-over), no drilling on it.
        let bracing = matches!(
            self.phase,
            Phase::InitialBracing | Phase::HardBracing | Phase::HandingOver
        );
        if carrying && bracing {
            self.go_fault(FaultReason::HolderLost { phase: self.phase });
        }
    }

    /// The share of its grip the controller asks of the holder, if it has asked anything.
    pub fn holder_request(&self) -> Option<f64> {
        self.holder.requested.map(|(f, _)| f)
    }

    /// The holder's link as the controller sees it.
    pub fn holder(&self) -> HolderLink {
        self.holder
    }

    /// The setpoints returned by the last step.
    pub fn last_setpoints(&self) -> &Setpoints {
        &self.last_setpoints
    }

    /// The current goal, or the last one once it ended.
    pub fn goal_status(&self) -> Option<&GoalStatus> {
        self.goal_status.as_ref()
    }

    /// Numbers an event of the shell (an agent starting or stopping) in the controller's event
    /// sequence, at the controller's time; returns its sequence number. Drain it with
    /// [`Self::drain_logged`].
    pub fn note(&mut self, event: AgentEvent) -> u64 {
        self.events.note(self.time_s, event)
    }

    /// Take the events and notes produced since the last drain, in sequence order.
    pub fn drain_logged(&mut self) -> Vec<Logged> {
        self.events.drain_all()
    }

    /// Events produced since the last drain, oldest first.
    pub fn pending_events(&self) -> &[Event] {
        self.events.pending()
    }

    /// Take the events produced since the last drain, oldest first.
    pub fn drain_events(&mut self) -> std::vec::Drain<'_, Event> {
        self.events.drain()
    }

    /// Apply a command at `time_s`. Accepted: the goal id for commands that run over time
    /// (open, brace, drill, release), `None` for the others. Refused: nothing changed.
    pub fn command(&mut self, time_s: f64, command: Command) -> Result<Option<GoalId>, Rejection> {
        commands::apply(self, time_s, command)
    }

    /// One control step at `time_s`: check the input, advance the phase, return the setpoints
    /// for the backend. `time_s` must not go backwards (a backwards time is ignored: the step
    /// repeats the last setpoints' safe version, `STOP`).
    pub fn step(&mut self, time_s: f64, input: Input<'_>) -> Setpoints {
        if !(time_s.is_finite() && time_s >= self.time_s) {
            self.last_setpoints = Setpoints::STOP;
            return Setpoints::STOP;
        }
        let dt_s = time_s - self.time_s;
        self.time_s = time_s;
        let setpoints = match input {
            Input::LinkLost => {
                self.link_down = true;
                self.go_fault(FaultReason::LinkLost { phase: self.phase });
                Setpoints::STOP
            }
            Input::Frame(frame) => self.step_frame(dt_s, frame),
            Input::NoFrame => self.step_no_frame(),
        };
        // The safe phases never move a motor, whatever the phase logic said.
        let setpoints = if matches!(self.phase, Phase::Fault | Phase::EStop) {
            Setpoints::STOP
        } else {
            setpoints
        };
        self.last_setpoints = setpoints;
        self.setpoints_phase = self.phase;
        setpoints
    }

    /// Take what the backend declares about its sensors: a quantised, quiet load cell may
    /// repeat a reading exactly, so the frozen-force check needs noisy sensors.
    pub fn take_sensor_traits(&mut self, traits: &crate::backend::SensorTraits) {
        self.monitor
            .set_force_noise_expected(self.config.force_noise_expected && traits.force_noisy);
        self.full_consumables = traits.full_consumables;
        self.force_lag_s = traits.force_lag_s.max(0.0);
    }

    fn step_no_frame(&mut self) -> Setpoints {
        if self.last_frame.is_some() && self.time_s - self.last_fresh_s > self.config.link_timeout_s
        {
            self.go_fault(FaultReason::LinkLost { phase: self.phase });
            return Setpoints::STOP;
        }
        if self.last_frame.is_none() || self.phase != self.setpoints_phase {
            return Setpoints::STOP;
        }
        self.last_setpoints
    }

    fn step_frame(&mut self, dt_s: f64, frame: &SensorFrame) -> Setpoints {
        self.link_down = false;
        let fresh = self
            .last_frame
            .is_none_or(|last| frame.time_s > last.time_s);
        if fresh {
            self.last_fresh_s = self.time_s;
        } else if self.time_s - self.last_fresh_s > self.config.link_timeout_s {
            self.go_fault(FaultReason::LinkLost { phase: self.phase });
        }
        let in_contact = self.legs.map(|l| l.contact);
        let sensor_fault = self
            .monitor
            .check(frame, &self.last_setpoints, in_contact, self.phase);
        let first = self.last_frame.is_none();
        self.last_frame = Some(*frame);
        if let Some(reason) = sensor_fault {
            self.go_fault(reason);
            return Setpoints::STOP;
        }
        self.filter(dt_s, frame);
        needs::update(self, frame.consumables);
        if first && start::from_sensed_state(self, frame) {
            return Setpoints::STOP;
        }
        if let Some(reason) = start::firmware_fault(self, frame, self.time_s) {
            self.go_fault(reason);
            return Setpoints::STOP;
        }
        if matches!(self.phase, Phase::Fault | Phase::EStop) {
            return Setpoints::STOP;
        }
        phases::step(self, frame)
    }

    fn filter(&mut self, dt_s: f64, frame: &SensorFrame) {
        if !self.filters_primed {
            for (leg, f) in self.legs.iter_mut().zip(frame.leg_force_n) {
                leg.force_n = f;
                leg.force_rate_n_per_s = 0.0;
            }
            self.bit_force_n = frame.drill.bit_force_n;
            self.filters_primed = true;
            return;
        }
        if dt_s <= 0.0 {
            return;
        }
        let a = dt_s / (self.config.force_filter_tau_s + dt_s);
        // The rate is filtered more slowly, so sensor noise does not look like a slip.
        let a_rate = dt_s / (5.0 * self.config.force_filter_tau_s + dt_s);
        for (leg, f) in self.legs.iter_mut().zip(frame.leg_force_n) {
            let previous = leg.force_n;
            leg.force_n += a * (f - leg.force_n);
            let rate = (leg.force_n - previous) / dt_s;
            leg.force_rate_n_per_s += a_rate * (rate - leg.force_rate_n_per_s);
        }
        self.bit_force_n += a * (frame.drill.bit_force_n - self.bit_force_n);
    }

    fn emit(&mut self, kind: EventKind) {
        self.events.push(self.time_s, kind);
    }

    fn set_phase(&mut self, to: Phase) {
        if to == self.phase {
            return;
        }
        self.opening_best_err_rad = [None; 2];
        let from = self.phase;
        if from == Phase::HandingOver && !matches!(to, Phase::HardBracing | Phase::Braced) {
            handover::interrupted(self);
        }
        self.phase = to;
        self.phase_start_s = self.time_s;
        self.emit(EventKind::PhaseChanged { from, to });
    }

    fn finish_goal(&mut self, outcome: GoalOutcome) {
        if let Some(goal) = self.goal.take() {
            self.goal_status = Some(GoalStatus::finished(goal.id, goal.verb, outcome));
            self.emit(EventKind::GoalFinished {
                goal_id: goal.id,
                verb: goal.verb,
                outcome,
            });
        }
    }

    /// Enter `Fault` with `reason` (the first fault wins; a later one is not reported).
    fn go_fault(&mut self, reason: FaultReason) {
        if self.phase == Phase::Fault {
            return;
        }
        needs::on_fault(self, &reason);
        self.fault = Some(reason);
        self.emit(EventKind::Fault { reason });
        self.finish_goal(GoalOutcome::Failed { fault: reason });
        self.set_phase(Phase::Fault);
    }

    /// Where the robot settles when a goal stops early or a stop is cleared.
    fn rest_phase(&self) -> Phase {
        if self.legs.iter().all(|l| l.hard_braced) {
            return Phase::Braced;
        }
        let stowed = self.last_frame.is_some_and(|f| {
            let legs_in = f
                .leg_length_m
                .iter()
                .all(|l| *l <= self.spec.legs.min_length_m + 0.01);
            let folded = f
                .side_angle_rad
                .iter()
                .all(|a| *a <= self.config.stow_angle_rad + 0.1);
            legs_in && folded
        });
        if stowed {
            Phase::Stowed
        } else {
            Phase::Open
        }
    }

    fn new_goal(&mut self, verb: Verb, drill: Option<DrillArgs>) -> GoalId {
        let id = GoalId(self.next_goal);
        self.next_goal += 1;
        self.goal = Some(ActiveGoal { id, verb, drill });
        self.goal_status = Some(GoalStatus::accepted(id, verb));
        self.emit(EventKind::GoalAccepted { goal_id: id, verb });
        id
    }
}

pub use stinger_proto::mission::Rejection;
