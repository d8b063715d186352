//! [`Support`]: the support robot's model (`docs/fleet.md`, "The support robot"). It keeps a
//! queue of jobs (a Stinger and the supplies it lacks), served one at a time in order of
//! arrival: each Stinger's `status.needs` raises them by itself (auto-serving), `serve` adds
//! them by hand. For each it drives to the Stinger, announces the resupply to it
//! (`cmd/resupply`: retried while the Stinger moves or drills), swaps for a while, refills the
//! world, and says so. A supply out of stock is fetched from the depot first.
//!
//! Pure: stepped with `dt`; what it needs done comes out as [`SupportAction`]s with tokens, and
//! their answers come back through [`Support::done`].

mod commands;
pub mod wire;

use std::collections::{HashSet, VecDeque};

use stinger_proto::fleet::{ResupplyArgs, SimRefill, Supply};
use stinger_proto::mission::GoalId;
use stinger_proto::wire::{RejectCode, Rejected, WIRE_VERSION};

use crate::drive::{Drive, DriveSpec, DriveStep};
use crate::mine::Mine;
use crate::robot::{
    refuse, wrong_state, Journal, RobotEvent, RobotEventMessage, RobotOutcome, Running,
};
pub use wire::{Job, ServeArgs, StingerNeeds, Stock, SupportCommand, SupportStatus, SupportVerb};

/// The support robot's timings, stock and drive.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SupportConfig {
    /// Drive and battery.
    pub drive: DriveSpec,
    /// What it carries when full (and restocks to at the depot).
    pub stock: Stock,
    /// Swapping or refilling one supply, seconds.
    pub swap_s: f64,
    /// Wait before announcing again when a Stinger refused (it moved or drilled), seconds.
    pub retry_s: f64,
    /// Announcements refused before the job fails.
    pub max_attempts: u32,
    /// Serve the needs in Stingers' status by itself.
    pub auto_serve: bool,
}

impl Default for SupportConfig {
    fn default() -> Self {
        SupportConfig {
            drive: DriveSpec::default(),
            stock: Stock::default(),
            swap_s: 10.0,
            retry_s: 5.0,
            max_attempts: 120,
            auto_serve: true,
        }
    }
}

/// Something the shell must do; its answer comes back with the same token.
#[derive(Debug, Clone, PartialEq)]
pub enum SupportAction {
    /// `stinger/{id}/cmd/resupply`.
    Resupply {
        /// Answer token.
        token: u64,
        /// The Stinger.
        stinger: String,
        /// The announcement.
        args: ResupplyArgs,
    },
    /// `sim/stinger/{id}/refill`.
    SimRefill {
        /// Answer token.
        token: u64,
        /// The Stinger.
        stinger: String,
        /// What the world refills.
        refill: SimRefill,
    },
}

/// The answer to a [`SupportAction`].
#[derive(Debug, Clone, PartialEq)]
pub enum SupportResult {
    /// Done.
    Done,
    /// The Stinger refused.
    Rejected(Rejected),
    /// It failed otherwise, in words.
    Failed(String),
}

#[derive(Debug, Clone, PartialEq)]
enum Step {
    Restock,
    Drive,
    Announce { token: u64, attempt: u32 },
    Wait { until_s: f64, attempt: u32 },
    Swap { until_s: f64 },
    Refill { token: u64 },
}

#[derive(Debug, Clone, PartialEq)]
struct Active {
    job: Job,
    running: Running,
    station_m: f64,
    step: Step,
}

/// The support robot.
#[derive(Debug, Clone)]
pub struct Support {
    id: String,
    config: SupportConfig,
    mine: Mine,
    drive: Drive,
    time_s: f64,
    state: &'static str,
    state_since_s: f64,
    e_stopped: bool,
    stock: Stock,
    queue: VecDeque<(Job, Running)>,
    active: Option<Active>,
    /// Where each Stinger was last seen, metres.
    stations: Vec<(String, Option<f64>)>,
    /// Needs served whose Stinger still lists them (not raised again until it stops).
    served_pending: HashSet<(String, Supply)>,
    served: u64,
    journal: Journal,
    actions: Vec<SupportAction>,
    next_token: u64,
}

