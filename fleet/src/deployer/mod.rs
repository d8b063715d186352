//! [`Deployer`]: the deployment robot's model (`docs/fleet.md`, "The deployment robot"). It
//! drives along the tunnel ([`Drive`]), grips, lifts, carries and places one Stinger at a time,
//! plans each placement with the bracing planner for the site's section, and follows the
//! Stinger's hand-over: it eases its grip only when the Stinger asks and lets go only on
//! `brace_verified`. It never lifts a Stinger with a leg out or loaded or the bit turning.
//!
//! Pure: stepped with `dt`; what it needs done in the world or said to a Stinger comes out as
//! [`Action`]s with tokens, and their answers come back through [`Deployer::done`].

mod commands;
mod config;
mod handover;
pub mod wire;

use std::collections::VecDeque;

use stinger_proto::fleet::{HolderArgs, SimGrip, SimGripReport, SimPlace};
use stinger_proto::wire::WIRE_VERSION;
use stinger_proto::RobotSpec;

use crate::drive::{Drive, DriveStep};
use crate::mine::Mine;
use crate::robot::{Journal, PlacedPlan, RobotEvent, RobotEventMessage, RobotOutcome, Running};
pub use config::{arm_flags, DeployerConfig};
pub use wire::{
    DeployerCommand, DeployerStatus, DeployerVerb, GotoArgs, GripArgs, Holding, PlaceArgs,
    StingerView,
};

/// Something the shell must do for the model; its answer comes back with the same token.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Follow this Stinger's events (its hand-over requests), if not already.
    Follow {
        /// The Stinger.
        stinger: String,
    },
    /// `sim/stinger/{id}/place`: the world puts the body in the section at the pose.
    SimPlace {
        /// Answer token.
        token: u64,
        /// The Stinger.
        stinger: String,
        /// What the world is asked.
        place: SimPlace,
    },
    /// `sim/stinger/{id}/grip`: the world's grip; answers a report.
    SimGrip {
        /// Answer token.
        token: u64,
        /// The Stinger.
        stinger: String,
        /// What the grip does.
        grip: SimGrip,
    },
    /// `stinger/{id}/cmd/holder`: tell the Stinger how much of it the grip carries.
    Holder {
        /// Answer token.
        token: u64,
        /// The Stinger.
        stinger: String,
        /// The report.
        args: HolderArgs,
    },
}

/// The answer to an [`Action`].
#[derive(Debug, Clone, PartialEq)]
pub enum ActionResult {
    /// Done (place, holder).
    Done,
    /// The world's grip reported.
    Grip(SimGripReport),
    /// It failed, in words.
    Failed(String),
}

/// What a Stinger the robot follows said.
#[derive(Debug, Clone, PartialEq)]
pub enum StingerSaid {
    /// `holder_requested {load_fraction}`.
    HolderRequested {
        /// The Stinger.
        stinger: String,
        /// Share of the load asked.
        load_fraction: f64,
    },
    /// `brace_verified`: its legs alone carry it.
    BraceVerified {
        /// The Stinger.
        stinger: String,
    },
}

#[derive(Debug, Clone, PartialEq)]
enum GripStep {
    Drive,
    Closing { until_s: f64 },
    World { token: u64 },
    Report { token: u64 },
}

#[derive(Debug, Clone, PartialEq)]
enum PlaceStep {
    Drive,
    SettingDown { until_s: f64 },
    World { token: u64 },
    Report { token: u64 },
}

#[derive(Debug, Clone, PartialEq)]
enum Task {
    Goto,
    Grip {
        stinger: String,
        station_m: f64,
        step: GripStep,
    },
    Lift {
        until_s: f64,
    },
    Place {
        site: String,
        /// The hole asked (depth, thrust), where it overrides the site's.
        hole: (Option<f64>, Option<f64>),
        /// The pattern's alignments (empty: one hole on the up axis).
        holes_rad: Vec<f64>,
        spec: Box<RobotSpec>,
        plan: Option<Box<PlacedPlan>>,
        place: Option<SimPlace>,
        step: PlaceStep,
    },
}

#[derive(Debug, Clone, PartialEq)]
struct Goal {
    running: Running,
    task: Task,
}

/// A step of the hand-over being carried out: the world's grip, then the report to the Stinger.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Easing {
    World { token: u64, load_fraction: f64 },
    Report { token: u64, report: SimGripReport },
}

/// The deployment robot.
#[derive(Debug, Clone)]
pub struct Deployer {
    id: String,
    config: DeployerConfig,
    mine: Mine,
    /// The mine's digest, computed once.
    mine_digest: String,
    drive: Drive,
    time_s: f64,
    state: &'static str,
    state_since_s: f64,
    e_stopped: bool,
    goal: Option<Goal>,
    holding: Option<Holding>,
    plan: Option<PlacedPlan>,
    requests: VecDeque<f64>,
    easing: Option<Easing>,
    journal: Journal,
    actions: Vec<Action>,
    next_token: u64,
}

