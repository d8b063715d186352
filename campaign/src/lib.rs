//! `stinger-campaign`: a campaign over a fleet on Zenoh (`docs/fleet.md`, "The campaign file and
//! `stingerctl campaign` / `stingerctl fleet`"): several sites drilled by Stingers that
//! deployment robots place and support robots resupply. The per-site rules and the report are
//! `stinger-fleet`'s (pure); this crate is their Zenoh shell, and the local fleet's launch.
//!
//! Module map:
//! - [`runner`]: the campaign runner (one task per Stinger, the deployers as a pool).
//! - [`clock`]: campaign time (wall clock times the fleet's time scale).
//! - [`links`]: each Stinger's link: outages, the grace before it is lost, events received.
//! - [`peers`]: the deployment and support robots' goals, followed to their end.
//! - [`deadline`]: a goal's time-out on the robot's own clock (a slow machine is not a failure,
//!   a clock that stands still is).
//! - [`resend`]: every goal command under its own request id, sent again with it when its
//!   reply is lost with its link.
//! - [`launch`]: the fleet's processes (agents, deployment and support robots) on loopback.
//! - [`secure_launch`]: the same fleet in secure mode (`stingerctl fleet --secure`).
//! - [`mesh`]: the local fleet's routers, meshed (`stingerctl fleet --routers N`).
//! - [`local`]: a campaign file with its mine, and a whole simulated fleet started on this
//!   machine.
//! - [`svg`]: the timeline (robots against campaign time) as SVG.

pub mod clock;
pub mod deadline;
pub mod launch;
pub mod links;
pub mod local;
pub mod mesh;
pub mod peers;
pub mod resend;
pub mod runner;
pub mod secure_launch;
pub mod svg;

pub use local::{load, start_fleet, start_fleet_with_routers, LaunchOptions, LocalFleet};
pub use mesh::RouterMesh;
pub use runner::{run_campaign, RunOptions};
pub use secure_launch::{SecureFleetCerts, SecureOptions};

/// A port free on loopback for both TCP and UDP right now (the OS picks it; the sockets are
/// closed at once): plain endpoints are TCP, secure ones QUIC, which listens on UDP.
pub fn free_port() -> std::io::Result<u16> {
    let mut last = None;
    for _ in 0..64 {
        let port = std::net::TcpListener::bind("127.0.0.1:0")?
            .local_addr()?
            .port();
        match std::net::UdpSocket::bind(("127.0.0.1", port)) {
            Ok(_) => return Ok(port),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no free port on loopback")))
}
