//! What a Zenoh configuration exposes: the endpoints it listens on, whether those beyond
//! loopback authenticate who connects (usrpwd, or TLS with client certificates), and the
//! warnings a program logs when they do not. Also the safer default of the programs that serve
//! a robot: listen on loopback unless told otherwise.

use std::net::IpAddr;

use crate::ClientError;

/// Where a program serving a robot listens when neither its flags nor its Zenoh file say:
/// loopback only, on a port the system picks (local tools find it by scouting).
pub const LOOPBACK_LISTEN: &str = "tcp/127.0.0.1:0";

fn json(config: &zenoh::Config, key: &str) -> Option<serde_json::Value> {
    serde_json::from_str(&config.get_json(key).ok()?).ok()
}

/// The mode of a configuration (`peer` when unset).
fn mode(config: &zenoh::Config) -> String {
    json(config, "mode")
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| "peer".into())
}

/// The endpoints a configuration listens on, for its own mode.
pub fn listen_endpoints(config: &zenoh::Config) -> Vec<String> {
    let strings = |v: &serde_json::Value| -> Vec<String> {
        v.as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|e| e.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default()
    };
    match json(config, "listen/endpoints") {
        Some(v @ serde_json::Value::Array(_)) => strings(&v),
        // Mode-dependent: `{"router": [...], "peer": [...], "client": [...]}`.
        Some(serde_json::Value::Object(m)) => m.get(&mode(config)).map(strings).unwrap_or_default(),
        _ => Vec::new(),
    }
}

