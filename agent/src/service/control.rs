//! The control loop on its own thread, at a fixed wall-clock rate. Each tick takes the queued
//! commands (never waiting for one), runs the [`Stepper`] as its [`Pacing`] says (the simulator:
//! `time_scale` steps per tick; hardware: one step per poll), then hands the latest status, events and telemetry to the publishers through
//! channels that never block it: status is a latest-value cell, telemetry a bounded queue that
//! drops when full, events an unbounded queue (they are few and must not be lost).
//!
//! At rest (the simulator only: no motion, no goal, no event pending, nobody subscribed to
//! telemetry) the thread wakes at the rest rate instead of every tick and runs the ticks that
//! fell due in one go ([`pace`]): every control step still runs, in order, so the world and
//! the controller pass through the very states they would at full rate; a request wakes it at
//! once (the ticks due first, so it lands at the same mission time).

use std::collections::VecDeque;
use std::sync::mpsc as std_mpsc;
use std::time::{Duration, Instant};

use stinger_proto::fleet::{
    HolderArgs, ResupplyArgs, SimGrip, SimGripReport, SimPlace, SimRefill, SimWorldReport,
};
use stinger_proto::mission::{Command, GoalId, Phase, Rejection};
use stinger_proto::wire::{
    AgentEvent, EventMessage, LinkHealth, Rejected, StatusReport, TelemetrySample,
};
use stinger_proto::SensorFrame;
use tokio::sync::{mpsc, oneshot, watch};

use super::report;
use stinger_control::holder_bind::HolderBinding;
use stinger_proto::fleet::HOLDER_STALE_AFTER_S;

mod holder;
pub mod pace;
mod serve;
#[cfg(test)]
mod tests;
mod zone;
use pace::{Due, TickClock};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use stinger_control::backend::{Backend, LinkHealth as BackendLink};
use stinger_control::controller::{Controller, Logged};
use stinger_control::{Pacing, Stepper};

/// How many tick periods the jitter statistics look back over.
const PERIOD_WINDOW: usize = 1000;
/// Longest wall-clock time the shutdown waits for an abort to settle.
const SHUTDOWN_SETTLE: Duration = Duration::from_secs(3);

/// What the service asks of the control loop.
pub enum Request {
    /// Apply a command; the answer comes back on `reply` within one tick.
    Command {
        /// The decoded command.
        command: Command,
        /// Where the controller's answer goes.
        reply: oneshot::Sender<Result<Option<GoalId>, Rejection>>,
    },
    /// A holder's report (`cmd/holder`, checked); answered within one tick.
    Holder {
        /// The report.
        args: HolderArgs,
        /// Accepted, or why not.
        reply: oneshot::Sender<Result<(), Rejected>>,
    },
    /// A holder's liveliness token went away (`{ns}/deployer/{id}`): if it is the holder
    /// last heard, its report no longer counts.
    HolderGone {
        /// The holder's id.
        holder_id: String,
    },
    /// A support robot's announcement (`cmd/resupply`, checked).
    Resupply {
        /// The announcement.
        args: ResupplyArgs,
        /// Accepted, or the controller's refusal.
        reply: oneshot::Sender<Result<(), Rejection>>,
    },
    /// An act on the simulated world (`sim/stinger/{id}/...`), applied between steps.
    World {
        /// What to do.
        act: WorldAct,
        /// The world's answer, or why not.
        reply: oneshot::Sender<Result<WorldAnswer, Rejected>>,
    },
    /// A zone order (checked): the robot's answer within one tick.
    Zone {
        /// The zone.
        zone: String,
        /// Stop or clear.
        action: stinger_proto::zone::ZoneAction,
        /// The order.
        order: stinger_proto::zone::ZoneOrder,
        /// The answer, or why not.
        reply: oneshot::Sender<Result<stinger_proto::zone::ZoneAnswer, Rejected>>,
    },
    /// The fences the robot keeps (for a robot starting, `{ns}/zone/fences`).
    Fences {
        /// Where they go.
        reply: oneshot::Sender<Vec<stinger_proto::zone::Fence>>,
    },
    /// Stop drilling, hold the brace, publish the last status and events, and end.
    Shutdown {
        /// Why (for the last event).
        reason: String,
    },
}

