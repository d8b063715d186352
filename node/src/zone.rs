//! The zone queryable every robot declares on `{ns}/zone/*/*` (`stinger_proto::zone`): an
//! order's key and payload checked here, the order handed to the robot's loop, its answer
//! replied. Every robot answers, so the sender learns who heard the order.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;

use stinger_proto::codec::{self, Format};
use stinger_proto::wire::Rejected;
use stinger_proto::zone::{parse_zone_key, zone_queryable_key, ZoneAction, ZoneAnswer, ZoneOrder};
use tokio::task::JoinHandle;
use zenoh::query::Query;

use crate::query::{asked_format, declare, encoding_of, payload_of, reply_err, reply_ok};
use crate::ServiceError;

/// What the robot's loop answers to an order: its answer, or why it refused.
pub type ZoneReply = Pin<Box<dyn Future<Output = Result<ZoneAnswer, Rejected>> + Send>>;

/// Hands a checked order (zone, action, order) to the robot's loop.
pub type ZoneHandler = Arc<dyn Fn(String, ZoneAction, ZoneOrder) -> ZoneReply + Send + Sync>;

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