impl Support {
    /// A support robot `id` in `mine`, at its depot, full; logs `started`.
    pub fn new(id: &str, config: SupportConfig, mine: Mine) -> Support {
        let mut s = Support {
            id: id.to_string(),
            drive: Drive::new(config.drive, mine.depot_station_m),
            stock: config.stock,
            config,
            mine,
            time_s: 0.0,
            state: "idle",
            state_since_s: 0.0,
            e_stopped: false,
            queue: VecDeque::new(),
            active: None,
            stations: Vec::new(),
            served_pending: HashSet::new(),
            served: 0,
            journal: Journal::default(),
            actions: Vec::new(),
            next_token: 0,
        };
        s.journal.log(
            0.0,
            "idle",
            RobotEvent::Started {
                robot_id: id.to_string(),
            },
        );
        s
    }

    /// Model time, seconds.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Holds the lane zones of its mine's drift before it drives (`docs/fleet.md`, "Zone
    /// leases"), waiting up to `wait_s` of model time for a zone another robot holds.
    pub fn reserving_zones(mut self, wait_s: f64) -> Self {
        let lanes = crate::traffic::lanes::Lanes::new(self.mine.drift(), wait_s);
        self.drive.lanes = Some(lanes);
        self
    }

    /// What its shell must do with its zone leases (taken).
    pub fn take_lease_requests(&mut self) -> Vec<stinger_proto::zone::lease::LeaseRequest> {
        self.drive.take_lease_requests()
    }

    /// The shell's answer to a zone claim.
    pub fn lease_answer(&mut self, answer: &stinger_proto::zone::lease::LeaseAnswer) {
        self.drive.lease_answer(answer);
    }

    /// The actions to carry out (taken).
    pub fn take_actions(&mut self) -> Vec<SupportAction> {
        std::mem::take(&mut self.actions)
    }

    /// The events logged since the last call (taken).
    pub fn take_events(&mut self) -> Vec<RobotEventMessage> {
        self.journal.take_events()
    }

    fn token(&mut self) -> u64 {
        self.next_token += 1;
        self.next_token
    }

    fn log(&mut self, event: RobotEvent) {
        self.journal.log(self.time_s, self.state, event);
    }