impl Request {
    /// True for a stop (`estop`, a zone stop): served before the ticks that fell due at rest,
    /// so it lands within the wake, not after a burst of owed steps (the ticks still run, with
    /// the motors stopped).
    fn is_stop(&self) -> bool {
        match self {
            Request::Command { command, .. } => matches!(command, Command::Estop),
            Request::Zone { action, .. } => *action == stinger_proto::zone::ZoneAction::Stop,
            _ => false,
        }
    }
}

/// What the fleet's simulated robots do to the simulated world.
#[derive(Debug, Clone, PartialEq)]
pub enum WorldAct {
    /// `place`.
    Place(SimPlace),
    /// `grip`.
    Grip(SimGrip),
    /// `refill`.
    Refill(SimRefill),
}

/// The simulated world's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorldAnswer {
    /// After `place` or `refill`.
    World(SimWorldReport),
    /// After `grip`.
    Grip(SimGripReport),
}

/// Where the loop's results go.
pub struct Outputs {
    /// The latest status.
    pub status: watch::Sender<StatusReport>,
    /// Events, in order.
    pub events: mpsc::UnboundedSender<EventMessage>,
    /// Telemetry samples; full means dropped.
    pub telemetry: mpsc::Sender<TelemetrySample>,
    /// True while anyone subscribes to telemetry (the loop then keeps its full tick at rest,
    /// so a watcher gets every tick's sample).
    pub telemetry_watched: Arc<AtomicBool>,
    /// Queries the queryables shed under load (status `link.queries_shed`).
    pub queries_shed: Arc<AtomicU64>,
}

/// The loop's fixed parameters.
#[derive(Debug, Clone)]
pub struct LoopParams {
    /// The robot's id, for status.
    pub robot_id: String,
    /// Backend kind, for status.
    pub backend_name: String,
    /// How the loop paces the stepper.
    pub pacing: Pacing,
    /// Nominal control period (time advances by it per step without a frame).
    pub nominal_dt_s: f64,
    /// The holder reports over `cmd/holder/{id}` (`--holder remote`), not the backend.
    pub holder_remote: bool,
    /// How often the loop wakes at rest (`None`: every tick, as on hardware).
    pub rest_hz: Option<f64>,
}

/// The control loop's state, owned by its thread.
pub struct ControlLoop {
    controller: Controller,
    backend: Box<dyn Backend + Send>,
    stepper: Stepper,
    step_events: Vec<Logged>,
    params: LoopParams,
    requests: std_mpsc::Receiver<Request>,
    out: Outputs,
    frame: SensorFrame,
    status_seq: u64,
    step: u64,
    overruns: u64,
    connected: bool,
    periods_s: VecDeque<f64>,
    period_stats: (f64, f64, f64),
    /// The robot's one holder over `cmd/holder/{id}` (`--holder remote`).
    holders: HolderBinding,
    /// Mission time of the bound holder's last report (status `received_s`).
    holder_heard_s: f64,
    /// The last refused (holder, bound holder) pair, said once as an event.
    holder_refused: Option<(String, String)>,
    /// The loop's wall clock, for the holder reports' freshness.
    started: Instant,
    /// Where the holder last said it placed the robot.
    station_m: Option<f64>,
    /// The stopped zones' fences and the zone stop behind the robot's stop.
    zone: stinger_proto::zone::ZoneGuard,
    /// The fractional control steps carried from tick to tick.
    carry: f64,
    /// Wakes of the loop that ran ticks (status `link.wakes`).
    wakes: u64,
    /// Whether the last wake found the robot at rest (status `link.resting`).
    resting: bool,
}

