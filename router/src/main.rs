//! `stinger-router`: Zenoh's own router runtime (the one `zenohd` runs) with Zenoh's REST plugin
//! linked in statically, at the workspace's Zenoh version and feature set. Nothing of the routing
//! is written here: this file only reads the flags into a Zenoh configuration, declares the
//! plugin and starts the runtime. The fleet's containers use it (`deploy/`); on a host it is a
//! `zenohd` that needs no plugin library beside it.

use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;
use stinger_client::{Mode, ZenohFlags};
use zenoh::internal::plugins::PluginsManager;
use zenoh::internal::runtime::RuntimeBuilder;

/// The fleet's Zenoh router, with the REST plugin (`GET /KEY?params` as a Zenoh get, JSON out).
///
/// Listens on tcp/0.0.0.0:7447 unless told otherwise; multicast scouting is off (robots name the
/// router in `--connect`, as containers must). The REST plugin has no authentication of its own:
/// in a mine bind it to loopback (`--rest-http-port 127.0.0.1:8000`) or turn it off (`none`);
/// docs/security.md says where it is safe.
#[derive(Parser, Debug)]
#[command(name = "stinger-router", version, about, long_about = None)]
struct Args {
    /// The REST plugin's HTTP socket: a port (all interfaces), ADDRESS:PORT, or `none`.
    #[arg(long, default_value = "8000")]
    rest_http_port: String,
    /// Reply to multicast scouting (off by default: it does not cross container networks).
    #[arg(long)]
    multicast_scouting: bool,
    /// How this router joins the network: its listeners, other routers, a secure config.
    #[command(flatten)]
    zenoh: ZenohFlags,
}

/// Where a router listens when neither a flag nor its config file says.
const DEFAULT_LISTEN: &str = "tcp/0.0.0.0:7447";

fn config(args: &Args) -> Result<zenoh::Config> {
    let mut options = args.zenoh.options();
    // `--mode` belongs to the shared flags; a router is a router.
    options.mode = Mode::Router;
    let mut config = options.to_config().map_err(|e| anyhow::anyhow!("{e}"))?;
    if stinger_client::exposure::listen_endpoints(&config).is_empty() {
        config
            .insert_json5("listen/endpoints", &format!("[{DEFAULT_LISTEN:?}]"))
            .map_err(|e| anyhow::anyhow!("listen/endpoints: {e}"))?;
    }
    stinger_client::limits::cap_message_size(
        &mut config,
        stinger_client::limits::ROUTER_MAX_MESSAGE_BYTES,
    )?;
    let multicast = if args.multicast_scouting {
        "true"
    } else {
        "false"
    };
    config
        .insert_json5("scouting/multicast/enabled", multicast)
        .map_err(|e| anyhow::anyhow!("scouting/multicast/enabled: {e}"))?;
    if !args.rest_http_port.eq_ignore_ascii_case("none") {
        let port = &args.rest_http_port;
        let valid = port.parse::<u16>().is_ok() || port.parse::<std::net::SocketAddr>().is_ok();
        if !valid {
            anyhow::bail!(
                "--rest-http-port {port:?}: allowed a port (1-65535), ADDRESS:PORT or none"
            );
        }
        config
            .insert_json5("plugins/rest/http_port", &format!("{port:?}"))
            .map_err(|e| anyhow::anyhow!("plugins/rest/http_port: {e}"))?;
        config
            .insert_json5("plugins/rest/__required__", "true")
            .map_err(|e| anyhow::anyhow!("plugins/rest/__required__: {e}"))?;
    }
    Ok(config)
}

async fn run(args: Args) -> Result<()> {
    let config = config(&args)?;
    let rest = !args.rest_http_port.eq_ignore_ascii_case("none");
    let mut plugins = PluginsManager::static_plugins_only();
    if rest {
        plugins.declare_static_plugin::<zenoh_plugin_rest::RestPlugin, &str>("rest", true);
    }
    for warning in stinger_client::exposure::warnings(&config) {
        tracing::warn!("{warning}");
        eprintln!("stinger-router: warning: {warning}");
    }
    let mut runtime = RuntimeBuilder::new(config)
        .plugins_manager(plugins)
        .build()
        .await
        .map_err(|e| anyhow::anyhow!("zenoh router runtime: {e}"))?;
    runtime
        .start()
        .await
        .map_err(|e| anyhow::anyhow!("zenoh router start: {e}"))?;
    tracing::info!(
        zid = %runtime.zid(),
        rest = %if rest { args.rest_http_port.as_str() } else { "off" },
        "router up"
    );
    eprintln!(
        "stinger-router {}: up (REST {})",
        runtime.zid(),
        if rest {
            args.rest_http_port.as_str()
        } else {
            "off"
        }
    );
    wait_for_signal().await;
    eprintln!("stinger-router: stopping");
    runtime
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("zenoh router close: {e}"))?;
    Ok(())
}

/// SIGINT or SIGTERM (what `docker stop` sends) ends the router cleanly.
async fn wait_for_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        if let Ok(mut term) = signal(SignalKind::terminate()) {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {},
                _ = term.recv() => {},
            }
            return;
        }
    }
    let _ = tokio::signal::ctrl_c().await;
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let args = Args::parse();
    let result = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("tokio runtime")
        .and_then(|rt| rt.block_on(run(args)));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("stinger-router: {e:#}");
            ExitCode::from(2)
        }
    }
}
