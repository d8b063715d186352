//! Secure-mode helpers: a fleet's certificates and Zenoh configurations in a temporary
//! directory (`stingerctl certs`' library), and agents and client sessions that use them.

use std::path::PathBuf;

use stinger_agent::config::AgentConfig;
use stinger_client::{Fleet, Mode, ZenohOptions};
use stinger_secure::certs::{generate, CertsArgs};

use crate::{agent_config, free_port};

/// The secure (QUIC) endpoint of `port` on loopback.
pub fn secure_loopback(port: u16) -> String {
    stinger_secure::secure_endpoint(&format!("127.0.0.1:{port}"))
}

/// A fleet's certificates and configurations, removed on drop.
pub struct SecureFleet {
    /// The directory `stingerctl certs` wrote.
    pub dir: PathBuf,
}

impl SecureFleet {
    /// Certificates for Stingers `stingers`, an observer `viewer`, a mission `ops`, deployers
    /// `d1` and `d2` and a support robot `p1`, in a fresh directory named after `tag`.
    pub fn generate(tag: &str, stingers: &[&str]) -> anyhow::Result<Self> {
        let dir = std::env::temp_dir().join(format!(
            "stinger-secure-{tag}-{}-{}",
            std::process::id(),
            free_port()
        ));
        let args = CertsArgs {
            out: dir.clone(),
            namespace: "fleet".into(),
            stingers: stingers.iter().map(|s| s.to_string()).collect(),
            stinger_count: None,
            deployers: vec!["d1".into(), "d2".into()],
            supports: vec!["p1".into()],
            observers: vec!["viewer".into()],
            missions: vec!["ops".into()],
            router: None,
            listen: "quic/127.0.0.1:7447".into(),
            connect: "quic/127.0.0.1:7447".into(),
            sans: vec![],
            days: 2,
            force: false,
            reuse: false,
            discard_ca_key: false,
        };
        let written = generate(&args)?;
        Ok(Self { dir: written.dir })
    }

    /// The Zenoh configuration of subject `cn` (`stinger-s1`, `observer-viewer`, ...).
    pub fn config(&self, cn: &str) -> PathBuf {
        self.dir.join(cn).join("zenoh.json5")
    }

    /// An agent `id` on the simulator, secure, listening on TLS `port`.
    pub fn agent_config(&self, id: &str, port: u16) -> AgentConfig {
        AgentConfig {
            listen: vec![secure_loopback(port)],
            zenoh_config: Some(self.config(&format!("stinger-{id}"))),
            ..agent_config(id, port, &[])
        }
    }

    /// Client options of subject `cn`, connecting to TLS `port`.
    pub fn options(&self, cn: &str, port: u16) -> ZenohOptions {
        ZenohOptions {
            mode: Mode::Client,
            listen: vec![],
            connect: vec![secure_loopback(port)],
            config_file: Some(self.config(cn)),
            no_scouting: true,
        }
    }

    /// A client session of subject `cn` on the fleet's namespace.
    pub async fn fleet(&self, cn: &str, port: u16) -> anyhow::Result<Fleet> {
        Ok(Fleet::connect(&self.options(cn, port), "fleet").await?)
    }
}

impl Drop for SecureFleet {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
