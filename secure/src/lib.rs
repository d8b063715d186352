//! `stinger-secure`: secure mode (`docs/security.md`): the fleet's subjects and roles, the access-control policy
//! every node enforces, the certificates, and the Zenoh configurations `stingerctl certs`
//! writes. Only Zenoh's own mechanisms: QUIC links with client certificates (mTLS), user/password
//! authentication (usrpwd), access-control lists by certificate common name.
//!
//! - [`acl`]: the fleet's access-control policy (pure: subjects in, Zenoh's `access_control`
//!   JSON out).
//! - [`pki`]: the fleet CA and one certificate per subject (`rcgen`).
//! - [`configs`]: one Zenoh configuration per subject (QUIC with mTLS, usrpwd, the policy, endpoints).
//! - [`certs`]: `stingerctl certs`, which writes all of it to a directory.

pub mod acl;
pub mod certs;
pub mod configs;
pub mod pki;

use stinger_proto::keys::{self, KeyError};

/// The link secure mode runs on: Zenoh's QUIC link, with the TLS settings (client certificates
/// required). Zenoh 1.10's TLS link drops under load (eclipse-zenoh/zenoh#2557, docs/security.md
/// "Why QUIC"); QUIC keeps its sending and receiving streams apart and does not.
pub const SECURE_LINK: &str = "quic";

/// The secure endpoint of `host_port` (`127.0.0.1:7447` gives `quic/127.0.0.1:7447`).
pub fn secure_endpoint(host_port: &str) -> String {
    format!("{SECURE_LINK}/{host_port}")
}

/// What a subject may do on the fleet's network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Role {
    /// A Stinger agent: publishes, answers and declares liveliness under
    /// `{ns}/stinger/{id}/**` (and its simulated world's `{ns}/sim/stinger/{id}/**`) only.
    Stinger,
    /// A deployment robot: its own `{ns}/deployer/{id}/**`; may call a Stinger's `cmd/holder/{id}`
    /// and the simulated world's keys.
    Deployer,
    /// A support robot: its own `{ns}/support/{id}/**`; may call a Stinger's `cmd/resupply`
    /// and the simulated world's `refill`.
    Support,
    /// Reads status, telemetry, events, config and workspace; commands nothing.
    Observer,
    /// An observer that may also command every robot (`cmd/**`).
    Mission,
    /// A Zenoh router between the others: trusted to forward what it enforced on its links.
    Router,
}

impl Role {
    /// Every role, in the order subjects are listed.
    pub const ALL: [Role; 6] = [
        Role::Stinger,
        Role::Deployer,
        Role::Support,
        Role::Observer,
        Role::Mission,
        Role::Router,
    ];

    /// The role's name: the first part of its subjects' common names.
    pub const fn name(self) -> &'static str {
        match self {
            Role::Stinger => "stinger",
            Role::Deployer => "deployer",
            Role::Support => "support",
            Role::Observer => "observer",
            Role::Mission => "mission",
            Role::Router => "router",
        }
    }

    /// True for the robots: they own keys and serve them (listening, in a fleet without a
    /// router).
    pub const fn is_robot(self) -> bool {
        matches!(self, Role::Stinger | Role::Deployer | Role::Support)
    }
}

/// One identity on the network: a role and a name (the robot id for robots).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Subject {
    /// What it may do.
    pub role: Role,
    /// The robot id, or the person's or tool's name.
    pub name: String,
}

impl Subject {
    /// A subject; the name must be a valid key chunk (robot ids go into keys).
    pub fn new(role: Role, name: &str) -> Result<Self, KeyError> {
        keys::validate_id(name)?;
        Ok(Self {
            role,
            name: name.to_string(),
        })
    }

    /// Its certificate's common name, its usrpwd user and its ACL subject id:
    /// `{role}-{name}` (`stinger-s1`, `observer-viewer`).
    pub fn common_name(&self) -> String {
        format!("{}-{}", self.role.name(), self.name)
    }
}
