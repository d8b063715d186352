//! One Zenoh configuration per subject, for `--zenoh-config`: QUIC (TLS 1.3) with the fleet CA and the
//! subject's certificate (client certificates required), its usrpwd credentials (and the
//! dictionary, for the nodes that listen), the fleet's access-control policy, no multicast
//! scouting or gossip (Zenoh does not enforce access control on multicast), and endpoints:
//! robots (or the router, when there is one) listen, the others connect. Flags given to a
//! program (`--listen`, `--connect`, `--mode`) override these endpoints.

use std::path::Path;

use serde_json::{json, Value};

use super::{Role, Subject};

/// Where a subject's files are.
pub struct Files<'a> {
    /// The fleet CA certificate.
    pub ca_cert: &'a Path,
    /// The subject's certificate.
    pub cert: &'a Path,
    /// The subject's private key.
    pub key: &'a Path,
    /// The usrpwd dictionary (`user:password` lines) the listening nodes check against.
    pub passwords: &'a Path,
}

/// How the fleet's nodes reach each other.
#[derive(Debug, Clone)]
pub struct Topology {
    /// What the listening nodes listen on (`quic/127.0.0.1:7447`).
    pub listen: String,
    /// What the others connect to.
    pub connect: String,
    /// True when a router is the hub: robots connect to it too and nobody else listens.
    pub router: bool,
}

fn path(p: &Path) -> String {
    p.display().to_string()
}

/// The Zenoh configuration of `subject` with password `password` and policy `acl`.
pub fn zenoh_config(
    subject: &Subject,
    password: &str,
    files: &Files<'_>,
    topology: &Topology,
    acl: &Value,
) -> Value {
    let listens = if topology.router {
        subject.role == Role::Router
    } else {
        subject.role.is_robot()
    };
    // Behind a router everyone else is its client: Zenoh's router does not forward between
    // two peers (peers are meant to reach each other), so a peer robot would hear no other.
    let mode = match subject.role {
        Role::Router => "router",
        r if r.is_robot() && !topology.router => "peer",
        _ => "client",
    };
    let mut usrpwd = json!({"user": subject.common_name(), "password": password});
    if listens {
        usrpwd["dictionary_file"] = json!(path(files.passwords));
    }
    let listen: Vec<&str> = if listens {
        vec![topology.listen.as_str()]
    } else {
        vec![]
    };
    let connect: Vec<&str> = if listens {
        vec![]
    } else {
        vec![topology.connect.as_str()]
    };
    json!({
        "mode": mode,
        "listen": {"endpoints": listen},
        "connect": {"endpoints": connect},
        "scouting": {
            "multicast": {"enabled": false},
            "gossip": {"enabled": false},
        },
        "transport": {
            "link": {
                // Only the secure link: a plain tcp/ endpoint given by mistake carries no
                // certificate, so access control would match no subject and deny all. QUIC
                // takes its certificates from the `tls` settings.
                "protocols": [super::SECURE_LINK],
                "tls": {
                    "root_ca_certificate": path(files.ca_cert),
                    "listen_certificate": path(files.cert),
                    "listen_private_key": path(files.key),
                    "connect_certificate": path(files.cert),
                    "connect_private_key": path(files.key),
                    "enable_mtls": true,
                    "verify_name_on_connect": true,
                    "close_link_on_expiration": true,
                },
            },
            "auth": {"usrpwd": usrpwd},
        },
        "access_control": acl,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_listen_people_connect_and_only_listeners_hold_the_dictionary() {
        let files = Files {
            ca_cert: Path::new("/c/ca.pem"),
            cert: Path::new("/c/x/cert.pem"),
            key: Path::new("/c/x/key.pem"),
            passwords: Path::new("/c/passwords.txt"),
        };
        let topology = Topology {
            listen: "quic/127.0.0.1:7447".into(),
            connect: "quic/127.0.0.1:7447".into(),
            router: false,
        };
        let acl = json!({"enabled": true});
        let robot = Subject::new(Role::Stinger, "s1").unwrap();
        let c = zenoh_config(&robot, "pw", &files, &topology, &acl);
        assert_eq!(c["mode"], "peer");
        assert_eq!(c["listen"]["endpoints"][0], "quic/127.0.0.1:7447");
        assert_eq!(
            c["transport"]["auth"]["usrpwd"]["dictionary_file"],
            "/c/passwords.txt"
        );
        let person = Subject::new(Role::Observer, "viewer").unwrap();
        let c = zenoh_config(&person, "pw", &files, &topology, &acl);
        assert_eq!(c["mode"], "client");
        assert_eq!(c["connect"]["endpoints"][0], "quic/127.0.0.1:7447");
        assert!(c["transport"]["auth"]["usrpwd"]
            .get("dictionary_file")
            .is_none());
        assert_eq!(c["transport"]["auth"]["usrpwd"]["user"], "observer-viewer");
        // Behind a router the robots connect too.
        let routed = Topology {
            router: true,
            ..topology
        };
        let c = zenoh_config(&robot, "pw", &files, &routed, &acl);
        assert_eq!(c["mode"], "client");
        assert_eq!(c["connect"]["endpoints"][0], "quic/127.0.0.1:7447");
        assert!(c["listen"]["endpoints"].as_array().unwrap().is_empty());
    }
}