    fn derive_state(&self) -> &'static str {
        if self.e_stopped {
            return "e_stop";
        }
        match self.active.as_ref().map(|a| &a.step) {
            None => "idle",
            Some(Step::Restock) => "restocking",
            Some(Step::Drive) => "driving",
            Some(Step::Announce { .. } | Step::Wait { .. }) => "waiting",
            Some(Step::Swap { .. } | Step::Refill { .. }) => "resupplying",
        }
    }

    fn update_state(&mut self) {
        let now = self.derive_state();
        if now != self.state {
            let from = self.state;
            self.state = now;
            self.state_since_s = self.time_s;
            self.log(RobotEvent::StateChanged {
                from: from.to_string(),
                to: now.to_string(),
            });
        }
    }

    fn station_of(&self, stinger: &str) -> Option<f64> {
        self.stations
            .iter()
            .find(|(s, _)| s == stinger)
            .and_then(|(_, at)| *at)
    }

    /// Queues a job as a goal; returns its id.
    fn enqueue(&mut self, stinger: String, supplies: Vec<Supply>, auto: bool) -> GoalId {
        let running = self.journal.accept(self.time_s, self.state, "serve");
        let job = Job {
            goal_id: running.goal_id,
            stinger,
            supplies,
            auto,
        };
        self.queue.push_back((job, running.clone()));
        running.goal_id
    }

    /// What a Stinger's status says it lacks: new needs are queued (with `need_received`).
    pub fn observe(&mut self, seen: StingerNeeds) {
        match self.stations.iter_mut().find(|(s, _)| *s == seen.stinger) {
            Some(entry) => entry.1 = seen.station_m.or(entry.1),
            None => self.stations.push((seen.stinger.clone(), seen.station_m)),
        }
        let stinger = seen.stinger.clone();
        self.served_pending
            .retain(|(s, supply)| *s != stinger || seen.needs.iter().any(|n| n.supply == *supply));
        if !self.config.auto_serve || self.e_stopped {
            return;
        }
        // A hold is a deployment robot's to meet, not a support robot's.
        for need in seen.needs.into_iter().filter(|n| n.supply.is_consumable()) {
            let key = (stinger.clone(), need.supply);
            let planned = self.served_pending.contains(&key)
                || self
                    .active
                    .iter()
                    .map(|a| &a.job)
                    .chain(self.queue.iter().map(|(j, _)| j))
                    .any(|j| j.stinger == stinger && j.supplies.contains(&need.supply));
            if planned {
                continue;
            }
            self.log(RobotEvent::NeedReceived {
                stinger: stinger.clone(),
                need,
            });
            // A need joins the Stinger's job still waiting in the queue, if it has one.
            match self
                .queue
                .iter_mut()
                .find(|(j, _)| j.stinger == stinger && j.auto)
            {
                Some((job, _)) => job.supplies.push(need.supply),
                None => {
                    self.enqueue(stinger.clone(), vec![need.supply], true);
                }
            }
        }
        self.start_next();
        self.update_state();
    }

    fn end(&mut self, running: Running, outcome: RobotOutcome) {
        let state = self.derive_state();
        self.journal.finish(self.time_s, state, running, outcome);
    }

    /// Ends the active job and starts the next.
    fn finish_active(&mut self, outcome: RobotOutcome) {
        self.drive.halt();
        if let Some(a) = self.active.take() {
            if matches!(outcome, RobotOutcome::Succeeded { .. }) {
                self.served += 1;
            }
            self.end(a.running, outcome);
        }
        self.start_next();
    }

    /// Starts the first queued job when none runs.
    fn start_next(&mut self) {
        if self.active.is_some() || self.e_stopped {
            return;
        }
        let Some((job, running)) = self.queue.pop_front() else {
            return;
        };
        let station_m = self
            .station_of(&job.stinger)
            .unwrap_or(self.mine.depot_station_m)
            .clamp(0.0, self.mine.length_m);
        let short = job.supplies.iter().any(|s| self.stock.of(*s) == 0);
        let step = if short {
            self.drive.go_to(self.mine.depot_station_m);
            Step::Restock
        } else {
            self.drive.go_to(station_m);
            Step::Drive
        };
        self.active = Some(Active {
            job,
            running,
            station_m,
            step,
        });
    }

    /// Advances the model by `dt_s`.
    pub fn step(&mut self, dt_s: f64) {
        let dt = dt_s.max(0.0);
        self.time_s += dt;
        if self.e_stopped {
            self.update_state();
            return;
        }
        let at_depot = self.drive.is_at(self.mine.depot_station_m);
        match self.drive.step(dt, at_depot) {
            DriveStep::Arrived => {
                let station_m = self.drive.station_m;
                self.log(RobotEvent::Arrived { station_m });
                self.arrived();
            }
            DriveStep::BatteryEmpty => {
                let at = self.drive.station_m;
                self.finish_active(RobotOutcome::Failed {
                    reason: format!("battery empty at {at:.2} m"),
                    plan_refused: None,
                });
            }
            DriveStep::NoWay(why) => {
                self.finish_active(RobotOutcome::Failed {
                    reason: format!("no way: {why}"),
                    plan_refused: None,
                });
            }
            DriveStep::Moving | DriveStep::Still => {}
        }
        self.timers();
        self.update_state();
    }

    fn arrived(&mut self) {
        let Some((step, stinger, planned_m)) = self
            .active
            .as_ref()
            .map(|a| (a.step.clone(), a.job.stinger.clone(), a.station_m))
        else {
            return;
        };
        // The Stinger may have been moved meanwhile: follow it.
        let now_at = self.station_of(&stinger).unwrap_or(planned_m);
        match step {
            Step::Restock => {
                self.stock = self.config.stock;
                self.set_step(Step::Drive, Some(now_at));
            }
            Step::Drive if (now_at - planned_m).abs() > 0.5 => {
                self.set_step(Step::Drive, Some(now_at));
            }
            Step::Drive => self.announce(0),
            _ => {}
        }
    }

    /// Sets the active job's step; with a station, drives there.
    fn set_step(&mut self, step: Step, drive_to: Option<f64>) {
        if let Some(a) = self.active.as_mut() {
            a.step = step;
            if let Some(to) = drive_to {
                a.station_m = to;
                self.drive.go_to(to);
            }
        }
    }

    fn announce(&mut self, attempt: u32) {
        let token = self.token();
        let by = self.id.clone();
        let Some(a) = self.active.as_mut() else {
            return;
        };
        a.step = Step::Announce { token, attempt };
        self.actions.push(SupportAction::Resupply {
            token,
            stinger: a.job.stinger.clone(),
            args: ResupplyArgs {
                by,
                supplies: a.job.supplies.clone(),
            },
        });
    }

    fn timers(&mut self) {
        let now = self.time_s;
        let Some(a) = self.active.as_ref() else {
            return;
        };
        match a.step {
            Step::Wait { until_s, attempt } if now >= until_s => self.announce(attempt),
            Step::Swap { until_s } if now >= until_s => {
                let token = self.token();
                let Some(a) = self.active.as_mut() else {
                    return;
                };
                a.step = Step::Refill { token };
                self.actions.push(SupportAction::SimRefill {
                    token,
                    stinger: a.job.stinger.clone(),
                    refill: SimRefill {
                        supplies: a.job.supplies.clone(),
                    },
                });
            }
            _ => {}
        }
    }

    /// The answer to the action with `token`; stale answers are dropped.
    pub fn done(&mut self, token: u64, result: SupportResult) {
        let now = self.time_s;
        let Some(a) = self.active.as_mut() else {
            return;
        };
        match (a.step.clone(), result) {
            (Step::Announce { token: t, .. }, SupportResult::Done) if t == token => {
                let n = a.job.supplies.len() as f64;
                a.step = Step::Swap {
                    until_s: now + self.config.swap_s * n,
                };
            }
            (Step::Announce { token: t, attempt }, SupportResult::Rejected(r))
                if t == token && r.code == RejectCode::WrongPhase =>
            {
                if attempt + 1 >= self.config.max_attempts {
                    let why = format!(
                        "{} refused the resupply {} times: {}",
                        a.job.stinger,
                        attempt + 1,
                        r.reason
                    );
                    self.finish_active(RobotOutcome::Failed {
                        reason: why,
                        plan_refused: None,
                    });
                } else {
                    a.step = Step::Wait {
                        until_s: now + self.config.retry_s,
                        attempt: attempt + 1,
                    };
                }
            }
            (Step::Refill { token: t }, SupportResult::Done) if t == token => {
                let job = a.job.clone();
                let station_m = self.drive.station_m;
                for s in &job.supplies {
                    self.stock.take(*s);
                    self.served_pending.insert((job.stinger.clone(), *s));
                }
                self.log(RobotEvent::Resupplied {
                    stinger: job.stinger,
                    supplies: job.supplies,
                    station_m,
                });
                self.finish_active(RobotOutcome::Succeeded { plan: None });
            }
            (Step::Announce { token: t, .. } | Step::Refill { token: t }, other) if t == token => {
                let why = match other {
                    SupportResult::Rejected(r) => format!("refused: {r}"),
                    SupportResult::Failed(f) => f,
                    SupportResult::Done => "answered out of turn".into(),
                };
                let stinger = a.job.stinger.clone();
                self.finish_active(RobotOutcome::Failed {
                    reason: format!("resupply of {stinger}: {why}"),
                    plan_refused: None,
                });
            }
            _ => {}
        }
        self.update_state();
    }

    /// The status as the robot publishes it (`seq` is the shell's).
    pub fn status(&self) -> SupportStatus {
        SupportStatus {
            wire_version: WIRE_VERSION,
            robot_id: self.id.clone(),
            seq: 0,
            time_s: self.time_s,
            state: self.state.to_string(),
            state_since_s: self.state_since_s,
            goal: self.journal.goal().cloned(),
            mine: self.mine.name.clone(),
            station_m: self.drive.station_m,
            speed_mps: self.drive.speed_mps,
            target_station_m: self.drive.target_m,
            zones_held: self.drive.zones_held(),
            waiting_for_way: self.drive.waiting_for_way(),
            battery_wh: self.drive.battery_wh,
            battery_fraction: self.drive.battery_fraction(),
            odometer_m: self.drive.odometer_m,
            stock: self.stock,
            serving: self.active.as_ref().map(|a| a.job.clone()),
            queue: self.queue.iter().map(|(j, _)| j.clone()).collect(),
            served: self.served,
            auto_serve: self.config.auto_serve,
            zone_stop: None,
        }
    }

    /// Whether it is stopped (`estop`, until `reset`).
    pub fn is_stopped(&self) -> bool {
        self.e_stopped
    }

    /// Where it stands along the drift, metres (what a zone stop is judged by).
    pub fn station_m(&self) -> f64 {
        self.drive.station_m
    }

    /// A zone order heard, or a stopped zone come into: logged, and when it stops the robot
    /// now, stopped as by `estop` (its goal ends, it stays stopped until `reset`).
    pub fn zone_event(&mut self, event: stinger_proto::zone::ZoneEvent) {
        let stop = event.stopped_now;
        self.log(RobotEvent::Zone(event));
        if stop {
            // Estop is never refused.
            let _ = self.command(SupportCommand::Estop);
        }
    }

    /// Logs `stopping`: the last event of the run.
    pub fn stopping(&mut self, reason: &str) {
        self.drive.halt();
        self.log(RobotEvent::Stopping {
            reason: reason.to_string(),
        });
    }
}
