//! [`Digest`]: what the recorder and the live bridge make of one sample: the message on its
//! key's channel (with its schema and the metadata replay needs) and the robot's scene messages
//! it gives. Pure.
//!
//! Telemetry is most of a fleet's messages (250 Hz a Stinger) and the scene does not read it:
//! a sample the scene does not read is transcoded from the wire straight to JSON, without a
//! `serde_json::Value` in between, and each channel's schema and metadata are made once and
//! shared (`Arc`), so a message costs its transcoding and little else.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use serde::Serialize;
use stinger_proto::codec::payload_format;

use crate::file::{ChannelSchema, META_NAMESPACE, META_RELATIVE_KEY};
use crate::scene::SceneBuilder;
use crate::topics::{MessageKind, Topic};
pub use crate::transcode::NotDecoded;

/// One message to write or send.
#[derive(Debug, Clone)]
pub struct Outgoing {
    /// Its channel's topic (a full key).
    pub topic: String,
    /// The channel's schema.
    pub schema: ChannelSchema,
    /// The channel's metadata (a recorded key's: its relative key and namespace).
    pub metadata: Arc<BTreeMap<String, String>>,
    /// The message, JSON.
    pub json: Vec<u8>,
}

/// A recorded key's channel, made once.
#[derive(Debug, Clone)]
struct KeyChannel {
    topic: Topic,
    schema: ChannelSchema,
    metadata: Arc<BTreeMap<String, String>>,
}

/// Turns samples of one namespace into channels' messages.
pub struct Digest {
    ns: String,
    scene: Option<SceneBuilder>,
    schemas: HashMap<MessageKind, ChannelSchema>,
    keys: HashMap<String, KeyChannel>,
    no_metadata: Arc<BTreeMap<String, String>>,
}

impl Digest {
    /// For namespace `ns`, with the robots' scene or without.
    pub fn new(ns: &str, scene: bool) -> Self {
        Self {
            ns: ns.to_string(),
            scene: scene.then(SceneBuilder::default),
            schemas: HashMap::new(),
            keys: HashMap::new(),
            no_metadata: Arc::new(BTreeMap::new()),
        }
    }

    /// The namespace.
    pub fn namespace(&self) -> &str {
        &self.ns
    }

    /// The channel of `key`, made the first time; `None` outside the namespace.
    fn channel(&mut self, key: &str) -> Option<KeyChannel> {
        if let Some(c) = self.keys.get(key) {
            return Some(c.clone());
        }
        let topic = Topic::of(&self.ns, key)?;
        let schema = self
            .schemas
            .entry(topic.kind)
            .or_insert_with(|| ChannelSchema::of_kind(topic.kind))
            .clone();
        let mut metadata = BTreeMap::new();
        metadata.insert(META_RELATIVE_KEY.to_string(), topic.relative.clone());
        metadata.insert(META_NAMESPACE.to_string(), self.ns.clone());
        let channel = KeyChannel {
            topic,
            schema,
            metadata: Arc::new(metadata),
        };
        self.keys.insert(key.to_string(), channel.clone());
        Some(channel)
    }

    /// Whether the scene reads samples of `kind` (so they are decoded, not only transcoded).
    fn scene_reads(&self, kind: MessageKind) -> bool {
        self.scene.is_some() && SceneBuilder::reads(kind)
    }

    fn key_message(key: &str, c: &KeyChannel, json: Vec<u8>) -> Outgoing {
        Outgoing {
            topic: key.to_string(),
            schema: c.schema.clone(),
            metadata: c.metadata.clone(),
            json,
        }
    }

    /// The messages a sample on `key` (decoded to `value`) makes; none outside the namespace.
    pub fn take(&mut self, key: &str, value: &serde_json::Value, time_ns: u64) -> Vec<Outgoing> {
        let Some(c) = self.channel(key) else {
            return Vec::new();
        };
        let json = serde_json::to_vec(value).unwrap_or_default();
        let mut out = vec![Self::key_message(key, &c, json)];
        if let Some(scene) = self.scene.as_mut() {
            for s in scene.take(&c.topic, value, time_ns) {
                out.push(Outgoing {
                    topic: format!("{}/{}", self.ns, s.topic),
                    schema: s.schema,
                    metadata: self.no_metadata.clone(),
                    json: serde_json::to_vec(&s.message).unwrap_or_default(),
                });
            }
        }
        out
    }

