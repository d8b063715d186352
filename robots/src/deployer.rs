//! The deployment robot's shell: its model ([`stinger_fleet::deployer::Deployer`]) and what
//! its actions do on the network. The grip and placement are the simulated world's
//! (`SimWorld`: `sim/stinger/{id}/...`); what it says to the Stinger goes on the Stinger's
//! interface (`cmd/holder/{id}`, in order and repeated while it grips: `holder_line`); while it holds a Stinger it follows that Stinger's events for the
//! hand-over's requests (`holder_requested`, `brace_verified`).

use std::collections::HashSet;
use std::sync::{Arc, Mutex};

use stinger_client::{ClientError, Fleet, Robot, SimWorld};
use stinger_fleet::deployer::{
    Action, ActionResult, Deployer, DeployerCommand, DeployerStatus, DeployerVerb, StingerSaid,
    StingerView,
};
use stinger_fleet::robot::RobotEventMessage;
use stinger_proto::codec::Format;
use stinger_proto::mission::{EventKind, GoalId};
use stinger_proto::wire::{AgentEvent, EventBody, Rejected};
use stinger_proto::zone::Fence;
use stinger_proto::RobotSpec;
use tokio::sync::mpsc;

use stinger_node::shell::{Boxed, Model, Msg, Role};

use crate::again::{again_on_no_reply, done_or_failed};

/// A command with what the shell fetched for it.
pub struct Prepared {
    command: DeployerCommand,
    view: Option<StingerView>,
    spec: Option<RobotSpec>,
}

/// An answer or a followed Stinger's words.
pub enum Input {
    /// An action's answer.
    Done(u64, ActionResult),
    /// What a Stinger said on its events.
    Said(StingerSaid),
}

/// The deployer model as its node drives it (the model is `stinger-fleet`'s, the node
/// runtime `stinger-node`'s: the trait is implemented here, between them).
pub struct DeployerModel(pub Deployer);

impl Model for DeployerModel {
    type Command = Prepared;
    type Action = Action;
    type Input = Input;
    type Status = DeployerStatus;
    type Event = RobotEventMessage;

    fn command(&mut self, c: Prepared) -> Result<Option<GoalId>, Rejected> {
        self.0.command(c.command, c.view.as_ref(), c.spec.as_ref())
    }
    fn input(&mut self, input: Input) {
        match input {
            Input::Done(token, result) => self.0.done(token, result),
            Input::Said(said) => self.0.stinger_said(said),
        }
    }
    fn step(&mut self, dt_s: f64) {
        self.0.step(dt_s)
    }
    fn take_actions(&mut self) -> Vec<Action> {
        self.0.take_actions()
    }
    fn event_seq(event: &RobotEventMessage) -> u64 {
        event.seq
    }

    fn take_events(&mut self) -> Vec<RobotEventMessage> {
        self.0.take_events()
    }
    fn status(&self, seq: u64, zone_stop: Option<&Fence>) -> DeployerStatus {
        DeployerStatus {
            seq,
            zone_stop: zone_stop.cloned(),
            ..self.0.status()
        }
    }
    fn stopping(&mut self, reason: &str) {
        self.0.stopping(reason)
    }
    fn station_m(&self) -> Option<f64> {
        Some(self.0.station_m())
    }
    fn is_stopped(&self) -> bool {
        self.0.is_stopped()
    }
    fn zone_event(&mut self, event: stinger_proto::zone::ZoneEvent) {
        self.0.zone_event(event)
    }
    fn take_lease_requests(&mut self) -> Vec<stinger_proto::zone::lease::LeaseRequest> {
        self.0.take_lease_requests()
    }
    fn lease_answer(&mut self, answer: &stinger_proto::zone::lease::LeaseAnswer) {
        self.0.lease_answer(answer)
    }
}

/// The deployment robot's network side.
pub struct DeployerRole {
    fleet: Fleet,
    following: Arc<Mutex<HashSet<String>>>,
    holder_lines: crate::holder_line::HolderLines,
}

