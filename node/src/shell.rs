//! The node of a fleet robot over a pure model (`docs/fleet.md`; the deployment and support
//! robots of `stinger-robots`): a model loop on a task (stepped `time_scale` times faster than
//! the wall clock), the shared publishers, queryables and codec negotiation, liveliness
//! declared last and the same orderly shutdown as the Stinger's.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::time::Duration;

use serde::de::DeserializeOwned;
use serde::Serialize;
use stinger_proto::codec::{self, Format};
use stinger_proto::fleet::RobotReply;
use stinger_proto::fleet::RoleKeys;
use stinger_proto::mission::GoalId;
use stinger_proto::wire::{RejectCode, Rejected};
use stinger_proto::zone::lease::{LeaseAnswer, LeaseRequest};
use stinger_proto::zone::{Fence, ZoneAction, ZoneAnswer, ZoneEvent, ZoneGuard, ZoneOrder};
use tokio::sync::{mpsc, oneshot, watch};
use tokio::task::JoinHandle;
use zenoh::query::Query;

use crate::requests::Requests;
use crate::shed::Shedder;
use crate::zone::now_unix_ms;
use crate::{publish, query as queries, Declared, ServiceError};

/// Wall-clock period of the model loop.
pub const TICK: Duration = Duration::from_millis(20);

/// A fleet robot's model as its shell drives it (implemented over `stinger-fleet`'s models).
pub trait Model: Send + 'static {
    /// A command, with whatever the shell fetched for it.
    type Command: Send + 'static;
    /// Something the shell must do.
    type Action: Send + 'static;
    /// An answer or an observation coming back.
    type Input: Send + 'static;
    /// The status it publishes.
    type Status: Serialize + Clone + Send + Sync + 'static;
    /// The numbered events it publishes.
    type Event: Serialize + DeserializeOwned + Send + Sync + 'static;

    /// Takes a command.
    fn command(&mut self, command: Self::Command) -> Result<Option<GoalId>, Rejected>;
    /// Takes an answer or observation.
    fn input(&mut self, input: Self::Input);
    /// Advances `dt_s` of model time.
    fn step(&mut self, dt_s: f64);
    /// What to do now.
    fn take_actions(&mut self) -> Vec<Self::Action>;
    /// What happened.
    fn take_events(&mut self) -> Vec<Self::Event>;
    /// An event's number (`seq`).
    fn event_seq(event: &Self::Event) -> u64;
    /// The status, numbered `seq`, with the zone stop that made the robot's stop (`None`: none).
    fn status(&self, seq: u64, zone_stop: Option<&Fence>) -> Self::Status;
    /// Logs the last event.
    fn stopping(&mut self, reason: &str);
    /// Where the robot stands along the drift, metres (`None`: it does not know).
    fn station_m(&self) -> Option<f64>;
    /// Whether it is stopped (an `estop` not yet reset).
    fn is_stopped(&self) -> bool;
    /// Logs a zone event; when it stops the robot now (`stopped_now`), stops it as `estop`.
    fn zone_event(&mut self, event: ZoneEvent);
    /// What the shell must do with the robot's zone leases (taken; none for a robot that
    /// reserves no zones).
    fn take_lease_requests(&mut self) -> Vec<LeaseRequest> {
        Vec::new()
    }
    /// The answer to a zone claim.
    fn lease_answer(&mut self, _answer: &LeaseAnswer) {}
}

/// A message to the model loop.
pub enum Msg<M: Model> {
    /// A command (its verb, for the zone fences) and where its answer goes.
    Command(
        String,
        M::Command,
        oneshot::Sender<Result<Option<GoalId>, Rejected>>,
    ),
    /// A zone order (checked) and where the robot's answer goes.
    Zone {
        /// The zone.
        zone: String,
        /// Stop or clear.
        action: ZoneAction,
        /// The order.
        order: ZoneOrder,
        /// The answer.
        reply: oneshot::Sender<Result<ZoneAnswer, Rejected>>,
    },
    /// The fences it keeps, for a robot starting (`{ns}/zone/fences`).
    Fences(oneshot::Sender<Vec<Fence>>),
    /// An answer or observation.
    Input(M::Input),
    /// The answer to a zone claim.
    Lease(LeaseAnswer),
    /// Stop: log `stopping`, publish the last status and events, end.
    Shutdown(String),
}

/// A boxed future (the command pipeline's role-specific step).
pub type Boxed<T> = Pin<Box<dyn Future<Output = T> + Send>>;

