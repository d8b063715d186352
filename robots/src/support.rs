//! The support robot's shell: its model ([`stinger_fleet::support::Support`]) and what its
//! actions do on the network. It watches every Stinger's status (`{ns}/stinger/*/status`) for
//! `needs` and stations, announces each resupply on the Stinger's interface
//! (`cmd/resupply`) and refills the simulated world (`sim/stinger/{id}/refill`).

use stinger_client::{ClientError, Fleet, SimWorld};
use stinger_fleet::robot::RobotEventMessage;
use stinger_fleet::support::{
    StingerNeeds, Support, SupportAction, SupportCommand, SupportResult, SupportStatus, SupportVerb,
};
use stinger_proto::codec::{self, Format};
use stinger_proto::fleet::every_stinger_status;
use stinger_proto::mission::GoalId;
use stinger_proto::wire::{Rejected, StatusReport};
use stinger_proto::zone::Fence;
use tokio::sync::mpsc;
use zenoh::sample::{Sample, SampleKind};

use stinger_node::shell::{Boxed, Model, Msg, Role};
use stinger_node::ServiceError;

/// An answer or a Stinger's status.
pub enum Input {
    /// An action's answer.
    Done(u64, SupportResult),
    /// What a Stinger's status says it lacks.
    Seen(StingerNeeds),
}

/// The support model as its node drives it (the model is `stinger-fleet`'s, the node
/// runtime `stinger-node`'s: the trait is implemented here, between them).
pub struct SupportModel(pub Support);

impl Model for SupportModel {
    type Command = SupportCommand;
    type Action = SupportAction;
    type Input = Input;
    type Status = SupportStatus;
    type Event = RobotEventMessage;

    fn command(&mut self, c: SupportCommand) -> Result<Option<GoalId>, Rejected> {
        self.0.command(c)
    }
    fn input(&mut self, input: Input) {
        match input {
            Input::Done(token, result) => self.0.done(token, result),
            Input::Seen(seen) => self.0.observe(seen),
        }
    }
    fn step(&mut self, dt_s: f64) {
        self.0.step(dt_s)
    }
    fn take_actions(&mut self) -> Vec<SupportAction> {
        self.0.take_actions()
    }
    fn event_seq(event: &RobotEventMessage) -> u64 {
        event.seq
    }

    fn take_events(&mut self) -> Vec<RobotEventMessage> {
        self.0.take_events()
    }
    fn status(&self, seq: u64, zone_stop: Option<&Fence>) -> SupportStatus {
        SupportStatus {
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

/// The support robot's network side.
pub struct SupportRole {
    fleet: Fleet,
}

impl SupportRole {
    /// The role on a fleet session.
    pub fn new(fleet: Fleet) -> Self {
        Self { fleet }
    }
}

impl Role for SupportRole {
    type Model = SupportModel;
    type Decoded = SupportCommand;

    fn decode(&self, verb: &str, bytes: &[u8], format: Format) -> Result<SupportCommand, Rejected> {
        SupportCommand::decode(SupportVerb::parse(verb)?, bytes, format)
    }

    fn prepare(&self, command: SupportCommand, _status: SupportStatus) -> Boxed<SupportCommand> {
        Box::pin(async move { command })
    }

    fn act(&self, action: SupportAction, back: mpsc::UnboundedSender<Msg<SupportModel>>) {
        let done = move |token, result| {
            let _ = back.send(Msg::Input(Input::Done(token, result)));
        };
        match action {
            SupportAction::Resupply {
                token,
                stinger,
                args,
            } => {
                let robot = self.fleet.robot(&stinger);
                tokio::spawn(async move {
                    let r = match robot {
                        Ok(r) => r.resupply(&args).await,
                        Err(e) => Err(e),
                    };
                    done(token, result_of(r));
                });
            }
            SupportAction::SimRefill {
                token,
                stinger,
                refill,
            } => {
                let world = SimWorld::new(
                    self.fleet.session().clone(),
                    self.fleet.namespace(),
                    &stinger,
                );
                tokio::spawn(async move {
                    let r = match world {
                        Ok(w) => w.refill(&refill).await.map(drop),
                        Err(e) => Err(e),
                    };
                    done(token, result_of(r));
                });
            }
        }
    }
}

fn result_of(r: Result<(), ClientError>) -> SupportResult {
    match r {
        Ok(()) => SupportResult::Done,
        Err(ClientError::Rejected(r)) => SupportResult::Rejected(r),
        Err(e) => SupportResult::Failed(e.to_string()),
    }
}

/// Watches every Stinger's status in the namespace and hands what each lacks to the model
/// loop. The subscriber lives as long as the returned handle.
pub async fn watch_needs(
    fleet: &Fleet,
    back: mpsc::UnboundedSender<Msg<SupportModel>>,
) -> Result<zenoh::pubsub::Subscriber<()>, ServiceError> {
    fleet
        .session()
        .declare_subscriber(every_stinger_status(fleet.namespace()))
        .callback(move |sample: Sample| {
            if sample.kind() != SampleKind::Put {
                return;
            }
            let bytes = sample.payload().to_bytes();
            match codec::decode::<StatusReport>(&bytes, &sample.encoding().to_string()) {
                Ok((status, _)) => {
                    let seen = StingerNeeds {
                        stinger: status.robot_id,
                        station_m: status.station_m,
                        needs: status.needs,
                    };
                    let _ = back.send(Msg::Input(Input::Seen(seen)));
                }
                Err(e) => tracing::debug!("a Stinger status not readable: {e}"),
            }
        })
        .await
        .map_err(ServiceError::zenoh)
}