impl ControlLoop {
    /// A loop over `controller` and `backend`, fed by `requests`, publishing into `out`.
    pub fn new(
        controller: Controller,
        backend: Box<dyn Backend + Send>,
        params: LoopParams,
        requests: std_mpsc::Receiver<Request>,
        out: Outputs,
    ) -> Self {
        Self {
            controller,
            backend,
            stepper: Stepper::new(params.nominal_dt_s),
            step_events: Vec::new(),
            params,
            requests,
            out,
            frame: SensorFrame::default(),
            status_seq: 0,
            step: 0,
            overruns: 0,
            connected: false,
            periods_s: VecDeque::with_capacity(PERIOD_WINDOW),
            period_stats: (0.0, 0.0, 0.0),
            holders: HolderBinding::new(HOLDER_STALE_AFTER_S),
            holder_heard_s: 0.0,
            holder_refused: None,
            started: Instant::now(),
            station_m: None,
            zone: Default::default(),
            carry: 0.0,
            wakes: 0,
            resting: false,
        }
    }

    /// Starts the loop on its own thread.
    pub fn spawn(mut self) -> std::io::Result<std::thread::JoinHandle<()>> {
        std::thread::Builder::new()
            .name("stinger-control".into())
            .spawn(move || self.run())
    }

    /// An event of the agent itself: numbered by the controller, among its own, and sent.
    fn note(&mut self, event: AgentEvent) {
        self.controller.note(event);
        self.step_events.extend(self.controller.drain_logged());
        self.forward_events();
    }

    /// One control step: read the backend, step the controller, write the setpoints.
    fn step_once(&mut self) {
        let step = self.stepper.step(
            self.backend.as_mut(),
            &mut self.controller,
            &mut self.step_events,
        );
        if let Some(frame) = step.frame {
            self.frame = frame;
            self.connected = self.backend.link_health() == BackendLink::Up;
        } else if let Some(e) = step.link_error {
            if self.connected {
                tracing::warn!("backend read failed: {e}");
            }
            self.connected = false;
        }
        self.step += 1;
        self.forward_events();
    }

    /// Hands the controller's new events (numbered by it) to the events publisher.
    fn forward_events(&mut self) {
        if self.step_events.is_empty() {
            return;
        }
        let events = std::mem::take(&mut self.step_events);
        // The status cell first, so a client that reads `status` on seeing an event (a goal's
        // result, a phase change) finds the state the event describes, not the tick before.
        self.publish_status();
        let phase = self.controller.phase();
        for event in events {
            let _ = self
                .out
                .events
                .send(report::event_message(event, phase, &self.frame));
        }
    }

    fn apply(&mut self, command: Command) -> Result<Option<GoalId>, Rejection> {
        let result = self.stepper.command(
            self.backend.as_mut(),
            &mut self.controller,
            command,
            &mut self.step_events,
        );
        // Acceptance events (goal accepted, phase changes) go out at once, in order.
        self.forward_events();
        result
    }

    fn publish(&mut self) {
        self.publish_status();
        let sample = TelemetrySample {
            step: self.step,
            phase: self.controller.phase(),
            frame: self.frame,
        };
        // Full queue: the publisher is behind (congestion); drop rather than wait.
        let _ = self.out.telemetry.try_send(sample);
    }

    fn publish_status(&mut self) {
        let (p50, p99, max) = self.period_stats;
        let link = LinkHealth {
            backend: self.params.backend_name.clone(),
            connected: self.connected,
            steps: self.step,
            overruns: self.overruns,
            period_p50_s: p50,
            period_p99_s: p99,
            period_max_s: max,
            counters: self.backend.link_counters(),
            wakes: self.wakes,
            resting: self.resting,
            queries_shed: self.out.queries_shed.load(Ordering::Relaxed),
        };
        let mut status = report::status_report(
            &self.params.robot_id,
            self.status_seq,
            &self.controller.status(),
            &self.frame,
            link,
        );
        status.holder = self.holder_status();
        status.station_m = self.station_m;
        status.zone_stop = self.zone.zone_stop().cloned();
        self.status_seq += 1;
        self.out.status.send_replace(status);
    }

    fn record_period(&mut self, period_s: f64) {
        if self.periods_s.len() == PERIOD_WINDOW {
            self.periods_s.pop_front();
        }
        self.periods_s.push_back(period_s);
        if self.step.is_multiple_of(100) || self.periods_s.len() < 100 {
            let sorted = stinger_node::stats::sorted(self.periods_s.iter().copied().collect());
            let at = |q: f64| stinger_node::stats::percentile(&sorted, q);
            self.period_stats = (at(0.5), at(0.99), at(1.0));
        }
    }