    /// The messages a sample on `key` makes, from its payload as it came off the wire
    /// (`encoding` says JSON or MessagePack); none outside the namespace.
    pub fn take_wire(
        &mut self,
        key: &str,
        bytes: &[u8],
        encoding: &str,
        time_ns: u64,
    ) -> Result<Vec<Outgoing>, NotDecoded> {
        let Some(c) = self.channel(key) else {
            return Ok(Vec::new());
        };
        let format = payload_format(encoding, bytes);
        if self.scene_reads(c.topic.kind) {
            let value = stinger_proto::codec::decode_as::<serde_json::Value>(bytes, format)
                .map_err(|e| NotDecoded {
                    format: crate::transcode::format_name(format),
                    detail: e.to_string(),
                })?;
            return Ok(self.take(key, &value, time_ns));
        }
        let json = crate::transcode::to_json(bytes, format)?;
        Ok(vec![Self::key_message(key, &c, json)])
    }

    /// The messages a program's own `message` on `key` makes (a headless run's, a campaign's
    /// report); none outside the namespace.
    pub fn take_message<T: Serialize>(
        &mut self,
        key: &str,
        message: &T,
        time_ns: u64,
    ) -> Result<Vec<Outgoing>, NotDecoded> {
        let Some(c) = self.channel(key) else {
            return Ok(Vec::new());
        };
        let not_json = |e: serde_json::Error| NotDecoded {
            format: "json",
            detail: e.to_string(),
        };
        if self.scene_reads(c.topic.kind) {
            let value = serde_json::to_value(message).map_err(not_json)?;
            return Ok(self.take(key, &value, time_ns));
        }
        let json = serde_json::to_vec(message).map_err(not_json)?;
        Ok(vec![Self::key_message(key, &c, json)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stinger_proto::codec::{encode, Format};
    use stinger_proto::wire::TelemetrySample;

    #[test]
    fn a_transcoded_sample_is_the_decoded_one_field_for_field() {
        let sample = TelemetrySample {
            step: 12,
            phase: stinger_proto::mission::Phase::Braced,
            frame: stinger_proto::SensorFrame {
                time_s: 0.25,
                leg_force_n: [280.5, 140.25, -0.0],
                ..Default::default()
            },
        };
        let wire = encode(&sample, Format::MsgPack).unwrap();
        let mut d = Digest::new("fleet", true);
        let out = d
            .take_wire(
                "fleet/stinger/s1/telemetry",
                &wire,
                "application/msgpack",
                7,
            )
            .unwrap();
        assert_eq!(out.len(), 1, "the scene does not read telemetry");
        let got: serde_json::Value = serde_json::from_slice(&out[0].json).unwrap();
        assert_eq!(got, serde_json::to_value(&sample).unwrap());
        assert_eq!(out[0].schema.name, "stinger.TelemetrySample");
        assert_eq!(out[0].metadata[META_RELATIVE_KEY], "stinger/s1/telemetry");
        // The second sample of the key shares its channel's schema and metadata.
        let again = d
            .take_wire(
                "fleet/stinger/s1/telemetry",
                &wire,
                "application/msgpack",
                8,
            )
            .unwrap();
        assert!(Arc::ptr_eq(&out[0].metadata, &again[0].metadata));
        assert!(Arc::ptr_eq(
            out[0].schema.schema.as_ref().unwrap(),
            again[0].schema.schema.as_ref().unwrap()
        ));
    }

    #[test]
    fn a_payload_that_does_not_decode_is_refused_and_outside_keys_are_ignored() {
        let mut d = Digest::new("fleet", true);
        let e = d
            .take_wire(
                "fleet/stinger/s1/telemetry",
                &[0xc1],
                "application/msgpack",
                0,
            )
            .unwrap_err();
        assert_eq!(e.format, "msgpack");
        let trailing = [0x80, 0x01];
        assert!(d
            .take_wire(
                "fleet/stinger/s1/telemetry",
                &trailing,
                "application/msgpack",
                0
            )
            .is_err());
        assert!(d
            .take_wire(
                "other/stinger/s1/telemetry",
                &[0x80],
                "application/msgpack",
                0
            )
            .unwrap()
            .is_empty());
        let json = d
            .take_wire("fleet/x", br#"{"a": 1}"#, "application/json", 0)
            .unwrap();
        assert_eq!(json[0].json, br#"{"a":1}"#);
    }
}
