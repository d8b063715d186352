//! Zone stops from a client ([`Fleet::zone`]): the order sent to every robot at once (one
//! query that each robot's zone queryable answers), the answers weighed by who gave them; and
//! a gate's beam broken ([`Fleet::trip_gate`]), which makes the gate send its stops.
//!
//! An answer counts only when it comes from the session that speaks for the robot it names
//! (its `{ns}/{role}/{id}/session/{zid}` token): a stranger cannot make a robot look stopped.
//! Robots present (by their presence tokens) that gave no answer are listed, so a person knows
//! whom the order did not reach.

use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;

use serde::Serialize;
use stinger_proto::codec::{self, Format};
use stinger_proto::wire::Rejected;
use stinger_proto::zone::gate::{check_gate_name, gate_trip_key, GateAnswer, GateTrip};
use stinger_proto::zone::{check_zone_name, zone_key, ZoneAction, ZoneAnswer, ZoneOrder};
use zenoh::bytes::Encoding;
use zenoh::query::{ConsolidationMode, QueryTarget};
use zenoh::session::ZenohId;

use crate::answer::{answer_value, Answer};
use crate::fleet::Fleet;
use crate::ClientError;

/// What a zone order got back.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ZoneReport {
    /// The robots' answers, by robot (`stinger/s1`).
    pub answers: Vec<ZoneAnswer>,
    /// Refusals (a robot found the order bad), each in words.
    pub refusals: Vec<String>,
    /// Answers from a session that does not speak for the robot they name: not counted.
    pub untrusted: Vec<String>,
    /// Robots present that gave no answer.
    pub silent: Vec<String>,
}

impl ZoneReport {
    /// The robots a zone stops now.
    pub fn stopped(&self) -> impl Iterator<Item = &ZoneAnswer> {
        self.answers.iter().filter(|a| a.stopped)
    }
}

impl Fleet {
    /// Sends `action` on `zone` to every robot and gathers their answers for `timeout`.
    pub async fn zone(
        &self,
        zone: &str,
        action: ZoneAction,
        order: &ZoneOrder,
        timeout: Duration,
    ) -> Result<ZoneReport, ClientError> {
        check_zone_name(self.namespace(), zone).map_err(ClientError::Rejected)?;
        order.check(action).map_err(ClientError::Rejected)?;
        let key = zone_key(self.namespace(), zone, action);
        let payload = codec::encode(order, Format::MsgPack)?;
        let replies = self
            .session()
            .get(&key)
            .payload(payload)
            .encoding(Encoding::from(Format::MsgPack.encoding()))
            .target(QueryTarget::All)
            .consolidation(ConsolidationMode::None)
            .timeout(timeout)
            .await
            .map_err(ClientError::zenoh)?;
        // Who speaks for which robot is asked once the order is on its way: a stop waits for
        // nothing (the answers wait in `replies` meanwhile).
        let speakers = self.robot_sessions(timeout).await?;
        let mut report = ZoneReport::default();
        let mut answered = BTreeSet::new();
        while let Ok(reply) = replies.recv_async().await {
            let from = reply.replier_id().map(|id| id.zid());
            match reply.result() {
                Ok(sample) => {
                    let bytes = sample.payload().to_bytes();
                    let answer: ZoneAnswer =
                        match codec::decode(&bytes, &sample.encoding().to_string()) {
                            Ok((a, _)) => a,
                            Err(e) => {
                                report
                                    .untrusted
                                    .push(format!("an answer that does not decode: {e}"));
                                continue;
                            }
                        };
                    let speaks = from.is_some_and(|z| speakers.get(&answer.robot) == Some(&z));
                    if !speaks {
                        report.untrusted.push(format!(
                            "{} answered from session {}, which does not speak for it",
                            answer.robot,
                            from.map_or("unknown".into(), |z| z.to_string())
                        ));
                        continue;
                    }
                    if answered.insert(answer.robot.clone()) {
                        report.answers.push(answer);
                    }
                }
                Err(err) => {
                    let bytes = err.payload().to_bytes();
                    let why = match codec::decode::<Rejected>(&bytes, &err.encoding().to_string()) {
                        Ok((r, _)) => r.to_string(),
                        Err(_) => String::from_utf8_lossy(&bytes).into_owned(),
                    };
                    let who = from
                        .and_then(|z| speakers.iter().find(|(_, s)| **s == z))
                        .map_or("a session".to_string(), |(r, _)| r.clone());
                    report.refusals.push(format!("{who}: {why}"));
                }
            }
        }
        report.answers.sort_by(|a, b| a.robot.cmp(&b.robot));
        report.silent = speakers
            .keys()
            .filter(|r| !answered.contains(*r))
            .cloned()
            .collect();
        Ok(report)
    }

    /// Every robot's speaking session now, by `{role}/{id}` (from the session tokens
    /// `{ns}/{role}/{id}/session/{zid}`; a robot claimed by two sessions is left out).
    async fn robot_sessions(
        &self,
        timeout: Duration,
    ) -> Result<BTreeMap<String, ZenohId>, ClientError> {
        let prefix = format!("{}/", self.namespace());
        let replies = self
            .session()
            .liveliness()
            .get(format!("{}*/*/session/*", prefix))
            .timeout(timeout.min(Duration::from_secs(2)))
            .await
            .map_err(ClientError::zenoh)?;
        let mut claims: BTreeMap<String, BTreeSet<ZenohId>> = BTreeMap::new();
        while let Ok(reply) = replies.recv_async().await {
            let Ok(sample) = reply.result() else { continue };
            let Some(rest) = sample.key_expr().as_str().strip_prefix(&prefix) else {
                continue;
            };
            let mut chunks = rest.split('/');
            let (Some(role), Some(id), Some("session"), Some(zid), None) = (
                chunks.next(),
                chunks.next(),
                chunks.next(),
                chunks.next(),
                chunks.next(),
            ) else {
                continue;
            };
            if let Ok(zid) = zid.parse::<ZenohId>() {
                claims
                    .entry(format!("{role}/{id}"))
                    .or_default()
                    .insert(zid);
            }
        }
        Ok(claims
            .into_iter()
            .filter_map(|(robot, zids)| {
                let mut it = zids.into_iter();
                match (it.next(), it.next()) {
                    (Some(z), None) => Some((robot, z)),
                    _ => None,
                }
            })
            .collect())
    }
}

impl Fleet {
    /// Breaks gate `gate`'s beam (a simulated input, `by` saying who): the gate stops its zones
    /// and answers what each stop did. `NoReply` when no gate of that name is up.
    pub async fn trip_gate(
        &self,
        gate: &str,
        by: &str,
        timeout: Duration,
    ) -> Result<GateAnswer, ClientError> {
        check_gate_name(gate).map_err(ClientError::Rejected)?;
        let trip = GateTrip { by: by.to_string() };
        trip.check().map_err(ClientError::Rejected)?;
        let key = gate_trip_key(self.namespace(), gate);
        let replies = self
            .session()
            .get(&key)
            .payload(codec::encode(&trip, Format::MsgPack)?)
            .encoding(Encoding::from(Format::MsgPack.encoding()))
            .timeout(timeout)
            .await
            .map_err(ClientError::zenoh)?;
        match replies.recv_async().await {
            Ok(reply) => answer_value(Answer::of(&reply)),
            Err(_) => Err(ClientError::NoReply { key }),
        }
    }
}