    /// True where the loop may wake at the rest rate: the simulator (a real robot's frames
    /// and its watchdog want every poll), nothing moving or running, no event waiting, and
    /// nobody watching telemetry.
    fn at_rest(&self) -> bool {
        self.params.rest_hz.is_some()
            && !self.controller.phase().is_moving()
            && self.step_events.is_empty()
            && !self
                .controller
                .goal_status()
                .is_some_and(|g| g.state == stinger_proto::wire::GoalState::Active)
            && !self.out.telemetry_watched.load(Ordering::Relaxed)
    }

    /// Runs the ticks a wake found due, each with its control steps; at full rate each tick
    /// publishes, at rest the last one only (nobody watches the samples in between).
    fn run_ticks(&mut self, due: Due, steps_per_tick: f64, resting: bool) {
        if due.overrun {
            self.overruns += 1;
        }
        if due.ticks == 0 {
            return;
        }
        self.wakes += 1;
        self.resting = resting;
        for tick in 0..due.ticks {
            self.carry += steps_per_tick;
            let steps = self.carry.floor();
            self.carry -= steps;
            for _ in 0..steps as u64 {
                self.step_once();
            }
            if !resting || tick + 1 == due.ticks {
                self.holder_tick();
                self.publish();
            }
        }
    }

    fn run(&mut self) {
        if let Err(e) = self
            .stepper
            .start(self.backend.as_mut(), &mut self.controller)
        {
            tracing::error!("backend start failed: {e}");
        }
        self.note(AgentEvent::Started {
            robot_id: self.params.robot_id.clone(),
        });
        let tick_hz = self.params.pacing.tick_hz().unwrap_or(1000.0);
        let steps_per_tick = self.params.pacing.steps_per_tick();
        let period = Duration::from_secs_f64(1.0 / tick_hz);
        let rest_ticks = TickClock::rest_ticks_for(tick_hz, self.params.rest_hz);
        let mut clock = TickClock::new(Instant::now(), period, rest_ticks);
        if let Pacing::WallClock { .. } = self.params.pacing {
            clock = clock.catching_up(pace::SIM_CATCH_UP);
        }
        let mut last_tick = Instant::now();
        let reason = loop {
            let resting = self.at_rest();
            let due = clock.take_due(Instant::now(), resting);
            self.run_ticks(due, steps_per_tick, resting);
            let now = Instant::now();
            // The jitter statistics are the full-rate tick's: a rest period is no late tick.
            if !resting {
                self.record_period((now - last_tick).as_secs_f64());
            }
            last_tick = now;
            // Wait for the next wake on the request queue, so a command is applied (and
            // answered) as soon as it comes, between ticks, instead of at the next tick.
            if let Some(reason) = self.serve_requests(&mut clock, steps_per_tick) {
                break reason;
            }
        };
        self.shut_down(reason, period, steps_per_tick);
    }

    /// Stop drilling and hold the brace: abort what moves, let the abort settle (at the normal
    /// pace, for a bounded time), then stop every motor and say so.
    fn shut_down(&mut self, reason: String, period: Duration, steps_per_tick: f64) {
        if self.controller.phase().is_moving() {
            if let Err(r) = self.apply(Command::Abort) {
                tracing::warn!("shutdown abort refused: {r}");
            }
            let until = Instant::now() + SHUTDOWN_SETTLE;
            let steps = steps_per_tick.ceil().max(1.0) as u64;
            while self.controller.phase() == Phase::Aborting && Instant::now() < until {
                for _ in 0..steps {
                    self.step_once();
                }
                self.publish();
                std::thread::sleep(period);
            }
        }
        // The backend's lifecycle stops every motor (or its error path, if that fails).
        self.stepper.stop(self.backend.as_mut());
        self.note(AgentEvent::Stopping { reason });
        self.publish();
    }
}
