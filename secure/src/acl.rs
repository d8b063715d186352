//! The fleet's access-control policy, as Zenoh's `access_control` section. Every node of the
//! fleet enforces the same policy on its links (Zenoh checks a message where it crosses a
//! link: `ingress` from the subject on the other side, `egress` to it), so a forgery is
//! dropped at its first hop, whatever the topology.
//!
//! The policy is about who may *say* what (ingress); what may be *told* to any authenticated
//! fleet member (egress) is everything in the namespace, since observers read all of it.
//!
//! | subject | may send |
//! | --- | --- |
//! | everyone | subscriptions, liveliness queries and subscriptions in `{ns}`; queries on the read keys (`status`, `telemetry`, `events` and its history, `config`, `workspace`) of every robot; an events subscriber's detection token |
//! | `mission-*` | also queries on every robot's `cmd/**`, zone orders (`{ns}/zone/*/*`), and a simulated gate's trips (`{ns}/gate/*/trip`: it may run a gate, which sends zone orders, and trip one) |
//! | `deployer-{id}` | also queries on `{ns}/stinger/*/cmd/holder/{id}` (its own name only) and `{ns}/sim/stinger/*/**`; publications, queryables, replies and tokens under `{ns}/deployer/{id}` |
//! | `support-{id}` | also queries on `{ns}/stinger/*/cmd/resupply` and `{ns}/sim/stinger/*/refill`; the same under `{ns}/support/{id}` |
//! | `stinger-{id}` | publications, queryables, replies and tokens under `{ns}/stinger/{id}` and `{ns}/sim/stinger/{id}` |
//! | every robot | also a queryable and replies on `{ns}/zone/*/*` (it answers zone orders; the client counts an answer only from the session the robot's liveliness token names) and on `{ns}/zone/fences`, and queries there (a robot starting learns the zones stopped before it) |
//! | `router-*` | everything (it enforced the policy on the links it forwards from) |
//!
//! Subjects are matched by certificate common name; people's and tools' subjects (observer,
//! mission) also by usrpwd user name, so a stolen certificate needs its own password too.
//! Robots' and routers' subjects are matched by common name alone: they listen, and a
//! listener's side of a link carries no user name.

use serde_json::{json, Value};

use super::{Role, Subject};

/// Every message kind Zenoh's access control knows.
const ALL_MESSAGES: [&str; 9] = [
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "reply",
    "declare_queryable",
    "liveliness_token",
    "liveliness_query",
    "declare_liveliness_subscriber",
];

/// What a robot does under its own keys.
const OWNER_MESSAGES: [&str; 5] = [
    "put",
    "delete",
    "declare_queryable",
    "reply",
    "liveliness_token",
];

/// The robots' key roots under a namespace.
const ROBOT_ROOTS: [&str; 3] = ["stinger", "deployer", "support"];

/// The keys a robot reads from (`{ns}/{root}/*/{leaf}`).
const READ_LEAVES: [&str; 5] = ["status", "telemetry", "events", "config", "workspace"];

fn rule(id: &str, messages: &[&str], flows: &[&str], key_exprs: Vec<String>) -> Value {
    json!({
        "id": id,
        "messages": messages,
        "flows": flows,
        "permission": "allow",
        "key_exprs": key_exprs,
    })
}

/// The keys owned by robot `root/id`: its token, everything below it, and zenoh-ext's
/// `@adv` keys of its advanced publishers (a `**` does not cross an `@` chunk).
fn owned(ns: &str, root: &str, id: &str) -> Vec<String> {
    vec![
        format!("{ns}/{root}/{id}"),
        format!("{ns}/{root}/{id}/**"),
        format!("{ns}/{root}/{id}/*/@adv/**"),
    ]
}

/// The rule id of what subject `s` may send under its own keys.
fn own_rule_id(s: &Subject) -> String {
    format!("own-{}", s.common_name())
}

/// The rule id of what deployment robot `s` may ask of the Stinger it holds.
fn hand_over_rule_id(s: &Subject) -> String {
    format!("hand-over-{}", s.common_name())
}

/// What deployment robot `id` may ask of a Stinger: its holder reports in its own name only
/// (`cmd/holder/{id}`, so one deployer's certificate cannot answer a hand-over in another's
/// name), and the simulated world's acts (simulation only: a real arm is its own).
fn hand_over_keys(ns: &str, id: &str) -> Vec<String> {
    vec![
        format!("{ns}/stinger/*/cmd/holder/{id}"),
        format!("{ns}/sim/stinger/*/**"),
    ]
}

/// The rules (each with its id) that a subject of `role` named `name` gets.
fn rules_of(s: &Subject) -> Vec<&'static str> {
    let mut ids = vec!["receive", "read", "read-query", "events-subscriber"];
    match s.role {
        Role::Mission => ids.extend(["command", "zone-order", "gate"]),
        // Its own `hand-over-{cn}` rule (added with its keys): a holder reports in its own name.
        Role::Deployer => {}
        Role::Support => ids.push("resupply"),
        Role::Router => return vec!["router"],
        Role::Stinger | Role::Observer => {}
    }
    if s.role.is_robot() {
        ids.extend(["zone-answer", "zone-learn"]);
    }
    ids
}

