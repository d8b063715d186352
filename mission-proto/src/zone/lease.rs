//! Zone leases (`docs/fleet.md`, "Zone leases"): a mobile robot drives only through the lane
//! zones it holds, and it holds a zone by a liveliness token of its own session,
//! `{ns}/{role}/{id}/lease/{zone}`. A token lives as long as its holder's session, so a robot
//! that dies lets its zones go by itself, and every robot that reconnects (a router restarted)
//! declares its tokens again. The model asks for zones and lets them go ([`LeaseRequest`]);
//! the shell does it on the network and answers ([`LeaseAnswer`]). No clock, no network here.

use serde::{Deserialize, Serialize};

/// What a robot's model asks its shell to do with its leases.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum LeaseRequest {
    /// Hold every one of `zones` (all or none), waiting up to `wait_s` of model time for
    /// those another robot holds; answered with `token`.
    Claim {
        /// The answer's token.
        token: u64,
        /// The zones (names, `zone-{i}`).
        zones: Vec<String>,
        /// The longest wait, model seconds.
        wait_s: f64,
    },
    /// Let these zones go (those not held are ignored).
    Release {
        /// The zones.
        zones: Vec<String>,
    },
}

/// The answer to a [`LeaseRequest::Claim`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeaseAnswer {
    /// The claim's token.
    pub token: u64,
    /// `Ok`: every zone is held; `Err`: none is (why, in words: who holds which, for how long
    /// it was waited).
    pub result: Result<(), String>,
}

/// The lease token of `zone` held by the robot whose liveliness token is `robot_token`
/// (`{ns}/{role}/{id}`).
pub fn lease_key(robot_token: &str, zone: &str) -> String {
    format!("{robot_token}/lease/{zone}")
}

/// Every lease token in namespace `ns` (any role, any robot, any zone).
pub fn every_lease(ns: &str) -> String {
    format!("{ns}/*/*/lease/*")
}

/// A lease token's holder (`{role}/{id}`) and zone, `None` for a key that is not one of
/// namespace `ns`.
pub fn parse_lease<'a>(ns: &str, key: &'a str) -> Option<(&'a str, &'a str)> {
    let rest = key.strip_prefix(ns)?.strip_prefix('/')?;
    let (holder, zone) = rest.split_once("/lease/")?;
    let ok = holder.split('/').count() == 2 && !zone.is_empty() && !zone.contains('/');
    ok.then_some((holder, zone))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lease_key_names_its_holder_and_zone_and_nothing_else_parses() {
        let key = lease_key("mine/a/deployer/d1", "zone-2");
        assert_eq!(key, "mine/a/deployer/d1/lease/zone-2");
        assert_eq!(parse_lease("mine/a", &key), Some(("deployer/d1", "zone-2")));
        assert_eq!(parse_lease("mine/b", &key), None, "another namespace");
        for other in [
            "mine/a/deployer/d1",
            "mine/a/deployer/d1/lease/",
            "mine/a/deployer/lease/zone-2",
            "mine/a/x/deployer/d1/lease/zone-2",
            "mine/a/deployer/d1/lease/zone-2/x",
        ] {
            assert_eq!(parse_lease("mine/a", other), None, "{other}");
        }
        assert_eq!(every_lease("mine/a"), "mine/a/*/*/lease/*");
    }
}
