//! The queryables: `status` (latest), `config`, `workspace`, `events` (the events publisher's
//! cache, as one list), `cmd/**` and, on the simulator, the simulated world's
//! `sim/stinger/{id}/**` (`docs/fleet.md`). Each runs as its own task; a command is checked here (key, verb, payload) and only
//! a well-formed one goes to the control loop, which answers within one tick. Replies follow the
//! negotiation of `stinger_proto::codec`; refusals are error replies carrying a `Rejected`.

use std::sync::{mpsc as std_mpsc, Mutex};
use std::time::Duration;

use serde::Serialize;
use stinger_proto::codec::{self, Format, VerbRequest};
use stinger_proto::fleet::{SimGrip, SimKeys, SimPlace, SimRefill, SIM_ACTS};
use stinger_proto::keys::RobotKeys;
use stinger_proto::mission::{Command, Verb};
use stinger_proto::wire::{
    CommandReply, ConfigReport, EventMessage, RejectCode, Rejected, StatusReport, WorkspaceRequest,
};
use stinger_proto::Leg;
use stinger_proto::{workspace, RobotSpec, Vec2};
use tokio::sync::{oneshot, watch};
use tokio::task::JoinHandle;
use zenoh::bytes::Encoding;
use zenoh::handlers::FifoChannelHandler;
use zenoh::query::{ConsolidationMode, Query, Queryable, ReplyKeyExpr};
use zenoh::sample::Locality;
use zenoh::Wait;

use super::control::{Request, WorldAct, WorldAnswer};
use super::ServiceError;

/// How long a command waits for the control loop before it is refused as unavailable.
const LOOP_ANSWER_TIMEOUT: Duration = Duration::from_secs(2);
/// Default tolerance of the workspace classification.
const WORKSPACE_TOL_M: f64 = 1e-3;
/// How long the `events` queryable waits for the publisher's cache (in this process).
const CACHE_QUERY_TIMEOUT: Duration = Duration::from_secs(2);

/// What the queryables read.
#[derive(Clone)]
pub struct Shared {
    /// The robot's keys.
    pub keys: RobotKeys,
    /// Latest status.
    pub status: watch::Receiver<StatusReport>,
    /// The agent's configuration as `config` answers it.
    pub config: ConfigReport,
    /// The robot description (for workspaces).
    pub spec: RobotSpec,
    /// Commands to the control loop.
    pub requests: std_mpsc::Sender<Request>,
    /// The simulated world's keys, where the backend has a world (the simulator).
    pub sim: Option<SimKeys>,
}

/// The answer format a query asks for, given its (optional) payload.
pub(crate) fn asked_format(query: &Query) -> Result<Format, Rejected> {
    let param = query.parameters().get(codec::FORMAT_PARAM);
    codec::reply_format(param, payload_head_format(query)).map_err(Rejected::from)
}

/// The format a query's payload is written in, judged from its first slice only, so an
/// oversized payload is not copied to be sniffed.
pub(crate) fn payload_head_format(query: &Query) -> Option<Format> {
    query.payload().map(|p| {
        let head = p.slices().find(|s| !s.is_empty()).unwrap_or(&[]);
        codec::payload_format(&encoding_of(query), head)
    })
}

pub(crate) fn encoding_of(query: &Query) -> String {
    query.encoding().map(|e| e.to_string()).unwrap_or_default()
}

pub(crate) fn payload_of(query: &Query) -> Vec<u8> {
    query
        .payload()
        .map(|p| p.to_bytes().into_owned())
        .unwrap_or_default()
}

/// Replies `value` on `key` (the queryable's own key: a wildcard query gets the concrete one).
pub(crate) async fn reply_ok<T: Serialize>(query: &Query, key: &str, value: &T, format: Format) {
    match codec::encode(value, format) {
        Ok(bytes) => {
            if let Err(e) = query
                .reply(key, bytes)
                .encoding(Encoding::from(format.encoding()))
                .await
            {
                tracing::debug!("reply on {key} failed: {e}");
            }
        }
        Err(e) => tracing::error!("reply on {key} not encodable: {e}"),
    }
}

/// Sends an error reply carrying `body` (a `Rejected` or a `CommandReply::Rejected`).
pub(crate) async fn reply_err<T: Serialize>(query: &Query, body: &T, format: Format) {
    if let Ok(bytes) = codec::encode(body, format) {
        if let Err(e) = query
            .reply_err(bytes)
            .encoding(Encoding::from(format.encoding()))
            .await
        {
            tracing::debug!("error reply failed: {e}");
        }
    }
}

async fn declare(
    session: &zenoh::Session,
    key: String,
) -> Result<Queryable<FifoChannelHandler<Query>>, ServiceError> {
    session
        .declare_queryable(key)
        .await
        .map_err(ServiceError::zenoh)
}

