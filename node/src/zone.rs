//! The zone queryable every robot declares on `{ns}/zone/*/*` (`stinger_proto::zone`): an
//! order's key and payload checked here, the order handed to the robot's loop, its answer
//! replied. Every robot answers, so the sender learns who heard the order.
//!
//! A robot also answers its fences on `{ns}/zone/fences`, and asks that key as it starts
//! ([`learn_fences`]): a stop sent before it started holds it too. What it learns only ever
//! stops it (each fence is applied as a stop order, checked like one), so a peer that lies can
//! stop a robot but never free one.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;

use stinger_proto::codec::{self, Format};
use stinger_proto::wire::Rejected;
use stinger_proto::zone::{
    fences_key, merge_fences, parse_zone_key, zone_queryable_key, Fence, ZoneAction, ZoneAnswer,
    ZoneOrder, MAX_FENCES,
};
use tokio::task::JoinHandle;
use zenoh::query::Query;
use zenoh::query::{ConsolidationMode, QueryTarget};

use crate::query::{asked_format, declare, encoding_of, payload_of, reply_err, reply_ok};
use crate::ServiceError;

/// What the robot's loop answers to an order: its answer, or why it refused.
pub type ZoneReply = Pin<Box<dyn Future<Output = Result<ZoneAnswer, Rejected>> + Send>>;

/// Hands a checked order (zone, action, order) to the robot's loop.
pub type ZoneHandler = Arc<dyn Fn(String, ZoneAction, ZoneOrder) -> ZoneReply + Send + Sync>;

/// What the robot's loop answers when asked for its fences.
pub type FencesReply = Pin<Box<dyn Future<Output = Vec<Fence>> + Send>>;

/// Asks the robot's loop for its fences.
pub type FencesHandler = Arc<dyn Fn() -> FencesReply + Send + Sync>;

/// How long a starting robot waits for its peers' fences.
pub const LEARN_WITHIN: std::time::Duration = std::time::Duration::from_secs(2);

/// Declares the fences queryable of a robot in namespace `ns`.
pub async fn fences_queryable(
    session: &zenoh::Session,
    ns: &str,
    handler: FencesHandler,
) -> Result<JoinHandle<()>, ServiceError> {
    let key = fences_key(ns);
    let q = declare(session, key.clone()).await?;
    Ok(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            let (key, handler) = (key.clone(), handler.clone());
            tokio::spawn(async move {
                let fences = handler().await;
                // Nothing stopped: nothing to say (a starting robot waits for answers only).
                if !fences.is_empty() {
                    let format = asked_format(&query).unwrap_or(Format::MsgPack);
                    reply_ok(&query, &key, &fences, format).await;
                }
            });
        }
    }))
}

/// Asks every robot for its fences and applies them to this one through `handler` (as stop
/// orders, checked like any): the number of fences applied. A reply that does not decode, or
/// a fence whose order is bad, is skipped and logged.
pub async fn learn_fences(session: &zenoh::Session, ns: &str, handler: &ZoneHandler) -> usize {
    let replies = match session
        .get(fences_key(ns))
        .target(QueryTarget::All)
        .consolidation(ConsolidationMode::None)
        .timeout(LEARN_WITHIN)
        .await
    {
        Ok(r) => r,
        Err(e) => {
            tracing::warn!("could not ask the fleet for stopped zones: {e}");
            return 0;
        }
    };
    let mut heard = Vec::new();
    while let Ok(reply) = replies.recv_async().await {
        let Ok(sample) = reply.result() else { continue };
        let bytes = sample.payload().to_bytes();
        match codec::decode::<Vec<Fence>>(&bytes, &sample.encoding().to_string()) {
            Ok((fences, _)) => heard.extend(fences.into_iter().take(MAX_FENCES)),
            Err(e) => tracing::warn!("a fences answer that does not decode: {e}"),
        }
    }
    let mut applied = 0;
    for fence in merge_fences(heard) {
        let order = fence.as_order();
        let checked = order.check(ZoneAction::Stop).map_err(|r| r.reason);
        match checked {
            Ok(()) => match handler(fence.zone.clone(), ZoneAction::Stop, order).await {
                Ok(_) => applied += 1,
                Err(r) => tracing::warn!("learnt fence {} refused: {}", fence.zone, r.reason),
            },
            Err(why) => tracing::warn!("learnt fence {} skipped: {why}", fence.zone),
        }
    }
    applied
}

/// Declares the zone queryable of a robot in namespace `ns`.
pub async fn zone_queryable(
    session: &zenoh::Session,
    ns: &str,
    handler: ZoneHandler,
) -> Result<JoinHandle<()>, ServiceError> {
    let q = declare(session, zone_queryable_key(ns)).await?;
    let ns = ns.to_string();
    Ok(tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            let (ns, handler) = (ns.clone(), handler.clone());
            tokio::spawn(async move { answer(&ns, &query, &handler).await });
        }
    }))
}

/// Now by the wall clock, milliseconds since the Unix epoch, for a zone event's stamp (`None`
/// before the epoch: a clock never set).
pub fn now_unix_ms() -> Option<u64> {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .ok()
        .and_then(|d| u64::try_from(d.as_millis()).ok())
}

async fn answer(ns: &str, query: &Query, handler: &ZoneHandler) {
    // `{ns}/zone/*/*` also meets queries meant for other keys (`{ns}/*/*/status`, `{ns}/**`):
    // those are not orders, and get no answer from here (the query ends as this one drops).
    let addressed = query
        .key_expr()
        .as_str()
        .strip_prefix(ns)
        .is_some_and(|rest| rest.starts_with("/zone/"));
    if !addressed {
        return;
    }
    let format = asked_format(query).unwrap_or(Format::MsgPack);
    match judged(ns, query, handler).await {
        Ok(a) => reply_ok(query, query.key_expr().as_str(), &a, format).await,
        Err(r) => reply_err(query, &r, format).await,
    }
}

async fn judged(ns: &str, query: &Query, handler: &ZoneHandler) -> Result<ZoneAnswer, Rejected> {
    let (zone, action) = parse_zone_key(ns, query.key_expr().as_str())?;
    let size = query.payload().map_or(0, |p| p.len());
    codec::check_request_size(size).map_err(Rejected::from)?;
    let bytes = payload_of(query);
    let format = codec::payload_format(&encoding_of(query), &bytes);
    let order: ZoneOrder = codec::decode_request_as(&bytes, format).map_err(Rejected::from)?;
    order.check(action)?;
    handler(zone.to_string(), action, order).await
}