impl DeployerRole {
    /// The role on a fleet session.
    pub fn new(fleet: Fleet) -> Self {
        Self {
            fleet,
            following: Arc::new(Mutex::new(HashSet::new())),
            holder_lines: Default::default(),
        }
    }

    fn robot(&self, id: &str) -> Result<Robot, ClientError> {
        self.fleet.robot(id)
    }

    fn world(&self, id: &str) -> Result<SimWorld, ClientError> {
        SimWorld::new(self.fleet.session().clone(), self.fleet.namespace(), id)
    }
}

/// A Stinger's view from its status, `None` when it does not answer.
async fn view_of(robot: Result<Robot, ClientError>) -> Option<StingerView> {
    let status = robot.ok()?.status().await.ok()?;
    let station_m = status.station_m;
    Some(StingerView::of(&status, station_m))
}

impl Role for DeployerRole {
    type Model = DeployerModel;
    type Decoded = DeployerCommand;

    fn decode(
        &self,
        verb: &str,
        bytes: &[u8],
        format: Format,
    ) -> Result<DeployerCommand, Rejected> {
        DeployerCommand::decode(DeployerVerb::parse(verb)?, bytes, format)
    }

    fn prepare(&self, command: DeployerCommand, status: DeployerStatus) -> Boxed<Prepared> {
        let held = status.holding.map(|h| h.stinger);
        // The Stinger the command concerns: the one named by `grip`, else the one held.
        let about = match &command {
            DeployerCommand::Grip(a) => Some(a.stinger.clone()),
            DeployerCommand::Lift | DeployerCommand::Place(_) => held,
            _ => None,
        };
        let robot = about.map(|id| self.robot(&id));
        let wants_spec = matches!(command, DeployerCommand::Place(_));
        let wants_view = matches!(command, DeployerCommand::Grip(_) | DeployerCommand::Lift);
        Box::pin(async move {
            let (mut view, mut spec) = (None, None);
            if let Some(robot) = robot {
                if wants_view {
                    view = view_of(robot).await;
                } else if wants_spec {
                    // The carried Stinger's own description; the default robot if it is silent.
                    if let Ok(r) = robot {
                        spec = r.config().await.ok().map(|c| c.spec);
                    }
                }
            }
            Prepared {
                command,
                view,
                spec,
            }
        })
    }

    fn act(&self, action: Action, back: mpsc::UnboundedSender<Msg<DeployerModel>>) {
        if let Action::Follow { stinger } = action {
            return self.follow(stinger, back);
        }
        let done = move |token, result| {
            let _ = back.send(Msg::Input(Input::Done(token, result)));
        };
        match action {
            Action::Follow { .. } => {}
            Action::SimPlace {
                token,
                stinger,
                place,
            } => {
                let world = self.world(&stinger);
                tokio::spawn(async move {
                    let r = match world {
                        Ok(w) => again_on_no_reply(|| w.place(&place)).await.map(drop),
                        Err(e) => Err(e),
                    };
                    done(token, done_or_failed(r));
                });
            }
            Action::SimGrip {
                token,
                stinger,
                grip,
            } => {
                let world = self.world(&stinger);
                tokio::spawn(async move {
                    let r = match world {
                        Ok(w) => again_on_no_reply(|| w.grip(grip)).await,
                        Err(e) => Err(e),
                    };
                    done(
                        token,
                        match r {
                            Ok(report) => ActionResult::Grip(report),
                            Err(e) => ActionResult::Failed(e.to_string()),
                        },
                    );
                });
            }
            Action::Holder {
                token,
                stinger,
                args,
            } => {
                // In order, and repeated while it grips (`holder_line`).
                let robot = || self.robot(&stinger).ok();
                let answer = Box::new(move |result| done(token, result));
                self.holder_lines.send(&stinger, robot, args, answer);
            }
        }
    }
}