/// True when endpoint `endpoint` (`proto/host:port`, metadata after `?` or `#`) is on
/// loopback (127.0.0.0/8, `::1`, `localhost`). Unix sockets and the like count as local.
pub fn is_loopback(endpoint: &str) -> bool {
    let address = endpoint.split(['?', '#']).next().unwrap_or(endpoint);
    let Some((proto, address)) = address.split_once('/') else {
        return false;
    };
    if !matches!(proto, "tcp" | "tls" | "udp" | "quic" | "ws") {
        return true;
    }
    let host = address
        .rsplit_once(':')
        .map_or(address, |(host, _)| host)
        .trim_start_matches('[')
        .trim_end_matches(']');
    host.eq_ignore_ascii_case("localhost")
        || host.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// True when `endpoint`'s link encrypts: TLS, or QUIC (TLS 1.3 inside, secure mode's link).
fn encrypts(endpoint: &str) -> bool {
    endpoint.starts_with("tls/") || endpoint.starts_with("quic/")
}

/// True when connections on `endpoint` must authenticate: a usrpwd dictionary, or a TLS or
/// QUIC endpoint with client certificates required (`enable_mtls`, QUIC reads it there too).
pub fn authenticates(config: &zenoh::Config, endpoint: &str) -> bool {
    let dictionary = json(config, "transport/auth/usrpwd/dictionary_file")
        .is_some_and(|v| v.as_str().is_some_and(|s| !s.is_empty()));
    let mtls = json(config, "transport/link/tls/enable_mtls").is_some_and(|v| v == true);
    dictionary || (encrypts(endpoint) && mtls)
}

/// True when the configuration enforces access-control lists.
pub fn access_control(config: &zenoh::Config) -> bool {
    json(config, "access_control/enabled").is_some_and(|v| v == true)
}

/// One warning per endpoint listened on beyond loopback without authentication or without
/// encryption, and one when nothing checks who may do what.
pub fn warnings(config: &zenoh::Config) -> Vec<String> {
    let open: Vec<String> = listen_endpoints(config)
        .into_iter()
        .filter(|e| !is_loopback(e))
        .collect();
    let mut out = Vec::new();
    for e in &open {
        if !authenticates(config, e) {
            out.push(format!(
                "listening on {e} beyond loopback without authentication: anyone who reaches it \
                 can command and impersonate the robot (secure mode: docs/security.md)"
            ));
        } else if !encrypts(e) {
            out.push(format!(
                "listening on {e} beyond loopback without encryption: passwords are challenged, \
                 but traffic can be read and altered on the way (use quic/, docs/security.md)"
            ));
        }
    }
    if !open.is_empty() && !access_control(config) {
        out.push(
            "no access control (access_control.enabled): any session that connects may command \
             the robot and publish under its keys (docs/security.md)"
                .into(),
        );
    }
    out
}

/// Makes a configuration that names no listen endpoint (flags nor file) listen on loopback
/// only ([`LOOPBACK_LISTEN`]) instead of Zenoh's default (every interface). Returns true when
/// it did.
pub fn listen_on_loopback_by_default(config: &mut zenoh::Config) -> Result<bool, ClientError> {
    if mode(config) == "client" {
        // A client listens nowhere by default already.
        return Ok(false);
    }
    let default = zenoh::Config::default().get_json("listen/endpoints").ok();
    if config.get_json("listen/endpoints").ok() != default {
        return Ok(false);
    }
    config
        .insert_json5("listen/endpoints", &format!("[{LOOPBACK_LISTEN:?}]"))
        .map_err(|e| ClientError::Zenoh(format!("zenoh config listen/endpoints: {e}")))?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_endpoints_are_told_from_open_ones() {
        for e in [
            "tcp/127.0.0.1:7447",
            "tls/localhost:7447",
            "tcp/[::1]:7447",
            "tcp/127.0.0.2:1#iface=lo",
            "unixsock-stream/tmp/z.sock",
        ] {
            assert!(is_loopback(e), "{e}");
        }
        for e in [
            "tcp/0.0.0.0:7447",
            "tcp/[::]:0",
            "tls/10.0.0.2:7447",
            "tcp/robot-3:7447",
        ] {
            assert!(!is_loopback(e), "{e}");
        }
    }

    fn config(json5: &[(&str, &str)]) -> zenoh::Config {
        let mut c = zenoh::Config::default();
        for (k, v) in json5 {
            c.insert_json5(k, v).unwrap();
        }
        c
    }

    #[test]
    fn an_open_listener_without_authentication_is_warned_about_and_loopback_is_not() {
        let open = config(&[("listen/endpoints", r#"["tcp/0.0.0.0:7447"]"#)]);
        let w = warnings(&open);
        assert!(
            w.iter().any(|w| w.contains("without authentication")),
            "{w:?}"
        );
        assert!(w.iter().any(|w| w.contains("no access control")), "{w:?}");
        let local = config(&[("listen/endpoints", r#"["tcp/127.0.0.1:7447"]"#)]);
        assert!(warnings(&local).is_empty());
        let mtls = config(&[
            ("listen/endpoints", r#"["tls/0.0.0.0:7447"]"#),
            ("transport/link/tls/enable_mtls", "true"),
            ("access_control/enabled", "true"),
        ]);
        assert!(warnings(&mtls).is_empty(), "{:?}", warnings(&mtls));
        let quic = config(&[
            ("listen/endpoints", r#"["quic/0.0.0.0:7447"]"#),
            ("transport/link/tls/enable_mtls", "true"),
            ("access_control/enabled", "true"),
        ]);
        assert!(warnings(&quic).is_empty(), "{:?}", warnings(&quic));
        // Client certificates do not authenticate a plain TCP listener.
        let mixed = config(&[
            ("listen/endpoints", r#"["tcp/0.0.0.0:7447"]"#),
            ("transport/link/tls/enable_mtls", "true"),
            ("access_control/enabled", "true"),
        ]);
        assert!(warnings(&mixed)[0].contains("without authentication"));
    }

    #[test]
    fn no_listen_endpoint_becomes_loopback_and_a_given_one_stays() {
        let mut none = zenoh::Config::default();
        assert!(listen_on_loopback_by_default(&mut none).unwrap());
        assert_eq!(listen_endpoints(&none), vec![LOOPBACK_LISTEN.to_string()]);
        let mut given = config(&[("listen/endpoints", r#"["tcp/0.0.0.0:7447"]"#)]);
        assert!(!listen_on_loopback_by_default(&mut given).unwrap());
        assert_eq!(
            listen_endpoints(&given),
            vec!["tcp/0.0.0.0:7447".to_string()]
        );
    }
}
