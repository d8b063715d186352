//! [`Digest`]: what the recorder and the live bridge make of one decoded sample: the message on
//! its key's channel (with its schema and the metadata replay needs) and the robot's scene
//! messages it gives. Pure.

use std::collections::BTreeMap;

use crate::file::{ChannelSchema, META_NAMESPACE, META_RELATIVE_KEY};
use crate::scene::SceneBuilder;
use crate::topics::Topic;

/// One message to write or send.
#[derive(Debug, Clone)]
pub struct Outgoing {
    /// Its channel's topic (a full key).
    pub topic: String,
    /// The channel's schema.
    pub schema: ChannelSchema,
    /// The channel's metadata (a recorded key's: its relative key and namespace).
    pub metadata: BTreeMap<String, String>,
    /// The message, JSON.
    pub json: Vec<u8>,
}

/// Turns samples of one namespace into channels' messages.
pub struct Digest {
    ns: String,
    scene: Option<SceneBuilder>,
}

impl Digest {
    /// For namespace `ns`, with the robots' scene or without.
    pub fn new(ns: &str, scene: bool) -> Self {
        Self {
            ns: ns.to_string(),
            scene: scene.then(SceneBuilder::default),
        }
    }

    /// The namespace.
    pub fn namespace(&self) -> &str {
        &self.ns
    }

    /// The messages a sample on `key` (decoded to `value`) makes; none outside the namespace.
    pub fn take(&mut self, key: &str, value: &serde_json::Value, time_ns: u64) -> Vec<Outgoing> {
        let Some(topic) = Topic::of(&self.ns, key) else {
            return Vec::new();
        };
        let mut metadata = BTreeMap::new();
        metadata.insert(META_RELATIVE_KEY.to_string(), topic.relative.clone());
        metadata.insert(META_NAMESPACE.to_string(), self.ns.clone());
        let mut out = vec![Outgoing {
            topic: key.to_string(),
            schema: ChannelSchema::of_kind(topic.kind),
            metadata,
            json: serde_json::to_vec(value).unwrap_or_default(),
        }];
        if let Some(scene) = self.scene.as_mut() {
            for s in scene.take(&topic, value, time_ns) {
                out.push(Outgoing {
                    topic: format!("{}/{}", self.ns, s.topic),
                    schema: s.schema,
                    metadata: BTreeMap::new(),
                    json: serde_json::to_vec(&s.message).unwrap_or_default(),
                });
            }
        }
        out
    }
}
