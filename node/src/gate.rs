//! A simulated gate's device (`docs/fleet.md`, "Gates"): it answers `{ns}/gate/{gate}/trip`
//! (its beam broken) by sending a zone stop for every zone it guards at once, from its own
//! session, and replies what each stop did. A real gate's controller would send the same
//! stops on its own input; the query stands in for the person walking through the beam.
//!
//! The stop latches, as a light curtain's safety relay does: the gate never clears a zone.
//! A trip while the zone is stopped sends the stop again (an order is idempotent).

use std::time::Duration;

use stinger_client::Fleet;
use stinger_proto::codec::{self, Format};
use stinger_proto::wire::{RejectCode, Rejected};
use stinger_proto::zone::gate::{
    check_gate_name, gate_sender, gate_trip_key, GateAnswer, GateSpec, GateTrip, GateZoneResult,
};
use stinger_proto::zone::{ZoneAction, ZoneOrder};
use tokio::task::JoinHandle;
use zenoh::query::Query;

use crate::query::{asked_format, declare, encoding_of, payload_of, reply_err, reply_ok};
use crate::zone::now_unix_ms;
use crate::ServiceError;

/// A running gate: its queryable is undeclared when this is dropped.
pub struct GateDevice {
    task: JoinHandle<()>,
}

impl Drop for GateDevice {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// The stop orders a gate sends, one per zone, each checked: a gate whose zone could not be
/// stopped is refused before it is declared.
fn orders(spec: &GateSpec) -> Result<Vec<(String, ZoneOrder)>, Rejected> {
    check_gate_name(&spec.name)?;
    if spec.zones.is_empty() {
        return Err(Rejected {
            code: RejectCode::OutOfRange,
            reason: format!("gate {}: guards no zone", spec.name),
        });
    }
    spec.zones
        .iter()
        .map(|z| {
            let order = ZoneOrder {
                by: gate_sender(&spec.name),
                from_m: z.from_m,
                to_m: z.to_m,
                margin_m: spec.margin_m,
            };
            stinger_proto::keys::validate_id(&z.zone)
                .map_err(|e| Rejected {
                    code: RejectCode::OutOfRange,
                    reason: format!("zone: {e}"),
                })
                .and_then(|()| order.check(ZoneAction::Stop))
                .map_err(|r| Rejected {
                    code: r.code,
                    reason: format!("gate {} zone {}: {}", spec.name, z.zone, r.reason),
                })?;
            Ok((z.zone.clone(), order))
        })
        .collect()
}

/// Runs gate `spec` on `fleet`'s session: each trip sends its stops and waits up to
/// `answer_within` for the robots' answers.
pub async fn serve_gate(
    fleet: &Fleet,
    spec: GateSpec,
    answer_within: Duration,
) -> Result<GateDevice, ServiceError> {
    let orders = orders(&spec).map_err(|r| ServiceError::Config(r.reason))?;
    let q = declare(
        fleet.session(),
        gate_trip_key(fleet.namespace(), &spec.name),
    )
    .await?;
    let fleet = fleet.clone();
    let task = tokio::spawn(async move {
        while let Ok(query) = q.recv_async().await {
            let format = asked_format(&query).unwrap_or(Format::MsgPack);
            match trip(&fleet, &spec.name, &orders, &query, answer_within).await {
                Ok(a) => reply_ok(&query, query.key_expr().as_str(), &a, format).await,
                Err(r) => reply_err(&query, &r, format).await,
            }
        }
    });
    Ok(GateDevice { task })
}

async fn trip(
    fleet: &Fleet,
    gate: &str,
    orders: &[(String, ZoneOrder)],
    query: &Query,
    answer_within: Duration,
) -> Result<GateAnswer, Rejected> {
    let size = query.payload().map_or(0, |p| p.len());
    codec::check_request_size(size).map_err(Rejected::from)?;
    let bytes = payload_of(query);
    let format = codec::payload_format(&encoding_of(query), &bytes);
    let tripped: GateTrip = codec::decode_request_as(&bytes, format).map_err(Rejected::from)?;
    tripped.check()?;
    let at_unix_ms = now_unix_ms();
    tracing::warn!(
        "gate {gate} tripped by {}: stopping {}",
        tripped.by,
        orders
            .iter()
            .map(|(z, _)| z.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    // Every zone's stop at once: none waits for another's answers.
    let sent = orders
        .iter()
        .map(|(zone, order)| fleet.zone(zone, ZoneAction::Stop, order, answer_within));
    let reports = futures_util::future::join_all(sent).await;
    let zones = orders
        .iter()
        .zip(reports)
        .map(|((zone, _), report)| match report {
            Ok(r) => GateZoneResult {
                zone: zone.clone(),
                stopped: r.stopped().map(|a| a.robot.clone()).collect(),
                outside: r
                    .answers
                    .iter()
                    .filter(|a| !a.stopped)
                    .map(|a| a.robot.clone())
                    .collect(),
                silent: r.silent,
                refused: r.refusals,
                not_counted: r.untrusted,
                error: None,
            },
            Err(e) => GateZoneResult {
                zone: zone.clone(),
                error: Some(format!("the stop could not be sent: {e}")),
                ..GateZoneResult::default()
            },
        })
        .collect();
    Ok(GateAnswer {
        gate: gate.to_string(),
        tripped_by: tripped.by,
        at_unix_ms,
        zones,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use stinger_proto::zone::gate::GateZone;

    fn spec(zones: Vec<GateZone>) -> GateSpec {
        GateSpec {
            name: "curtain-30".into(),
            station_m: 30.0,
            zones,
            margin_m: 3.0,
        }
    }

    #[test]
    fn a_gate_sends_one_stop_a_zone_by_its_own_name() {
        let o = orders(&spec(vec![
            GateZone {
                zone: "zone-1".into(),
                from_m: 18.0,
                to_m: 39.0,
            },
            GateZone {
                zone: "zone-2".into(),
                from_m: 45.0,
                to_m: 70.0,
            },
        ]))
        .unwrap();
        assert_eq!(o.len(), 2);
        assert_eq!(o[1].0, "zone-2");
        assert_eq!(o[1].1.by, "gate/curtain-30");
        assert_eq!(
            (o[1].1.from_m, o[1].1.to_m, o[1].1.margin_m),
            (45.0, 70.0, 3.0)
        );
    }

    #[test]
    fn a_gate_that_could_not_stop_its_zone_is_refused_before_it_runs() {
        assert!(orders(&spec(vec![]))
            .unwrap_err()
            .reason
            .contains("guards no zone"));
        let backwards = GateZone {
            zone: "zone-1".into(),
            from_m: 39.0,
            to_m: 18.0,
        };
        let e = orders(&spec(vec![backwards])).unwrap_err();
        assert!(e.reason.contains("zone-1"), "{e:?}");
        let bad_name = GateZone {
            zone: "a/b".into(),
            from_m: 1.0,
            to_m: 2.0,
        };
        assert!(orders(&spec(vec![bad_name])).is_err());
    }
}