/// What a role adds to the shared shell: its verbs, what it fetches before a command, and how
/// it carries out its model's actions.
pub trait Role: Send + Sync + 'static {
    /// The model it drives.
    type Model: Model;
    /// A decoded command, before the role fetched its context.
    type Decoded: Send + 'static;

    /// Decodes `cmd/{verb}`'s payload (`estop` is given an empty payload).
    fn decode(&self, verb: &str, bytes: &[u8], format: Format) -> Result<Self::Decoded, Rejected>;
    /// Fetches what the model needs to judge the command (a Stinger's status, its spec).
    fn prepare(
        &self,
        decoded: Self::Decoded,
        status: <Self::Model as Model>::Status,
    ) -> Boxed<<Self::Model as Model>::Command>;
    /// Carries out an action; answers go back on `back`.
    fn act(
        &self,
        action: <Self::Model as Model>::Action,
        back: mpsc::UnboundedSender<Msg<Self::Model>>,
    );
}

/// Settings every fleet robot's shell takes.
#[derive(Debug, Clone, PartialEq)]
pub struct ShellParams {
    /// Its keys.
    pub keys: RoleKeys,
    /// Model time per wall-clock second.
    pub time_scale: f64,
    /// Status publications per second.
    pub status_hz: f64,
    /// Events kept in the publisher's cache.
    pub event_history: usize,
    /// Keep the robot's zone leases on the network (`docs/fleet.md`, "Zone leases"); its
    /// model must reserve zones too.
    pub leases: bool,
}

/// A running fleet robot.
pub struct RoleRobot<M: Model> {
    keys: RoleKeys,
    to_loop: mpsc::UnboundedSender<Msg<M>>,
    model_loop: Option<JoinHandle<()>>,
    declared: Declared,
    status: watch::Receiver<M::Status>,
}

impl<M: Model> RoleRobot<M> {
    /// Starts the robot: publishers, queryables, the model loop, the liveliness token last.
    pub async fn start<R: Role<Model = M>>(
        session: zenoh::Session,
        params: ShellParams,
        mut model: M,
        role: R,
        seq_of: fn(&M::Status) -> u64,
    ) -> Result<RoleRobot<M>, ServiceError> {
        let keys = params.keys.clone();
        let role = Arc::new(role);
        let (status_tx, status_rx) = watch::channel(model.status(0, None));
        let (events_tx, events_rx) = mpsc::unbounded_channel();
        let (to_loop, from_shell) = mpsc::unbounded_channel();

        let publishers = vec![
            publish::events_task(
                session.clone(),
                keys.events(),
                params.event_history,
                events_rx,
            )
            .await?,
            publish::status_task(
                session.clone(),
                keys.status(),
                params.status_hz,
                status_rx.clone(),
            )
            .await?,
        ];
        // A fleet robot sheds a flood as the Stinger does (its status has no counter for it).
        let shed = Arc::new(std::sync::atomic::AtomicU64::new(0));
        let mut queryables = vec![
            queries::status_queryable(
                &session,
                keys.status(),
                status_rx.clone(),
                seq_of,
                Shedder::standard(shed.clone()),
            )
            .await?,
            queries::events_queryable::<M::Event>(
                &session,
                keys.events(),
                M::event_seq,
                Shedder::standard(shed),
            )
            .await?,
        ];
        queryables.push(
            crate::zone::zone_queryable(&session, keys.namespace(), zone_handler(to_loop.clone()))
                .await?,
        );
        queryables.push(
            crate::zone::fences_queryable(
                &session,
                keys.namespace(),
                fences_handler(to_loop.clone()),
            )
            .await?,
        );
        queryables.push(
            commands(
                &session,
                keys.clone(),
                role.clone(),
                status_rx.clone(),
                to_loop.clone(),
            )
            .await?,
        );
        // The first events (`started`) go out before anything else happens.
        for e in model.take_events() {
            let _ = events_tx.send(e);
        }
        let label = format!("{}/{}", keys.role().name(), keys.id());
        let leases = params.leases.then(|| {
            let back = to_loop.clone();
            crate::lease::LeaseKeeper::spawn(
                session.clone(),
                keys.namespace(),
                &keys.liveliness(),
                params.time_scale,
                Box::new(move |a| {
                    let _ = back.send(Msg::Lease(a));
                }),
            )
        });
        let wires = LoopWires {
            inbox: from_shell,
            back: to_loop.clone(),
            status: status_tx,
            events: events_tx,
            leases,
        };
        let model_loop = tokio::spawn(run_loop(label, model, role, wires, params.time_scale));
        // The stops sent before it started hold it before it says it is there.
        let learnt =
            crate::zone::learn_fences(&session, keys.namespace(), &zone_handler(to_loop.clone()))
                .await;
        if learnt > 0 {
            tracing::warn!(
                "{}: {learnt} stopped zones learnt from the fleet",
                keys.id()
            );
        }
        let declared = Declared::new(session, publishers, queryables, keys.liveliness()).await?;
        tracing::info!("{} up on {}", keys.id(), keys.liveliness());
        Ok(RoleRobot {
            keys,
            to_loop,
            model_loop: Some(model_loop),
            declared,
            status: status_rx,
        })
    }