/// The `access_control` section for namespace `ns` and the fleet's `subjects`.
pub fn access_control(ns: &str, subjects: &[Subject]) -> Value {
    let mut rules = role_rules(ns);
    let mut policies = Vec::new();
    let mut subject_list = Vec::new();
    for s in subjects {
        let cn = s.common_name();
        let mut ids: Vec<String> = rules_of(s).into_iter().map(String::from).collect();
        if s.role.is_robot() {
            let root = s.role.name();
            let mut keys = owned(ns, root, &s.name);
            if s.role == Role::Stinger {
                keys.extend(owned(ns, "sim/stinger", &s.name));
            }
            rules.push(rule(&own_rule_id(s), &OWNER_MESSAGES, &["ingress"], keys));
            ids.push(own_rule_id(s));
        }
        if s.role == Role::Deployer {
            rules.push(rule(
                &hand_over_rule_id(s),
                &["query"],
                &["ingress"],
                hand_over_keys(ns, &s.name),
            ));
            ids.push(hand_over_rule_id(s));
        }
        subject_list.push(if matches!(s.role, Role::Observer | Role::Mission) {
            json!({"id": cn, "cert_common_names": [cn], "usernames": [cn]})
        } else {
            json!({"id": cn, "cert_common_names": [cn]})
        });
        policies.push(json!({"id": format!("policy-{cn}"), "rules": ids, "subjects": [cn]}));
    }
    json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subject_list,
        "policies": policies,
    })
}

