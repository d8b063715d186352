//! The queryables: `status` (latest), `config`, `workspace`, `events` (the events publisher's
//! cache, as one list), `cmd/**` and, on the simulator, the simulated world's
//! `sim/stinger/{id}/**` (`docs/fleet.md`). Each runs as its own task; a command is checked here (key, verb, payload) and only
//! a well-formed one goes to the control loop, which answers within one tick. Replies follow the
//! negotiation of `stinger_proto::codec`; refusals are error replies carrying a `Rejected`.

use std::sync::mpsc as std_mpsc;

use stinger_proto::codec::{self, Format, VerbRequest};
use stinger_proto::fleet::{Role, RoleKeys, SimGrip, SimKeys, SimPlace, SimRefill, SIM_ACTS};
use stinger_proto::keys::RobotKeys;
use stinger_proto::mission::{Command, Verb};
use stinger_proto::wire::{
    CommandReply, ConfigReport, EventMessage, RejectCode, Rejected, StatusReport, WorkspaceRequest,
};
use stinger_proto::Leg;
use stinger_proto::{workspace, RobotSpec, Vec2};
use tokio::sync::{oneshot, watch};
use tokio::task::JoinHandle;
use zenoh::query::Query;

use super::control::{Request, WorldAct, WorldAnswer};
use stinger_node::query::{
    answer_command, asked_format, await_loop, command_payload, declare, encoding_of,
    events_queryable, exact_key, payload_of, reply_busy, reply_err, reply_ok, status_queryable,
    unavailable,
};
use stinger_node::requests::Requests;
use stinger_node::shed::Shedder;
use stinger_node::ServiceError;

/// Default tolerance of the workspace classification.
const WORKSPACE_TOL_M: f64 = 1e-3;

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
    /// The commands taken, by their `request_id`.
    pub taken: std::sync::Arc<Requests<CommandReply>>,
    /// Where a holder report's sender must be live (its session token on this session's
    /// network), with `--holder remote`; `None`: the backend's own holder (reports refused).
    pub holders: Option<zenoh::Session>,
    /// Queries shed under load, over every queryable (status `link.queries_shed`).
    pub shed: std::sync::Arc<std::sync::atomic::AtomicU64>,
    /// Queries a second each queryable answers before it sheds.
    pub queries_per_s: f64,
}

/// Declares every queryable and starts its task.
pub async fn start(
    session: &zenoh::Session,
    shared: Shared,
) -> Result<Vec<JoinHandle<()>>, ServiceError> {
    let keys = shared.keys.clone();
    let mut tasks = Vec::new();

    let shedder = || Shedder::new(shared.queries_per_s, shared.shed.clone());
    tasks.push(
        status_queryable(
            session,
            keys.status(),
            shared.status.clone(),
            |r| r.seq,
            shedder(),
        )
        .await?,
    );

    let q = declare(session, keys.config()).await?;
    let s = shared.clone();
    let shed = shedder();
    tasks.push(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            if !shed.admit() {
                reply_busy(&query, &shed, &s.keys.config()).await;
                continue;
            }
            match asked_format(&query) {
                Ok(f) => reply_ok(&query, &s.keys.config(), &s.config, f).await,
                Err(r) => reply_err(&query, &r, Format::MsgPack).await,
            }
        }
    }));

    tasks.push(
        events_queryable::<EventMessage>(session, keys.events(), |e| e.seq, shedder()).await?,
    );

    let q = declare(session, keys.workspace()).await?;
    let s = shared.clone();
    let shed = shedder();
    tasks.push(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            if !shed.admit() {
                reply_busy(&query, &shed, &s.keys.workspace()).await;
                continue;
            }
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
    let estop = verb == Some(Verb::Estop);
    let checked = async {
        exact_key(&query)?;
        // `estop` reads no payload at all (nothing it carries can refuse or delay it), and
        // stopping twice is stopping: it needs no request id.
        if estop {
            return checked_command(s, &query, &[]).await;
        }
        let payload = command_payload(&query)?;
        let judge = checked_command(s, &query, &payload.bytes);
        s.taken
            .once(payload.request_id.as_deref(), payload.asked.clone(), judge)
            .await
    };
    answer_command(&query, estop, checked).await
}

/// Checks a command (its payload without the request id) and hands it to the loop.
async fn checked_command(
    s: &Shared,
    query: &Query,
    bytes: &[u8],
) -> Result<CommandReply, Rejected> {
    let key = query.key_expr();
    let verb = s.keys.verb_of(key.as_str()).map_err(|leaf| Rejected {
        code: RejectCode::UnknownVerb,
        reason: stinger_proto::wire::parse_verb(&leaf)
            .err()
            .unwrap_or_else(|| format!("unknown verb {leaf:?}")),
    })?;
    let request = if verb == Verb::Estop {
        VerbRequest::Command(Command::Estop)
    } else {
        codec::decode_verb(verb, bytes, &encoding_of(query))?.0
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
            check_holder_key(&s.keys, key.as_str(), &args.holder_id)?;
            args.check()?;
            if let Some(session) = &s.holders {
                check_holder_live(session, s.keys.namespace(), &args.holder_id).await?;
            }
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

/// A holder report goes to `cmd/holder/{holder_id}` and names the same holder in its payload:
/// the key is what secure mode's access control lets only that holder's certificate send on.
fn check_holder_key(keys: &RobotKeys, key: &str, holder_id: &str) -> Result<(), Rejected> {
    match keys.holder_of(key) {
        Some(keyed) if keyed == holder_id => Ok(()),
        Some(keyed) => Err(Rejected {
            code: RejectCode::OutOfRange,
            reason: format!(
                "holder_id = {holder_id:?} is not the holder of the key ({keyed:?}): a holder \
                 reports in its own name only, on {}",
                keys.holder(keyed)
            ),
        }),
        None => Err(Rejected {
            code: RejectCode::OutOfRange,
            reason: format!(
                "a holder report goes to {} (the holder's id as the key's last chunk), not {key}",
                keys.holder("{holder_id}")
            ),
        }),
    }
}

/// How long the holder's session token is looked for: a liveliness query on the fleet's
/// network answers in milliseconds; a holder not found by then is not there.
const HOLDER_LIVE_WAIT: std::time::Duration = std::time::Duration::from_secs(2);

/// Only a live deployment robot may say it grips: its session token
/// (`{ns}/deployer/{id}/session/*`, declared by its service; in secure mode only its own
/// certificate may declare it) must be on the network now.
async fn check_holder_live(
    session: &zenoh::Session,
    namespace: &str,
    holder_id: &str,
) -> Result<(), Rejected> {
    let keys = RoleKeys::new(namespace, Role::Deployer, holder_id).map_err(|e| Rejected {
        code: RejectCode::OutOfRange,
        reason: format!("holder_id: {e}"),
    })?;
    let sessions = format!("{}/session/*", keys.liveliness());
    let replies = session
        .liveliness()
        .get(&sessions)
        .timeout(HOLDER_LIVE_WAIT)
        .await
        .map_err(|e| Rejected {
            code: RejectCode::Unavailable,
            reason: format!("cannot look for holder {holder_id}'s session token: {e}"),
        })?;
    while let Ok(reply) = replies.recv_async().await {
        if reply.result().is_ok() {
            return Ok(());
        }
    }
    Err(Rejected {
        code: RejectCode::HolderOffline,
        reason: format!(
            "deployment robot {holder_id} is not on the network (no session token {sessions}): \
             only a live deployment robot may report a grip"
        ),
    })
}