    /// Its keys.
    pub fn keys(&self) -> &RoleKeys {
        &self.keys
    }

    /// Where answers and observations for the model loop go.
    pub fn sender(&self) -> mpsc::UnboundedSender<Msg<M>> {
        self.to_loop.clone()
    }

    /// The latest status.
    pub fn status(&self) -> M::Status {
        self.status.borrow().clone()
    }

    /// Stops the robot, publishes its last status and `stopping`, undeclares everything (the
    /// token first), closes the session.
    pub async fn shutdown(mut self, reason: &str) -> Result<M::Status, ServiceError> {
        let _ = self.to_loop.send(Msg::Shutdown(reason.to_string()));
        if let Some(l) = self.model_loop.take() {
            l.await.map_err(|e| ServiceError::Loop(e.to_string()))?;
        }
        let last = self.status.borrow().clone();
        self.declared.close().await?;
        Ok(last)
    }
}

/// The model loop's channels: what comes in, the way back in (for actions' results), and
/// where status and events go out.
struct LoopWires<M: Model> {
    inbox: mpsc::UnboundedReceiver<Msg<M>>,
    back: mpsc::UnboundedSender<Msg<M>>,
    status: watch::Sender<M::Status>,
    events: mpsc::UnboundedSender<M::Event>,
    /// The lease keeper's requests (`None`: the robot keeps no leases).
    leases: Option<mpsc::UnboundedSender<LeaseRequest>>,
}

/// The model loop: commands and inputs as they come, a step every [`TICK`], then the actions
/// carried out and the events and status published. Ends on `Shutdown`.
async fn run_loop<R: Role>(
    label: String,
    mut model: R::Model,
    role: Arc<R>,
    wires: LoopWires<R::Model>,
    time_scale: f64,
) {
    let LoopWires {
        mut inbox,
        back,
        status,
        events,
        leases,
    } = wires;
    let mut tick = tokio::time::interval(TICK);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut seq = 0u64;
    let mut last = tokio::time::Instant::now();
    let mut zone = ZoneGuard::default();
    loop {
        let mut stop = None;
        tokio::select! {
            msg = inbox.recv() => match msg {
                Some(Msg::Command(verb, c, reply)) => {
                    // Nothing a zone stop holds is reset until the zone is cleared.
                    let refused = (verb == "reset")
                        .then(|| zone.reset_refusal(model.station_m()))
                        .flatten();
                    let result = match refused {
                        Some(r) => Err(r),
                        None => model.command(c),
                    };
                    if verb == "reset" && result.is_ok() {
                        zone.reset_done();
                    }
                    let _ = reply.send(result);
                }
                Some(Msg::Zone { zone: zone_name, action, order, reply }) => {
                    let stopped = model.is_stopped();
                    let change = zone.order(&label, &zone_name, action, &order, model.station_m(), stopped);
                    if let Ok(change) = &change {
                        model.zone_event(ZoneEvent::of(change, &order.by, now_unix_ms()));
                    }
                    let _ = reply.send(change.map(|c| c.answer));
                }
                Some(Msg::Fences(reply)) => {
                    let _ = reply.send(zone.fences().to_vec());
                }
                Some(Msg::Input(i)) => model.input(i),
                Some(Msg::Lease(a)) => model.lease_answer(&a),
                Some(Msg::Shutdown(why)) => stop = Some(why),
                None => stop = Some("shell gone".to_string()),
            },
            now = tick.tick() => {
                // Model time follows the wall clock, even when a tick comes late.
                let dt = now.duration_since(last).as_secs_f64() * time_scale;
                last = now;
                model.step(dt);
            }
        }
        // A robot that drove into a stopped zone is stopped there.
        let stopped = model.is_stopped();
        if let Some((change, by)) = zone.moved(&label, model.station_m(), stopped) {
            model.zone_event(ZoneEvent::of(&change, &by, now_unix_ms()));
        }
        if let Some(why) = &stop {
            model.stopping(why);
        }
        for a in model.take_actions() {
            role.act(a, back.clone());
        }
        for r in model.take_lease_requests() {
            keep_lease(&mut model, leases.as_ref(), r);
        }
        for e in model.take_events() {
            let _ = events.send(e);
        }
        seq += 1;
        let _ = status.send(model.status(seq, zone.zone_stop()));
        if stop.is_some() {
            return;
        }
    }
}

