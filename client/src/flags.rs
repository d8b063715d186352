//! [`ZenohFlags`]: the Zenoh flags of every Stinger binary (`stinger-agent`, `stingerctl`), in
//! one place so their names, help and defaults cannot drift apart. Behind the `clap` feature.

use std::path::PathBuf;

use crate::options::{Mode, ZenohOptions};

/// How a program joins the Zenoh network, as command-line flags (`#[command(flatten)]`).
#[derive(clap::Args, Debug, Clone, PartialEq)]
pub struct ZenohFlags {
    /// Zenoh mode: peer, client or router (a --zenoh-config file's own mode wins over the
    /// default, peer).
    #[arg(long, default_value_t = Mode::default(), global = true)]
    pub mode: Mode,
    /// Endpoint to listen on (repeatable), e.g. tcp/0.0.0.0:7447. A robot's program given none
    /// (here or in --zenoh-config) listens on loopback only.
    #[arg(long, global = true)]
    pub listen: Vec<String>,
    /// Endpoint to connect to (repeatable), e.g. tcp/10.0.0.2:7447.
    #[arg(long, global = true)]
    pub connect: Vec<String>,
    /// A Zenoh json5 configuration file: secure mode (QUIC with client certificates, password,
    /// access control) is the subject's file from `stingerctl certs` (docs/security.md).
    #[arg(long, global = true)]
    pub zenoh_config: Option<PathBuf>,
    /// Turn off multicast scouting and gossip (use the explicit endpoints only).
    #[arg(long, global = true)]
    pub no_scouting: bool,
}

impl ZenohFlags {
    /// The options these flags describe.
    pub fn options(&self) -> ZenohOptions {
        ZenohOptions {
            mode: self.mode,
            listen: self.listen.clone(),
            connect: self.connect.clone(),
            config_file: self.zenoh_config.clone(),
            no_scouting: self.no_scouting,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        zenoh: ZenohFlags,
    }

    #[test]
    fn no_flags_are_the_default_options_and_flags_reach_them() {
        let none = Cli::try_parse_from(["t"]).unwrap().zenoh.options();
        assert_eq!(none, ZenohOptions::default());
        let some = Cli::try_parse_from([
            "t",
            "--mode",
            "client",
            "--connect",
            "tcp/127.0.0.1:1",
            "--connect",
            "tcp/127.0.0.1:2",
            "--no-scouting",
        ])
        .unwrap()
        .zenoh
        .options();
        assert_eq!(some.mode, Mode::Client);
        assert_eq!(some.connect.len(), 2);
        assert!(some.no_scouting);
        let e = Cli::try_parse_from(["t", "--mode", "mesh"]).err().unwrap();
        assert!(e.to_string().contains("mesh"), "{e}");
    }
}
