//! Key expressions of the fleet's Zenoh interface (wire contract v1), and the validation of the
//! names that go into them.
//!
//! Every key is `{ns}/stinger/{id}/...`; the robot's liveliness token is `{ns}/stinger/{id}`.
//! A namespace is one or more `/`-separated chunks, an id is a single chunk; a chunk is 1 to 64
//! characters from `[A-Za-z0-9_-]`, so neither can smuggle in a wildcard (`*`, `**`), a
//! selector (`?`, `;`, `=`) or an empty chunk.

use crate::mission::{parse_verb, Verb};

/// The namespace used when none is given.
pub const DEFAULT_NAMESPACE: &str = "fleet";
/// The robot id an agent takes and a tool addresses when none is given.
pub const DEFAULT_ROBOT_ID: &str = "s1";

/// The longest id or namespace chunk accepted.
pub const MAX_CHUNK_LEN: usize = 64;

/// Why a robot id or namespace was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyError {
    /// The id is empty, too long or has a character outside `[A-Za-z0-9_-]`.
    #[error("robot id {value:?} is invalid: {why}; allowed 1 to 64 characters from [A-Za-z0-9_-]")]
    BadId {
        /// The id given.
        value: String,
        /// What is wrong with it.
        why: String,
    },
    /// The namespace has an empty or invalid chunk.
    #[error(
        "namespace {value:?} is invalid: {why}; allowed '/'-separated chunks of 1 to 64 characters from [A-Za-z0-9_-]"
    )]
    BadNamespace {
        /// The namespace given.
        value: String,
        /// What is wrong with it.
        why: String,
    },
}

fn check_chunk(chunk: &str) -> Result<(), String> {
    if chunk.is_empty() {
        return Err("empty chunk".into());
    }
    if chunk.len() > MAX_CHUNK_LEN {
        return Err(format!("chunk of {} characters", chunk.len()));
    }
    match chunk
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
    {
        Some(c) => Err(format!("character {c:?}")),
        None => Ok(()),
    }
}

/// Checks a robot id (one key chunk).
pub fn validate_id(id: &str) -> Result<(), KeyError> {
    check_chunk(id).map_err(|why| KeyError::BadId {
        value: id.to_string(),
        why,
    })
}

/// Checks a namespace (one or more key chunks).
pub fn validate_namespace(ns: &str) -> Result<(), KeyError> {
    ns.split('/')
        .try_for_each(check_chunk)
        .map_err(|why| KeyError::BadNamespace {
            value: ns.to_string(),
            why,
        })
}

/// The key expression matching every robot's liveliness token in a namespace.
pub fn liveliness_all(ns: &str) -> String {
    format!("{ns}/stinger/*")
}

/// The robot id of a liveliness token key of namespace `ns`, or `None` for another key.
pub fn id_from_liveliness(ns: &str, key: &str) -> Option<String> {
    let rest = key.strip_prefix(ns)?.strip_prefix("/stinger/")?;
    validate_id(rest).ok().map(|()| rest.to_string())
}

/// The keys of one robot, built once from a validated namespace and id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RobotKeys {
    ns: String,
    id: String,
}

impl RobotKeys {
    /// Keys for robot `id` in namespace `ns`; both are validated.
    pub fn new(ns: &str, id: &str) -> Result<Self, KeyError> {
        validate_namespace(ns)?;
        validate_id(id)?;
        Ok(Self {
            ns: ns.to_string(),
            id: id.to_string(),
        })
    }

    /// The namespace.
    pub fn namespace(&self) -> &str {
        &self.ns
    }

    /// The robot id.
    pub fn id(&self) -> &str {
        &self.id
    }

    fn key(&self, leaf: &str) -> String {
        format!("{}/stinger/{}/{leaf}", self.ns, self.id)
    }

    /// The robot's liveliness token: `{ns}/stinger/{id}`.
    pub fn liveliness(&self) -> String {
        format!("{}/stinger/{}", self.ns, self.id)
    }

    /// Status publication and queryable.
    pub fn status(&self) -> String {
        self.key("status")
    }

    /// Telemetry publication (sensor frames, may drop).
    pub fn telemetry(&self) -> String {
        self.key("telemetry")
    }

    /// Events publication (reliable, with history).
    pub fn events(&self) -> String {
        self.key("events")
    }

    /// Command queryable of one verb.
    pub fn cmd(&self, verb: Verb) -> String {
        self.key(&format!("cmd/{}", verb.name()))
    }

    /// Every command of this robot: what the agent's command queryable is declared on, so an
    /// unknown verb still gets an answer (a rejection) instead of silence.
    pub fn cmd_all(&self) -> String {
        self.key("cmd/**")
    }

    /// The verb named by a command key of this robot, or the unknown leaf as an error. A holder
    /// report's key carries its holder's id (`cmd/holder/{holder_id}`, see [`Self::holder`]).
    pub fn verb_of(&self, key: &str) -> Result<Verb, String> {
        let prefix = self.key("cmd/");
        let leaf = key.strip_prefix(&prefix).unwrap_or(key);
        let verb = match leaf.split_once('/') {
            Some((verb, _)) if verb == Verb::Holder.name() => verb,
            _ => leaf,
        };
        parse_verb(verb).map_err(|_| leaf.to_string())
    }

