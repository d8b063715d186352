//! `stingerctl fleet --secure`: the local fleet in secure mode (docs/security.md). The
//! certificates and configurations of `stingerctl certs` are made for every robot of the
//! campaign, this process's router as the hub (`router-hub`: it alone listens, on a free TLS
//! port on loopback), the campaign runner (`mission-campaign`: it commands as a mission does,
//! through the router, never with the router's own rights) and an observer
//! (`observer-viewer`, for a person watching); each process then runs with its subject's
//! `--zenoh-config`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use stinger_fleet::campaign::Campaign;

use stinger_secure::certs::{generate, CertsArgs};

/// The router's subject (the hub the robots and tools connect to).
pub const ROUTER: &str = "router-hub";
/// The campaign runner's subject.
pub const CAMPAIGN: &str = "mission-campaign";
/// An observer's subject, for a person watching the fleet.
pub const OBSERVER: &str = "observer-viewer";

/// Where secure mode writes its certificates.
#[derive(Debug, Clone, Default)]
pub struct SecureOptions {
    /// A directory to write and keep (refused if it holds a CA already); `None`: a temporary
    /// one, removed with the fleet.
    pub certs: Option<PathBuf>,
}

/// A local fleet's certificates and configurations; the directory is removed on drop unless
/// it was asked for.
#[derive(Debug)]
pub struct SecureFleetCerts {
    /// The directory `stingerctl certs` wrote.
    pub dir: PathBuf,
    /// The router's secure (QUIC) endpoint (every configuration connects to it).
    pub endpoint: String,
    /// True when the directory was given, and so stays.
    pub kept: bool,
}

impl SecureFleetCerts {
    /// Writes the certificates of `campaign`'s robots, the router, the campaign runner and an
    /// observer, the router listening on a free port of loopback.
    pub fn generate(campaign: &Campaign, options: &SecureOptions) -> Result<Self> {
        let endpoint =
            stinger_secure::secure_endpoint(&format!("127.0.0.1:{}", crate::free_port()?));
        let (out, kept) = match &options.certs {
            Some(dir) => (dir.clone(), true),
            None => (
                std::env::temp_dir().join(format!(
                    "stinger-fleet-certs-{}-{}",
                    std::process::id(),
                    crate::free_port()?
                )),
                false,
            ),
        };
        let robots = &campaign.robots;
        let written = generate(&CertsArgs {
            out: out.clone(),
            namespace: campaign.namespace.clone(),
            stingers: robots.stingers.clone(),
            stinger_count: None,
            deployers: robots.deployers.clone(),
            supports: robots.support.clone(),
            observers: vec!["viewer".into()],
            missions: vec!["campaign".into()],
            router: Some("hub".into()),
            listen: endpoint.clone(),
            connect: endpoint.clone(),
            sans: vec![],
            days: 2,
            // A given directory holding a CA is refused: its certificates may be in use.
            force: false,
            reuse: false,
            discard_ca_key: false,
        })
        .with_context(|| format!("secure mode: certificates in {}", out.display()))?;
        Ok(Self {
            dir: written.dir,
            endpoint,
            kept,
        })
    }

    /// The Zenoh configuration of subject `cn` (`stinger-s1`, [`CAMPAIGN`], ...).
    pub fn config(&self, cn: &str) -> PathBuf {
        self.dir.join(cn).join("zenoh.json5")
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for SecureFleetCerts {
    fn drop(&mut self) {
        if !self.kept {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}