/// The states `goto`, `grip`, `lift` and `place` are valid in (with their own conditions).
const GOAL_STATES: &str = "idle";

impl Deployer {
    /// A deployment robot `id` in `mine`, at its depot with a full battery; logs `started`.
    pub fn new(id: &str, config: DeployerConfig, mine: Mine) -> Deployer {
        let drive = Drive::new(config.drive, mine.depot_station_m);
        let mine_digest = mine.digest();
        let mut d = Deployer {
            id: id.to_string(),
            config,
            mine,
            mine_digest,
            drive,
            time_s: 0.0,
            state: "idle",
            state_since_s: 0.0,
            e_stopped: false,
            goal: None,
            holding: None,
            plan: None,
            requests: VecDeque::new(),
            easing: None,
            journal: Journal::default(),
            actions: Vec::new(),
            next_token: 0,
        };
        d.journal.log(
            0.0,
            "idle",
            RobotEvent::Started {
                robot_id: id.to_string(),
            },
        );
        d
    }

    /// Its configuration (the arm it plans with).
    pub fn config(&self) -> &DeployerConfig {
        &self.config
    }

    /// Its mine.
    pub fn mine(&self) -> &Mine {
        &self.mine
    }

    /// The Stinger it grips, if any.
    pub fn holding(&self) -> Option<&Holding> {
        self.holding.as_ref()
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

    /// The actions to carry out, oldest first (taken).
    pub fn take_actions(&mut self) -> Vec<Action> {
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

    /// The state name the robot is in now.
    fn derive_state(&self) -> &'static str {
        if self.e_stopped {
            return "e_stop";
        }
        match self.goal.as_ref().map(|g| &g.task) {
            Some(Task::Goto) => "driving",
            Some(Task::Grip { step, .. }) => match step {
                GripStep::Drive => "driving",
                _ => "gripping",
            },
            Some(Task::Lift { .. }) => "lifting",
            Some(Task::Place { step, .. }) => match step {
                PlaceStep::Drive => "driving",
                _ => "placing",
            },
            None => match &self.holding {
                Some(h) if !h.lifted => "holding",
                _ => "idle",
            },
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

    fn finish(&mut self, outcome: RobotOutcome) {
        if let Some(goal) = self.goal.take() {
            self.drive.halt();
            let state = self.derive_state();
            self.journal
                .finish(self.time_s, state, goal.running, outcome);
        }
    }

    fn fail(&mut self, reason: String) {
        self.finish(RobotOutcome::Failed {
            reason,
            plan_refused: None,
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
        let driving = self.drive.target_m.is_some();
        match self.drive.step(dt, at_depot && self.holding.is_none()) {
            DriveStep::Arrived => {
                let station_m = self.drive.station_m;
                self.log(RobotEvent::Arrived { station_m });
                self.arrived();
            }
            DriveStep::BatteryEmpty => {
                let at = self.drive.station_m;
                self.fail(format!("battery empty at {at:.2} m"));
            }
            DriveStep::NoWay(why) => self.fail(format!("no way: {why}")),
            DriveStep::Moving | DriveStep::Still => {}
        }
        if self.holding.is_some() && !driving {
            self.drive.battery_wh =
                (self.drive.battery_wh - self.config.hold_drain_wh_per_s * dt).max(0.0);
        }
        self.timers();
        self.next_easing();
        self.update_state();
    }

    /// A goal's drive reached its target.
    fn arrived(&mut self) {
        let until_s = self.time_s + self.config.grip_s;
        match self.goal.as_ref().map(|g| &g.task) {
            Some(Task::Goto) => self.finish(RobotOutcome::Succeeded { plan: None }),
            Some(Task::Grip { .. }) => self.set_grip_step(GripStep::Closing { until_s }),
            Some(Task::Place { .. }) => self.plan_placement(self.config.set_down_s),
            Some(Task::Lift { .. }) | None => {}
        }
    }

    /// Timed steps that ran out.
    fn timers(&mut self) {
        let now = self.time_s;
        let Some(goal) = self.goal.as_ref() else {
            return;
        };
        match &goal.task {
            Task::Grip {
                stinger,
                step: GripStep::Closing { until_s },
                ..
            } if now >= *until_s => {
                let (stinger, token) = (stinger.clone(), self.token());
                self.actions.push(Action::SimGrip {
                    token,
                    stinger,
                    grip: SimGrip::Grip,
                });
                self.set_grip_step(GripStep::World { token });
            }
            Task::Lift { until_s } if now >= *until_s => {
                let stinger = match self.holding.as_mut() {
                    Some(h) => {
                        h.lifted = true;
                        h.stinger.clone()
                    }
                    None => return self.fail("the Stinger is gone from the arm".into()),
                };
                self.log(RobotEvent::Lifted { stinger });
                self.finish(RobotOutcome::Succeeded { plan: None });
            }
            Task::Place {
                place: Some(place),
                step: PlaceStep::SettingDown { until_s },
                ..
            } if now >= *until_s => {
                let place = place.clone();
                let token = self.token();
                let stinger = self
                    .holding
                    .as_ref()
                    .map(|h| h.stinger.clone())
                    .unwrap_or_default();
                self.actions.push(Action::SimPlace {
                    token,
                    stinger,
                    place,
                });
                self.set_place_step(PlaceStep::World { token });
            }
            _ => {}
        }
    }

    fn set_grip_step(&mut self, next: GripStep) {
        if let Some(Goal {
            task: Task::Grip { step, .. },
            ..
        }) = self.goal.as_mut()
        {
            *step = next;
        }
    }

    fn set_place_step(&mut self, next: PlaceStep) {
        if let Some(Goal {
            task: Task::Place { step, .. },
            ..
        }) = self.goal.as_mut()
        {
            *step = next;
        }
    }

    /// The answer to the action with `token`; answers nobody waits for any more are dropped.
    pub fn done(&mut self, token: u64, result: ActionResult) {
        if let ActionResult::Failed(why) = &result {
            tracing::warn!(token, "action failed: {why}");
        }
        self.goal_done(token, &result);
        self.easing_done(token, &result);
        self.update_state();
    }

    fn goal_done(&mut self, token: u64, result: &ActionResult) {
        let Some(goal) = self.goal.as_ref() else {
            return;
        };
        match goal.task.clone() {
            Task::Grip {
                stinger,
                station_m,
                step,
            } => match (step, result) {
                (GripStep::World { token: t }, ActionResult::Grip(report)) if t == token => {
                    let token = self.holder_action(&stinger, report.load_fraction, 0.0, station_m);
                    self.set_grip_step(GripStep::Report { token });
                }
                (GripStep::Report { token: t }, ActionResult::Done) if t == token => {
                    self.holding = Some(Holding {
                        stinger: stinger.clone(),
                        lifted: false,
                        load_fraction: 1.0,
                        station_m,
                    });
                    self.log(RobotEvent::Gripped { stinger, station_m });
                    self.finish(RobotOutcome::Succeeded { plan: None });
                }
                (GripStep::World { token: t } | GripStep::Report { token: t }, r) if t == token => {
                    self.fail(format!("grip of {stinger}: {}", result_words(r)));
                }
                _ => {}
            },
            Task::Place { plan, step, .. } => match (step, result) {
                (PlaceStep::World { token: t }, ActionResult::Done) if t == token => {
                    let (stinger, station_m) = match (&self.holding, &plan) {
                        (Some(h), Some(p)) => (h.stinger.clone(), p.station_m),
                        _ => return self.fail("nothing to place".into()),
                    };
                    let token = self.holder_action(&stinger, 1.0, 0.0, station_m);
                    self.set_place_step(PlaceStep::Report { token });
                }
                (PlaceStep::Report { token: t }, ActionResult::Done) if t == token => {
                    let Some(plan) = plan else { return };
                    let Some(h) = self.holding.as_mut() else {
                        return;
                    };
                    h.lifted = false;
                    h.load_fraction = 1.0;
                    h.station_m = plan.station_m;
                    let stinger = h.stinger.clone();
                    self.plan = Some((*plan).clone());
                    self.log(RobotEvent::Placed {
                        stinger,
                        plan: (*plan).clone(),
                    });
                    self.finish(RobotOutcome::Succeeded { plan: Some(*plan) });
                }
                (PlaceStep::World { token: t } | PlaceStep::Report { token: t }, r)
                    if t == token =>
                {
                    self.fail(format!("placing at site: {}", result_words(r)));
                }
                _ => {}
            },
            Task::Goto | Task::Lift { .. } => {}
        }
    }

    /// The status as the robot publishes it (`seq` is the shell's).
    pub fn status(&self) -> DeployerStatus {
        DeployerStatus {
            wire_version: WIRE_VERSION,
            robot_id: self.id.clone(),
            seq: 0,
            time_s: self.time_s,
            state: self.state.to_string(),
            state_since_s: self.state_since_s,
            goal: self.journal.goal().cloned(),
            mine: self.mine.name.clone(),
            mine_digest: self.mine_digest.clone(),
            arm: self.config.arm,
            station_m: self.drive.station_m,
            speed_mps: self.drive.speed_mps,
            target_station_m: self.drive.target_m,
            zones_held: self.drive.zones_held(),
            waiting_for_way: self.drive.waiting_for_way(),
            battery_wh: self.drive.battery_wh,
            battery_fraction: self.drive.battery_fraction(),
            odometer_m: self.drive.odometer_m,
            holding: self.holding.clone(),
            plan: self.plan.clone(),
            running_goal: self.goal.as_ref().map(|g| g.running.goal_id),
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
            let _ = self.command(DeployerCommand::Estop, None, None);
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

fn result_words(r: &ActionResult) -> String {
    match r {
        ActionResult::Done => "done out of turn".into(),
        ActionResult::Grip(g) => format!("unexpected grip report {:.2}", g.load_fraction),
        ActionResult::Failed(why) => why.clone(),
    }
}
