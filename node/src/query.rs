//! The query side every robot's node shares (`docs/zenoh-interface.md`): the answer format a
//! query asks for, replies and refusals by the codec's rules, the `status` queryable answered
//! from a per-format cache, the `events` queryable over the publisher's cache, and the command
//! answer (an `estop`'s reply is never refused for its format).

use std::sync::Mutex;
use std::time::Duration;

use serde::Serialize;
use stinger_proto::codec::{self, Format};
use stinger_proto::mission::Verb;
use stinger_proto::wire::{CommandReply, RejectCode, Rejected};
use tokio::sync::{oneshot, watch};
use tokio::task::JoinHandle;
use zenoh::bytes::Encoding;
use zenoh::handlers::FifoChannelHandler;
use zenoh::query::{ConsolidationMode, Query, Queryable, ReplyKeyExpr};
use zenoh::sample::Locality;
use zenoh::Wait;

use crate::shed::Shedder;
use crate::ServiceError;

/// How long a command waits for the robot's loop before it is refused as unavailable.
const LOOP_ANSWER_TIMEOUT: Duration = Duration::from_secs(2);
/// How long the `events` queryable waits for the publisher's cache (in this process).
const CACHE_QUERY_TIMEOUT: Duration = Duration::from_secs(2);

/// The answer format a query asks for, given its (optional) payload.
pub fn asked_format(query: &Query) -> Result<Format, Rejected> {
    let param = query.parameters().get(codec::FORMAT_PARAM);
    codec::reply_format(param, payload_head_format(query)).map_err(Rejected::from)
}

/// The format a query's payload is written in, judged from its first slice only, so an
/// oversized payload is not copied to be sniffed.
pub fn payload_head_format(query: &Query) -> Option<Format> {
    query.payload().map(|p| {
        let head = p.slices().find(|s| !s.is_empty()).unwrap_or(&[]);
        codec::payload_format(&encoding_of(query), head)
    })
}

/// The query payload's encoding, as text (empty when none).
pub fn encoding_of(query: &Query) -> String {
    query.encoding().map(|e| e.to_string()).unwrap_or_default()
}

/// The query's payload, copied out (empty when none).
pub fn payload_of(query: &Query) -> Vec<u8> {
    query
        .payload()
        .map(|p| p.to_bytes().into_owned())
        .unwrap_or_default()
}

