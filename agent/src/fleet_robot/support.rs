//! The support robot's shell: its model ([`stinger_fleet::support::Support`]) and what its
//! actions do on the network. It watches every Stinger's status (`{ns}/stinger/*/status`) for
//! `needs` and stations, announces each resupply on the Stinger's interface
//! (`cmd/resupply`) and refills the simulated world (`sim/stinger/{id}/refill`).

use stinger_client::{ClientError, Fleet, SimWorld};
use stinger_fleet::robot::RobotEventMessage;
use stinger_fleet::support::{
    StingerNeeds, Support, SupportAction, SupportCommand, SupportResult, SupportStatus,
    SupportVerb,
};
use stinger_proto::codec::{self, Format};
use stinger_proto::fleet::every_stinger_status;
use stinger_proto::mission::GoalId;
use stinger_proto::wire::{Rejected, StatusReport};
use tokio::sync::mpsc;
use zenoh::sample::{Sample, SampleKind};

use super::{Boxed, Model, Msg, Role};
use crate::service::ServiceError;

/// An answer or a Stinger's status.
pub enum Input {
    /// An action's answer.
    Done(u64, SupportResult),
    /// What a Stinger's status says it lacks.
    Seen(StingerNeeds),
}

impl Model for Support {
    type Command = SupportCommand;
    type Action = SupportAction;
    type Input = Input;
    type Status = SupportStatus;

    fn command(&mut self, c: SupportCommand) -> Result<Option<GoalId>, Rejected> {
        Support::command(self, c)
    }
    fn input(&mut self, input: Input) {
        match input {
            Input::Done(token, result) => self.done(token, result),
            Input::Seen(seen) => self.observe(seen),
        }
    }
    fn step(&mut self, dt_s: f64) {
        Support::step(self, dt_s)
    }
    fn take_actions(&mut self) -> Vec<SupportAction> {
        Support::take_actions(self)
    }
    fn take_events(&mut self) -> Vec<RobotEventMessage> {
        Support::take_events(self)
    }
    fn status(&self, seq: u64) -> SupportStatus {
        SupportStatus {
            seq,
            ..Support::status(self)
        }
    }
    fn stopping(&mut self, reason: &str) {
        Support::stopping(self, reason)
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
    type Model = Support;
    type Decoded = SupportCommand;

    fn decode(&self, verb: &str, bytes: &[u8], format: Format) -> Result<SupportCommand, Rejected> {
        SupportCommand::decode(SupportVerb::parse(verb)?, bytes, format)
    }

    fn prepare(&self, command: SupportCommand, _status: SupportStatus) -> Boxed<SupportCommand> {
        Box::pin(async move { command })
    }

    fn act(&self, action: SupportAction, back: mpsc::UnboundedSender<Msg<Support>>) {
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
                let world =
                    SimWorld::new(self.fleet.session().clone(), self.fleet.namespace(), &stinger);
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
    back: mpsc::UnboundedSender<Msg<Support>>,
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