/// Hands a lease request to the keeper; a claim with no keeper is refused at once, so a
/// model that reserves on a shell that keeps no leases never waits for ever.
fn keep_lease<M: Model>(
    model: &mut M,
    keeper: Option<&mpsc::UnboundedSender<LeaseRequest>>,
    request: LeaseRequest,
) {
    let refused = match (keeper, request) {
        (Some(k), r) => match k.send(r) {
            Ok(()) => None,
            Err(mpsc::error::SendError(r)) => Some(r),
        },
        (None, r) => Some(r),
    };
    if let Some(LeaseRequest::Claim { token, .. }) = refused {
        model.lease_answer(&LeaseAnswer {
            token,
            result: Err("this robot keeps no zone leases".into()),
        });
    }
}

/// The `cmd/**` queryable: key, verb and payload checked here by the Stinger's rules, the
/// role's context fetched, the model's answer replied.
async fn commands<R: Role>(
    session: &zenoh::Session,
    keys: RoleKeys,
    role: Arc<R>,
    status: watch::Receiver<<R::Model as Model>::Status>,
    to_loop: mpsc::UnboundedSender<Msg<R::Model>>,
) -> Result<JoinHandle<()>, ServiceError> {
    let q = session
        .declare_queryable(keys.cmd_all())
        .await
        .map_err(ServiceError::zenoh)?;
    let taken: Arc<Requests<RobotReply>> = Arc::default();
    Ok(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            let (keys, role, status, to_loop, taken) = (
                keys.clone(),
                role.clone(),
                status.clone(),
                to_loop.clone(),
                taken.clone(),
            );
            tokio::spawn(async move {
                let verb = keys.verb_of(query.key_expr().as_str()).map(str::to_string);
                let estop = verb.as_deref() == Some("estop");
                let checked = checked(&*role, &status, &to_loop, &taken, &query, verb);
                queries::answer_command(&query, estop, checked).await;
            });
        }
    }))
}

async fn checked<R: Role>(
    role: &R,
    status: &watch::Receiver<<R::Model as Model>::Status>,
    to_loop: &mpsc::UnboundedSender<Msg<R::Model>>,
    taken: &Requests<RobotReply>,
    query: &Query,
    verb: Option<String>,
) -> Result<RobotReply, Rejected> {
    queries::exact_key(query)?;
    let verb = verb.ok_or_else(|| Rejected {
        code: RejectCode::UnknownVerb,
        reason: format!("{} is not a command key", query.key_expr()),
    })?;
    // `estop` reads no payload at all, as a Stinger's: nothing it carries can refuse it, and
    // stopping twice is stopping (no request id).
    if verb == "estop" {
        let decoded = role.decode(&verb, &[], Format::MsgPack)?;
        return judged(role, status, to_loop, decoded, verb).await;
    }
    let payload = queries::command_payload(query)?;
    let format = codec::payload_format(&queries::encoding_of(query), &payload.bytes);
    let decoded = role.decode(&verb, &payload.bytes, format)?;
    let judge = judged(role, status, to_loop, decoded, verb);
    taken
        .once(payload.request_id.as_deref(), payload.asked.clone(), judge)
        .await
}

/// A decoded command, given its context and judged by the model.
async fn judged<R: Role>(
    role: &R,
    status: &watch::Receiver<<R::Model as Model>::Status>,
    to_loop: &mpsc::UnboundedSender<Msg<R::Model>>,
    decoded: R::Decoded,
    verb: String,
) -> Result<RobotReply, Rejected> {
    let now = status.borrow().clone();
    let command = role.prepare(decoded, now).await;
    let (tx, rx) = oneshot::channel();
    to_loop
        .send(Msg::Command(verb.clone(), command, tx))
        .map_err(|_| Rejected {
            code: RejectCode::Unavailable,
            reason: "the robot's loop has stopped".into(),
        })?;
    let goal_id = queries::await_loop(rx).await??;
    Ok(RobotReply::Accepted { goal_id, verb })
}

/// The fences handler of a fleet robot: its loop's fences (none once the loop has stopped).
fn fences_handler<M: Model>(to_loop: mpsc::UnboundedSender<Msg<M>>) -> crate::zone::FencesHandler {
    Arc::new(move || {
        let to_loop = to_loop.clone();
        Box::pin(async move {
            let (reply, rx) = oneshot::channel();
            if to_loop.send(Msg::Fences(reply)).is_err() {
                return Vec::new();
            }
            rx.await.unwrap_or_default()
        })
    })
}

/// The zone handler of a fleet robot: the order into its loop, the loop's answer back.
fn zone_handler<M: Model>(to_loop: mpsc::UnboundedSender<Msg<M>>) -> crate::zone::ZoneHandler {
    Arc::new(move |zone, action, order| {
        let to_loop = to_loop.clone();
        Box::pin(async move {
            let (reply, rx) = oneshot::channel();
            to_loop
                .send(Msg::Zone {
                    zone,
                    action,
                    order,
                    reply,
                })
                .map_err(|_| queries::unavailable("the robot's loop has stopped"))?;
            queries::await_loop(rx).await?
        })
    })
}