/// Replies `value` on `key` (the queryable's own key: a wildcard query gets the concrete one).
pub async fn reply_ok<T: Serialize>(query: &Query, key: &str, value: &T, format: Format) {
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
pub async fn reply_err<T: Serialize>(query: &Query, body: &T, format: Format) {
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

/// Declares a queryable on `key`, its queries on a channel.
pub async fn declare(
    session: &zenoh::Session,
    key: String,
) -> Result<Queryable<FifoChannelHandler<Query>>, ServiceError> {
    session
        .declare_queryable(key)
        .await
        .map_err(ServiceError::zenoh)
}

/// The `status` queryable of any robot on `key`: answered straight from Zenoh's callback (no
/// hop to a task, it is the hot path), from a per-format cache so each status (numbered by
/// `seq`) is encoded once however often it is asked for. Neither the watch read nor the cache
/// lock waits on the robot's loop for longer than a copy. Past `shedder`'s rate a query gets
/// `busy` at once ([`crate::shed`]). The task only keeps the queryable declared until the
/// service aborts it.
pub async fn status_queryable<T: Serialize + Send + Sync + 'static>(
    session: &zenoh::Session,
    key: String,
    status: watch::Receiver<T>,
    seq: fn(&T) -> u64,
    shedder: Shedder,
) -> Result<JoinHandle<()>, ServiceError> {
    let cache: Mutex<Option<(u64, Format, Vec<u8>)>> = Mutex::new(None);
    let reply_key = key.clone();
    let status_q = session
        .declare_queryable(key)
        .callback(move |query| {
            if !shedder.admit() {
                return reply_busy_now(&query, &shedder, &reply_key);
            }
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
/// oldest first (by `seq`); past `shedder`'s rate, `busy`.
pub async fn events_queryable<T>(
    session: &zenoh::Session,
    key: String,
    seq: fn(&T) -> u64,
    shedder: Shedder,
) -> Result<JoinHandle<()>, ServiceError>
where
    T: Serialize + serde::de::DeserializeOwned + Send + Sync + 'static,
{
    let q = declare(session, key.clone()).await?;
    let own = session.clone();
    Ok(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            if !shedder.admit() {
                reply_busy(&query, &shedder, &key).await;
                continue;
            }
            let events = cached_events::<T>(&own, &key, seq).await;
            match asked_format(&query) {
                Ok(f) => reply_ok(&query, &key, &events, f).await,
                Err(r) => reply_err(&query, &r, Format::MsgPack).await,
            }
        }
    }))
}

/// Answers a query shed by `shedder` with `busy`, in the format it asked for (MessagePack
/// when that cannot be read), from Zenoh's callback.
pub fn reply_busy_now(query: &Query, shedder: &Shedder, key: &str) {
    let format = asked_format(query).unwrap_or(Format::MsgPack);
    if let Ok(bytes) = codec::encode(&shedder.busy(key), format) {
        let _ = query
            .reply_err(bytes)
            .encoding(Encoding::from(format.encoding()))
            .wait();
    }
}

/// [`reply_busy_now`] from a task.
pub async fn reply_busy(query: &Query, shedder: &Shedder, key: &str) {
    let format = asked_format(query).unwrap_or(Format::MsgPack);
    reply_err(query, &shedder.busy(key), format).await
}

/// The refusal of a robot whose loop cannot answer (`why`: "has stopped", ...).
pub fn unavailable(why: &str) -> Rejected {
    Rejected {
        code: RejectCode::Unavailable,
        reason: format!("control loop {why}"),
    }
}

/// The loop's answer to a request, or `unavailable` when it has stopped or does not answer
/// (any robot's loop: the fleet robots' too).
pub async fn await_loop<T>(rx: oneshot::Receiver<T>) -> Result<T, Rejected> {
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

/// Answers a command query of any robot: the reply's format negotiated by the contract's
/// rules (an `estop`'s is never refused: JSON when its `format` cannot be read), then the
/// accepted reply, or the refusal as an error reply `{"result": "rejected", code, reason}`.
pub async fn answer_command<R, F>(query: &Query, estop: bool, checked: F)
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
pub fn exact_key(query: &Query) -> Result<(), Rejected> {
    let key = query.key_expr();
    if key.is_wild() {
        return Err(Rejected {
            code: RejectCode::WildcardKey,
            reason: format!("commands need an exact key, not the wildcard {key}"),
        });
    }
    Ok(())
}

/// A command's payload, its size checked before a byte is copied and its `request_id` taken
/// out (`stinger_proto::codec::request_id`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CommandPayload {
    /// The client's id for the request, where it gave one.
    pub request_id: Option<String>,
    /// The payload without the id.
    pub bytes: Vec<u8>,
    /// What the request asks, to tell a repeat from another command under the same id: the
    /// key and the payload without the id.
    pub asked: Vec<u8>,
}

/// Reads a command query's payload (not for `estop`, which reads none).
pub fn command_payload(query: &Query) -> Result<CommandPayload, Rejected> {
    let size = query.payload().map_or(0, |p| p.len());
    codec::check_request_size(size).map_err(Rejected::from)?;
    let raw = payload_of(query);
    let format = codec::payload_format(&encoding_of(query), &raw);
    let identified = codec::take_request_id(&raw, format).map_err(Rejected::from)?;
    let mut asked = query.key_expr().as_str().as_bytes().to_vec();
    asked.push(0);
    asked.extend_from_slice(&identified.payload);
    Ok(CommandPayload {
        request_id: identified.request_id,
        bytes: identified.payload,
        asked,
    })
}