/// Declares every queryable and starts its task.
pub async fn start(
    session: &zenoh::Session,
    shared: Shared,
) -> Result<Vec<JoinHandle<()>>, ServiceError> {
    let keys = shared.keys.clone();
    let mut tasks = Vec::new();

    tasks.push(status_queryable(session, keys.status(), shared.status.clone(), |r| r.seq).await?);

    let q = declare(session, keys.config()).await?;
    let s = shared.clone();
    tasks.push(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            match asked_format(&query) {
                Ok(f) => reply_ok(&query, &s.keys.config(), &s.config, f).await,
                Err(r) => reply_err(&query, &r, Format::MsgPack).await,
            }
        }
    }));

    tasks.push(events_queryable::<EventMessage>(session, keys.events(), |e| e.seq).await?);

    let q = declare(session, keys.workspace()).await?;
    let s = shared.clone();
    tasks.push(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            let format = asked_format(&query);
            let f = *format.as_ref().unwrap_or(&Format::MsgPack);
            match format.and_then(|_| workspace_answer(&s, &query)) {
                Ok(ws) => reply_ok(&query, &s.keys.workspace(), &ws, f).await,
                Err(r) => reply_err(&query, &r, f).await,
            }
        }
    }));

    if let Some(sim) = shared.sim.clone() {
        let q = declare(session, sim.all()).await?;
        let s = shared.clone();
        tasks.push(tokio::spawn(async move {
            while let Ok(query) = q.recv_async().await {
                let s = s.clone();
                let sim = sim.clone();
                tokio::spawn(async move { world(&s, &sim, query).await });
            }
        }));
    }

    let q = declare(session, keys.cmd_all()).await?;
    let s = shared;
    tasks.push(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            // Each command waits for the loop's answer on its own, so one does not hold up the
            // next.
            let s = s.clone();
            tokio::spawn(async move { command(&s, query).await });
        }
    }));
    Ok(tasks)
}

/// The `status` queryable of any robot on `key`: answered straight from Zenoh's callback (no
/// hop to a task, it is the hot path), from a per-format cache so each status (numbered by
/// `seq`) is encoded once however often it is asked for. Neither the watch read nor the cache
/// lock waits on the robot's loop for longer than a copy. The task only keeps the queryable
/// declared until the service aborts it.
pub(crate) async fn status_queryable<T: Serialize + Send + Sync + 'static>(
    session: &zenoh::Session,
    key: String,
    status: watch::Receiver<T>,
    seq: fn(&T) -> u64,
) -> Result<JoinHandle<()>, ServiceError> {
    let cache: Mutex<Option<(u64, Format, Vec<u8>)>> = Mutex::new(None);
    let reply_key = key.clone();
    let status_q = session
        .declare_queryable(key)
        .callback(move |query| {
            let format = match asked_format(&query) {
                Ok(f) => f,
                Err(r) => {
                    if let Ok(bytes) = codec::encode(&r, Format::MsgPack) {
                        let _ = query
                            .reply_err(bytes)
                            .encoding(Encoding::from(Format::MsgPack.encoding()))
                            .wait();
                    }
                    return;
                }
            };
            let bytes = {
                let report = status.borrow();
                let Ok(mut cache) = cache.lock() else { return };
                let n = seq(&report);
                match &*cache {
                    Some((s, f, bytes)) if *s == n && *f == format => bytes.clone(),
                    _ => match codec::encode(&*report, format) {
                        Ok(bytes) => {
                            *cache = Some((n, format, bytes.clone()));
                            bytes
                        }
                        Err(e) => {
                            tracing::error!("status not encodable: {e}");
                            return;
                        }
                    },
                }
            };
            let _ = query
                .reply(&reply_key, bytes)
                .encoding(Encoding::from(format.encoding()))
                .wait();
        })
        .await
        .map_err(ServiceError::zenoh)?;
    Ok(tokio::spawn(async move {
        let _keep = status_q;
        std::future::pending::<()>().await;
    }))
}

/// The `events` queryable of any robot on `key`: the events publisher's cache as one list,
/// oldest first (by `seq`).
pub(crate) async fn events_queryable<T>(
    session: &zenoh::Session,
    key: String,
    seq: fn(&T) -> u64,
) -> Result<JoinHandle<()>, ServiceError>
where
    T: Serialize + serde::de::DeserializeOwned + Send + Sync + 'static,
{
    let q = declare(session, key.clone()).await?;
    let own = session.clone();
    Ok(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            let events = cached_events::<T>(&own, &key, seq).await;
            match asked_format(&query) {
                Ok(f) => reply_ok(&query, &key, &events, f).await,
                Err(r) => reply_err(&query, &r, Format::MsgPack).await,
            }
        }
    }))
}