impl DeployerRole {
    /// Follows `stinger`'s events (once per Stinger for the robot's life): only what it says
    /// after the robot began to follow counts, never the history a late joiner is given.
    fn follow(&self, stinger: String, back: mpsc::UnboundedSender<Msg<DeployerModel>>) {
        let Ok(mut following) = self.following.lock() else {
            return;
        };
        if !following.insert(stinger.clone()) {
            return;
        }
        drop(following);
        let Ok(robot) = self.robot(&stinger) else {
            return;
        };
        let following = self.following.clone();
        tokio::spawn(async move {
            follow_events(robot, &stinger, back).await;
            if let Ok(mut f) = following.lock() {
                f.remove(&stinger);
            }
        });
    }
}

/// Forwards a Stinger's hand-over events to the model loop until its stream ends.
async fn follow_events(
    robot: Robot,
    stinger: &str,
    back: mpsc::UnboundedSender<Msg<DeployerModel>>,
) {
    let mut events = match robot.events().await {
        Ok(e) => e,
        Err(e) => {
            tracing::warn!(%stinger, "cannot follow its events: {e}");
            return;
        }
    };
    // Subscribed first, then the newest number in its history: whatever is numbered after it
    // is new. Everything up to it happened before this robot cared.
    let mut fresh = Fresh::after(
        robot
            .recent_events()
            .await
            .ok()
            .and_then(|h| h.last().map(|e| e.seq)),
    );
    loop {
        let e = match events.next().await {
            Ok(e) => e,
            Err(ClientError::EventsMissed { count }) => {
                tracing::warn!(%stinger, count, "events lost for good");
                continue;
            }
            Err(e) => {
                tracing::info!(%stinger, "no longer following: {e}");
                return;
            }
        };
        let started = matches!(e.event, EventBody::Agent(AgentEvent::Started { .. }));
        if !fresh.is_new(e.seq, started) {
            continue;
        }
        let said = match e.event {
            EventBody::Controller(EventKind::HolderRequested { load_fraction }) => {
                StingerSaid::HolderRequested {
                    stinger: stinger.to_string(),
                    load_fraction,
                }
            }
            EventBody::Controller(EventKind::BraceVerified) => StingerSaid::BraceVerified {
                stinger: stinger.to_string(),
            },
            _ => continue,
        };
        if back.send(Msg::Input(Input::Said(said))).is_err() {
            return;
        }
    }
}

/// Which of a followed Stinger's events are new: those numbered after the newest in its
/// history when the robot began to follow, and, once past that history, every run a restarted
/// agent begins (its `started` is numbered 0 again).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Fresh {
    newest: Option<u64>,
    caught_up: bool,
}

impl Fresh {
    /// New after `newest` (`None`: no history known, everything is new).
    fn after(newest: Option<u64>) -> Fresh {
        Fresh {
            newest,
            caught_up: newest.is_none(),
        }
    }

    fn is_new(&mut self, seq: u64, started: bool) -> bool {
        match self.newest {
            Some(n) if started && self.caught_up && seq < n => {}
            Some(n) if seq <= n => {
                self.caught_up |= seq == n;
                return false;
            }
            _ => {}
        }
        self.newest = Some(seq);
        self.caught_up = true;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::Fresh;

    #[test]
    fn only_events_after_the_history_count_and_a_restart_begins_anew() {
        let mut f = Fresh::after(Some(5));
        // The history replayed: its `started` at 0 is no restart.
        assert!(!f.is_new(0, true));
        assert!((1..=5).all(|s| !f.is_new(s, false)));
        assert!(f.is_new(6, false));
        assert!(!f.is_new(6, false), "each once");
        // The agent restarted: numbered from 0 again.
        assert!(f.is_new(0, true));
        assert!(f.is_new(1, false));
        let mut none = Fresh::after(None);
        assert!(none.is_new(0, true) && none.is_new(1, false));
    }
}
