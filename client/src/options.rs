//! [`ZenohOptions`]: how a client, a tool or an agent joins the Zenoh network.

use std::path::PathBuf;

use crate::ClientError;

/// The Zenoh role of a session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Talks to other peers directly (and to routers).
    #[default]
    Peer,
    /// Talks only through a router.
    Client,
    /// Routes for clients and peers.
    Router,
}

impl Mode {
    /// The name Zenoh's configuration uses.
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Peer => "peer",
            Mode::Client => "client",
            Mode::Router => "router",
        }
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "peer" => Ok(Mode::Peer),
            "client" => Ok(Mode::Client),
            "router" => Ok(Mode::Router),
            other => Err(format!(
                "mode {other:?} is not a Zenoh mode; allowed peer, client, router"
            )),
        }
    }
}

/// How to join the network. `Default` is a peer with Zenoh's own defaults (multicast scouting
/// on), which finds agents on the local network with no endpoint given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ZenohOptions {
    /// Peer, client or router.
    pub mode: Mode,
    /// Endpoints to listen on (`tcp/0.0.0.0:7447`).
    pub listen: Vec<String>,
    /// Endpoints to connect to (`tcp/10.0.0.2:7447`).
    pub connect: Vec<String>,
    /// A Zenoh json5 configuration file (secure mode, access control); the fields above override it.
    pub config_file: Option<PathBuf>,
    /// Turn multicast scouting and gossip off (tests, and networks with explicit endpoints).
    pub no_scouting: bool,
}

impl ZenohOptions {
    /// Options for a loopback test network: no scouting, the given endpoints.
    pub fn loopback(mode: Mode, listen: Vec<String>, connect: Vec<String>) -> Self {
        Self {
            mode,
            listen,
            connect,
            config_file: None,
            no_scouting: true,
        }
    }

    /// The Zenoh configuration these options describe.
    pub fn to_config(&self) -> Result<zenoh::Config, ClientError> {
        let mut config = match &self.config_file {
            Some(path) => zenoh::Config::from_file(path)
                .map_err(|e| ClientError::Zenoh(format!("zenoh config {}: {e}", path.display())))?,
            None => zenoh::Config::default(),
        };
        // A file that names its mode keeps it unless another mode is asked for: the default
        // (peer) must not turn a config file's client into a peer.
        let file_mode = self.config_file.is_some()
            && config
                .get_json("mode")
                .is_ok_and(|m| !matches!(m.trim(), "null" | ""));
        let mut set = |key: &str, value: String| {
            config
                .insert_json5(key, &value)
                .map_err(|e| ClientError::Zenoh(format!("zenoh config {key} = {value}: {e}")))
        };
        if !file_mode || self.mode != Mode::default() {
            set("mode", format!("{:?}", self.mode.name()))?;
        }
        let list = |v: &[String]| {
            let quoted: Vec<String> = v.iter().map(|e| format!("{e:?}")).collect();
            format!("[{}]", quoted.join(","))
        };
        if !self.listen.is_empty() {
            set("listen/endpoints", list(&self.listen))?;
        }
        if !self.connect.is_empty() {
            set("connect/endpoints", list(&self.connect))?;
        }
        if self.no_scouting {
            set("scouting/multicast/enabled", "false".into())?;
            set("scouting/gossip/enabled", "false".into())?;
        }
        Ok(config)
    }

    /// Opens a session with these options.
    pub async fn open(&self) -> Result<zenoh::Session, ClientError> {
        zenoh::open(self.to_config()?)
            .await
            .map_err(ClientError::zenoh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_config_files_mode_wins_over_the_default_but_not_over_another_mode() {
        let path = std::env::temp_dir().join(format!("stinger-mode-{}.json5", std::process::id()));
        std::fs::write(&path, r#"{ mode: "client" }"#).unwrap();
        let mode_of = |mode: Mode| {
            let options = ZenohOptions {
                mode,
                config_file: Some(path.clone()),
                ..ZenohOptions::default()
            };
            options.to_config().unwrap().get_json("mode").unwrap()
        };
        assert_eq!(mode_of(Mode::default()), r#""client""#);
        assert_eq!(mode_of(Mode::Router), r#""router""#);
        let none = ZenohOptions::default().to_config().unwrap();
        assert_eq!(none.get_json("mode").unwrap(), r#""peer""#);
        let _ = std::fs::remove_file(&path);
    }
}