/// Checks a simulated world's query (key, act, payload) and hands it to the loop; the same
/// codec, reply and refusal rules as `cmd/**`.
async fn world(s: &Shared, sim: &SimKeys, query: Query) {
    let format = match asked_format(&query) {
        Ok(f) => f,
        Err(r) => return reply_err(&query, &CommandReply::from(r), Format::MsgPack).await,
    };
    let key = query.key_expr().to_string();
    match checked_world(s, sim, &query).await {
        Ok(WorldAnswer::World(report)) => reply_ok(&query, &key, &report, format).await,
        Ok(WorldAnswer::Grip(report)) => reply_ok(&query, &key, &report, format).await,
        Err(r) => reply_err(&query, &CommandReply::from(r), format).await,
    }
}

async fn checked_world(s: &Shared, sim: &SimKeys, query: &Query) -> Result<WorldAnswer, Rejected> {
    let key = query.key_expr();
    if key.is_wild() {
        return Err(Rejected {
            code: RejectCode::WildcardKey,
            reason: format!("the simulated world needs an exact key, not the wildcard {key}"),
        });
    }
    let act = sim.act_of(key.as_str()).unwrap_or_default();
    let size = query.payload().map_or(0, |p| p.len());
    codec::check_request_size(size).map_err(Rejected::from)?;
    let (bytes, encoding) = (payload_of(query), encoding_of(query));
    let act = match act {
        "place" => WorldAct::Place(codec::decode_request::<SimPlace>(&bytes, &encoding)?.0),
        "grip" => WorldAct::Grip(codec::decode_request::<SimGrip>(&bytes, &encoding)?.0),
        "refill" => WorldAct::Refill(codec::decode_request::<SimRefill>(&bytes, &encoding)?.0),
        other => {
            return Err(Rejected {
                code: RejectCode::UnknownVerb,
                reason: format!(
                    "unknown simulated-world act {other:?}; allowed {}",
                    SIM_ACTS.join(", ")
                ),
            })
        }
    };
    // Out-of-range values are refused before the loop is bothered.
    match &act {
        WorldAct::Place(p) => p.check()?,
        WorldAct::Grip(g) => g.check()?,
        WorldAct::Refill(r) => r.check()?,
    }
    let (tx, rx) = oneshot::channel();
    s.requests
        .send(Request::World { act, reply: tx })
        .map_err(|_| unavailable("has stopped"))?;
    await_loop(rx).await?
}

fn unavailable(why: &str) -> Rejected {
    Rejected {
        code: RejectCode::Unavailable,
        reason: format!("control loop {why}"),
    }
}

/// The loop's answer to a request, or `unavailable` when it has stopped or does not answer
/// (any robot's loop: the fleet robots' too).
pub(crate) async fn await_loop<T>(rx: oneshot::Receiver<T>) -> Result<T, Rejected> {
    match tokio::time::timeout(LOOP_ANSWER_TIMEOUT, rx).await {
        Ok(Ok(answer)) => Ok(answer),
        Ok(Err(_)) => Err(unavailable("has stopped")),
        Err(_) => Err(unavailable("did not answer in time")),
    }
}

/// The events in the events publisher's cache, oldest first. The cache is zenoh-ext's: its
/// queryable (`events/@adv/pub/<zid>/<eid>/_`) is asked from this session only, each cached
/// sample as its own reply (no consolidation, which would keep only the latest per key).
async fn cached_events<T: serde::de::DeserializeOwned>(
    session: &zenoh::Session,
    events_key: &str,
    seq: fn(&T) -> u64,
) -> Vec<T> {
    let cache_key = format!("{events_key}/@adv/pub/**");
    let replies = match session
        .get(cache_key)
        .allowed_destination(Locality::SessionLocal)
        .consolidation(ConsolidationMode::None)
        // The cache answers with the samples' own key (`events`), outside the query's.
        .accept_replies(ReplyKeyExpr::Any)
        .timeout(CACHE_QUERY_TIMEOUT)
        .await
    {
        Ok(r) => r,
        Err(e) => {
            tracing::warn!("events cache not readable: {e}");
            return Vec::new();
        }
    };
    let mut events = Vec::new();
    while let Ok(reply) = replies.recv_async().await {
        let Ok(sample) = reply.result() else { continue };
        let bytes = sample.payload().to_bytes();
        match codec::decode::<T>(&bytes, &sample.encoding().to_string()) {
            Ok((event, _)) => events.push(event),
            Err(e) => tracing::warn!("cached event not decodable: {e}"),
        }
    }
    events.sort_by_key(seq);
    events
}