/// The rules every role's policy picks from (each subject's own rules are added with it).
fn role_rules(ns: &str) -> Vec<Value> {
    vec![
        rule(
            "receive",
            &ALL_MESSAGES,
            &["egress"],
            vec![format!("{ns}/**"), format!("{ns}/*/*/*/@adv/**")],
        ),
        rule(
            "read",
            &[
                "declare_subscriber",
                "declare_liveliness_subscriber",
                "liveliness_query",
            ],
            &["ingress"],
            vec![format!("{ns}/**"), format!("{ns}/*/*/*/@adv/**")],
        ),
        rule(
            "read-query",
            &["query"],
            &["ingress"],
            ROBOT_ROOTS
                .iter()
                .flat_map(|root| {
                    READ_LEAVES
                        .iter()
                        .map(move |leaf| format!("{ns}/{root}/*/{leaf}"))
                        .chain([format!("{ns}/{root}/*/events/@adv/**")])
                })
                .collect(),
        ),
        rule(
            "events-subscriber",
            &["liveliness_token"],
            &["ingress"],
            vec![format!("{ns}/*/*/*/@adv/sub/**")],
        ),
        rule(
            "command",
            &["query"],
            &["ingress"],
            ROBOT_ROOTS
                .iter()
                .map(|root| format!("{ns}/{root}/*/cmd/**"))
                .collect(),
        ),
        rule(
            "resupply",
            &["query"],
            &["ingress"],
            vec![
                format!("{ns}/stinger/*/cmd/resupply"),
                format!("{ns}/sim/stinger/*/refill"),
            ],
        ),
        rule(
            "zone-order",
            &["query"],
            &["ingress"],
            vec![format!("{ns}/zone/*/*")],
        ),
        rule(
            "zone-answer",
            &["declare_queryable", "reply"],
            &["ingress"],
            vec![format!("{ns}/zone/*/*"), format!("{ns}/zone/fences")],
        ),
        // A simulated gate runs on a mission's session (its stops are zone orders), and only
        // a mission may break its beam.
        rule(
            "gate",
            &["declare_queryable", "reply", "query"],
            &["ingress"],
            vec![format!("{ns}/gate/*/trip")],
        ),
        // A robot starting asks the others for the zones stopped before it started.
        rule(
            "zone-learn",
            &["query"],
            &["ingress"],
            vec![format!("{ns}/zone/fences")],
        ),
        rule(
            "router",
            &ALL_MESSAGES,
            &["ingress", "egress"],
            vec!["**".into(), "**/@adv/**".into()],
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn subjects() -> Vec<Subject> {
        vec![
            Subject::new(Role::Stinger, "s1").unwrap(),
            Subject::new(Role::Deployer, "d1").unwrap(),
            Subject::new(Role::Observer, "viewer").unwrap(),
        ]
    }

    fn rule_keys(acl: &Value, id: &str) -> Vec<String> {
        acl["rules"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["id"] == id)
            .map(|r| serde_json::from_value(r["key_exprs"].clone()).unwrap())
            .unwrap_or_default()
    }

    /// The rule ids of subject `cn`'s policy.
    fn policy_rules(acl: &Value, cn: &str) -> Vec<String> {
        let p = acl["policies"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["subjects"][0] == cn)
            .unwrap();
        serde_json::from_value(p["rules"].clone()).unwrap()
    }

    #[test]
    fn a_robot_owns_its_keys_only_and_an_observer_owns_none() {
        let acl = access_control("fleet", &subjects());
        let s1 = rule_keys(&acl, "own-stinger-s1");
        assert!(s1.contains(&"fleet/stinger/s1/**".to_string()), "{s1:?}");
        assert!(
            s1.contains(&"fleet/sim/stinger/s1/**".to_string()),
            "{s1:?}"
        );
        assert!(s1.iter().all(|k| k.contains("/s1")), "{s1:?}");
        let d1 = rule_keys(&acl, "own-deployer-d1");
        assert!(
            d1.iter().all(|k| k.starts_with("fleet/deployer/d1")),
            "{d1:?}"
        );
        assert!(rule_keys(&acl, "own-observer-viewer").is_empty());
        let policy = |cn: &str| policy_rules(&acl, cn);
        assert!(!policy("observer-viewer").contains(&"command".to_string()));
        assert!(policy("deployer-d1").contains(&"hand-over-deployer-d1".to_string()));
        assert!(!policy("deployer-d1").contains(&"command".to_string()));
        // Nobody but a mission subject may query commands beyond the hand-over verbs.
        assert!(rule_keys(&acl, "read-query")
            .iter()
            .all(|k| !k.contains("cmd")));
    }

    #[test]
    fn a_deployer_reports_a_grip_in_its_own_name_only() {
        let mut all = subjects();
        all.push(Subject::new(Role::Deployer, "d2").unwrap());
        let acl = access_control("fleet", &all);
        let d1 = rule_keys(&acl, "hand-over-deployer-d1");
        assert!(
            d1.contains(&"fleet/stinger/*/cmd/holder/d1".to_string()),
            "{d1:?}"
        );
        let d2 = rule_keys(&acl, "hand-over-deployer-d2");
        assert!(
            d2.contains(&"fleet/stinger/*/cmd/holder/d2".to_string()),
            "{d2:?}"
        );
        // No key any deployer may send a holder report on in another's name, nor the bare one.
        let holder_keys: Vec<String> = acl["rules"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|r| serde_json::from_value::<Vec<String>>(r["key_exprs"].clone()).unwrap())
            .filter(|k| {
                k.starts_with("fleet/stinger/")
                    && (k.contains("/cmd/holder") || k.ends_with("cmd/**"))
            })
            .collect();
        for k in &holder_keys {
            assert!(
                k.ends_with("/holder/d1")
                    || k.ends_with("/holder/d2")
                    || k == "fleet/stinger/*/cmd/**",
                "{k}"
            );
        }
        // The mission's `cmd/**` is a mission subject's, never a deployer's.
        let policy = |cn: &str| policy_rules(&acl, cn);
        let d2_rules = policy("deployer-d2");
        assert!(!d2_rules.contains(&"hand-over-deployer-d1".to_string()));
        assert!(!d2_rules.contains(&"command".to_string()));
    }

    #[test]
    fn only_a_mission_orders_a_zone_stop_and_every_robot_answers_one() {
        let mut subjects = subjects();
        subjects.push(Subject::new(Role::Mission, "boss").unwrap());
        let acl = access_control("fleet", &subjects);
        assert_eq!(rule_keys(&acl, "zone-order"), ["fleet/zone/*/*"]);
        assert_eq!(
            rule_keys(&acl, "zone-answer"),
            ["fleet/zone/*/*", "fleet/zone/fences"]
        );
        assert_eq!(rule_keys(&acl, "zone-learn"), ["fleet/zone/fences"]);
        let rules = |cn: &str| policy_rules(&acl, cn);
        for cn in ["stinger-s1", "deployer-d1"] {
            let r = rules(cn);
            assert!(r.contains(&"zone-answer".to_string()), "{cn}: {r:?}");
            assert!(!r.contains(&"zone-order".to_string()), "{cn}: {r:?}");
        }
        assert!(rules("mission-boss").contains(&"zone-order".to_string()));
        assert!(!rules("mission-boss").contains(&"zone-answer".to_string()));
        let viewer = rules("observer-viewer");
        assert!(!viewer.iter().any(|r| r.starts_with("zone-")), "{viewer:?}");
        // A gate runs on a mission's session and only a mission trips it.
        assert_eq!(rule_keys(&acl, "gate"), ["fleet/gate/*/trip"]);
        assert!(rules("mission-boss").contains(&"gate".to_string()));
        for cn in ["stinger-s1", "deployer-d1", "observer-viewer"] {
            assert!(!rules(cn).contains(&"gate".to_string()), "{cn}");
        }
    }

    #[test]
    fn people_are_matched_by_certificate_and_password_robots_by_certificate() {
        let acl = access_control("fleet", &subjects());
        let subject = |cn: &str| {
            acl["subjects"]
                .as_array()
                .unwrap()
                .iter()
                .find(|s| s["id"] == cn)
                .unwrap()
                .clone()
        };
        assert_eq!(
            subject("observer-viewer")["usernames"][0],
            "observer-viewer"
        );
        assert!(subject("stinger-s1").get("usernames").is_none());
        assert_eq!(acl["default_permission"], "deny");
    }
}