    /// Where holder `holder_id` reports its grip: `cmd/holder/{holder_id}`. The id is in the
    /// key so that secure mode's access control can let each deployment robot's certificate
    /// report only in its own name (docs/security.md).
    pub fn holder(&self, holder_id: &str) -> String {
        self.key(&format!("cmd/{}/{holder_id}", Verb::Holder.name()))
    }

    /// The holder id a holder report's key names (`cmd/holder/{holder_id}`); `None` for the
    /// bare `cmd/holder` or another key.
    pub fn holder_of<'k>(&self, key: &'k str) -> Option<&'k str> {
        let id = key
            .strip_prefix(&self.key("cmd/"))?
            .strip_prefix(Verb::Holder.name())?
            .strip_prefix('/')?;
        validate_id(id).ok().map(|()| id)
    }

    /// Active configuration queryable.
    pub fn config(&self) -> String {
        self.key("config")
    }

    /// Reachable workspace queryable.
    pub fn workspace(&self) -> String {
        self.key("workspace")
    }

    /// The liveliness token naming the Zenoh session that speaks for this robot:
    /// `{ns}/stinger/{id}/session/{zid}`. Clients take replies and samples only from it.
    pub fn session(&self, zid: &str) -> String {
        self.key(&format!("session/{zid}"))
    }

    /// Every session token of this robot (normally one).
    pub fn sessions(&self) -> String {
        self.key("session/*")
    }

    /// The session id named by a session token key of this robot, or `None` for another key.
    pub fn zid_of_session<'a>(&self, key: &'a str) -> Option<&'a str> {
        let prefix = self.key("session/");
        key.strip_prefix(&prefix)
            .filter(|z| !z.is_empty() && z.chars().all(|c| c.is_ascii_hexdigit()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_holder_report_key_names_its_holder() {
        let k = RobotKeys::new("fleet", "s1").unwrap();
        let key = k.holder("d1");
        assert_eq!(key, "fleet/stinger/s1/cmd/holder/d1");
        assert_eq!(k.verb_of(&key), Ok(Verb::Holder));
        assert_eq!(k.holder_of(&key), Some("d1"));
        // The bare key is still the verb (refused for want of an id), but names no holder.
        assert_eq!(k.verb_of("fleet/stinger/s1/cmd/holder"), Ok(Verb::Holder));
        assert_eq!(k.holder_of("fleet/stinger/s1/cmd/holder"), None);
        assert_eq!(k.holder_of("fleet/stinger/s1/cmd/holder/d1/x"), None);
        assert_eq!(k.holder_of("fleet/stinger/s2/cmd/holder/d1"), None);
        assert_eq!(k.holder_of("fleet/stinger/s1/cmd/holderd1"), None);
        // Only `holder` takes a chunk after the verb.
        assert!(k.verb_of("fleet/stinger/s1/cmd/brace/d1").is_err());
    }

    #[test]
    fn keys_follow_the_interface_table() {
        let k = RobotKeys::new("fleet", "s1").unwrap();
        assert_eq!(k.status(), "fleet/stinger/s1/status");
        assert_eq!(k.telemetry(), "fleet/stinger/s1/telemetry");
        assert_eq!(k.events(), "fleet/stinger/s1/events");
        assert_eq!(k.cmd(Verb::Brace), "fleet/stinger/s1/cmd/brace");
        assert_eq!(k.config(), "fleet/stinger/s1/config");
        assert_eq!(k.workspace(), "fleet/stinger/s1/workspace");
        assert_eq!(k.liveliness(), "fleet/stinger/s1");
        assert_eq!(k.session("a1b2"), "fleet/stinger/s1/session/a1b2");
        assert_eq!(k.sessions(), "fleet/stinger/s1/session/*");
        assert_eq!(
            k.zid_of_session("fleet/stinger/s1/session/a1b2"),
            Some("a1b2")
        );
        assert_eq!(k.zid_of_session("fleet/stinger/s2/session/a1b2"), None);
        assert_eq!(k.zid_of_session("fleet/stinger/s1/session/x*"), None);
        assert_eq!(k.verb_of("fleet/stinger/s1/cmd/drill"), Ok(Verb::Drill));
        assert_eq!(k.verb_of("fleet/stinger/s1/cmd/dance"), Err("dance".into()));
    }

    #[test]
    fn wildcards_selectors_and_empty_chunks_are_refused() {
        for bad in ["", "*", "**", "a/b", "s1?x", "s;1", "a b", &"x".repeat(65)] {
            let err = validate_id(bad).unwrap_err();
            assert!(err.to_string().contains("robot id"), "{err}");
        }
        for bad in ["", "a//b", "/a", "a/*", "fleet/**", "a$"] {
            assert!(validate_namespace(bad).is_err(), "{bad}");
        }
        validate_namespace("site-3/level_2").unwrap();
        assert!(RobotKeys::new("fleet", "s*").is_err());
    }

    #[test]
    fn liveliness_key_gives_back_the_id() {
        let k = RobotKeys::new("mine/a", "s-2").unwrap();
        assert_eq!(
            id_from_liveliness("mine/a", &k.liveliness()),
            Some("s-2".into())
        );
        assert_eq!(id_from_liveliness("mine/b", &k.liveliness()), None);
        assert_eq!(
            id_from_liveliness("mine/a", "mine/a/stinger/s-2/status"),
            None
        );
    }
}