/// The workspace for the query's anchors, or for the current ones when the legs are braced.
fn workspace_answer(s: &Shared, query: &Query) -> Result<workspace::Workspace, Rejected> {
    codec::check_request_size(query.payload().map_or(0, |p| p.len())).map_err(Rejected::from)?;
    let (request, _): (WorkspaceRequest, _) =
        codec::decode_request(&payload_of(query), &encoding_of(query)).map_err(Rejected::from)?;
    let tol_m = request.tol_m.unwrap_or(WORKSPACE_TOL_M);
    let anchors = match request.anchors_m {
        Some(a) => a.map(|[x, y]| Vec2::new(x, y)),
        None => {
            let status = s.status.borrow();
            if !status.phase.is_braced_family() {
                return Err(Rejected {
                    code: RejectCode::WrongPhase,
                    reason: format!(
                        "no current anchors in phase {}: give anchors_m, or brace first",
                        status.phase
                    ),
                });
            }
            // No attitude sensor: the body is taken level (yaw 0) above the central anchor.
            let j = &status.joints;
            let body = Vec2::new(0.0, j.leg_length_m[Leg::Central.index()]);
            workspace::anchors_for(body, j.leg_length_m, j.side_angle_rad)
        }
    };
    workspace::analyse(&s.spec, anchors, tol_m).map_err(|e| Rejected {
        code: RejectCode::OutOfRange,
        reason: e.to_string(),
    })
}

/// Checks a command query and hands it to the loop.
async fn command(s: &Shared, query: Query) {
    let verb = s.keys.verb_of(query.key_expr().as_str()).ok();
    let checked = checked_command(s, &query);
    answer_command(&query, verb == Some(Verb::Estop), checked).await
}

/// Answers a command query of any robot: the reply's format negotiated by the contract's
/// rules (an `estop`'s is never refused: JSON when its `format` cannot be read), then the
/// accepted reply, or the refusal as an error reply `{"result": "rejected", code, reason}`.
pub(crate) async fn answer_command<R, F>(query: &Query, estop: bool, checked: F)
where
    R: Serialize,
    F: std::future::Future<Output = Result<R, Rejected>>,
{
    let format = match codec::command_reply_format(
        estop.then_some(Verb::Estop),
        query.parameters().get(codec::FORMAT_PARAM),
        payload_head_format(query),
    ) {
        Ok(f) => f,
        Err(r) => {
            let r = Rejected::from(r);
            return reply_err(query, &CommandReply::from(r), Format::MsgPack).await;
        }
    };
    match checked.await {
        Ok(reply) => {
            let key = query.key_expr().to_string();
            reply_ok(query, &key, &reply, format).await
        }
        Err(r) => reply_err(query, &CommandReply::from(r), format).await,
    }
}

/// Refuses a command addressed with a wildcard (a stop, like every command, must name its
/// robot).
pub(crate) fn exact_key(query: &Query) -> Result<(), Rejected> {
    let key = query.key_expr();
    if key.is_wild() {
        return Err(Rejected {
            code: RejectCode::WildcardKey,
            reason: format!("commands need an exact key, not the wildcard {key}"),
        });
    }
    Ok(())
}

async fn checked_command(s: &Shared, query: &Query) -> Result<CommandReply, Rejected> {
    exact_key(query)?;
    let key = query.key_expr();
    let verb = s.keys.verb_of(key.as_str()).map_err(|leaf| Rejected {
        code: RejectCode::UnknownVerb,
        reason: stinger_proto::wire::parse_verb(&leaf)
            .err()
            .unwrap_or_else(|| format!("unknown verb {leaf:?}")),
    })?;
    // The size is checked before a byte is copied: an oversized payload costs nothing more.
    // `estop` is exempt, as it reads no payload at all.
    let request = if verb == Verb::Estop {
        VerbRequest::Command(Command::Estop)
    } else {
        let size = query.payload().map_or(0, |p| p.len());
        codec::check_request_size(size).map_err(Rejected::from)?;
        codec::decode_verb(verb, &payload_of(query), &encoding_of(query))?.0
    };
    let accepted = |goal_id| CommandReply::Accepted { goal_id, verb };
    match request {
        VerbRequest::Command(command) => {
            let (tx, rx) = oneshot::channel();
            s.requests
                .send(Request::Command { command, reply: tx })
                .map_err(|_| unavailable("has stopped"))?;
            Ok(accepted(await_loop(rx).await?.map_err(Rejected::from)?))
        }
        VerbRequest::Holder(args) => {
            args.check()?;
            let (tx, rx) = oneshot::channel();
            s.requests
                .send(Request::Holder { args, reply: tx })
                .map_err(|_| unavailable("has stopped"))?;
            await_loop(rx).await??;
            Ok(accepted(None))
        }
        VerbRequest::Resupply(args) => {
            args.check()?;
            let (tx, rx) = oneshot::channel();
            s.requests
                .send(Request::Resupply { args, reply: tx })
                .map_err(|_| unavailable("has stopped"))?;
            await_loop(rx).await?.map_err(Rejected::from)?;
            Ok(accepted(None))
        }
    }
}
