//! What every robot program shares around its node: its Zenoh session (loopback by default,
//! exposure warnings), the signals it ends on, and the runtime and exit codes of `main`.

use std::process::ExitCode;

use stinger_client::ZenohOptions;

/// Opens the session of a robot's program (`who` names it in warnings): listening on
/// loopback unless the flags or the Zenoh file name endpoints, and warning (log and stderr)
/// when it listens beyond loopback without authentication, encryption or access control
/// (`docs/security.md`), and reassembling no message past
/// [`stinger_client::limits::ROBOT_MAX_MESSAGE_BYTES`] unless the file sets its own cap. Every program that serves a robot's keys (the agent, the deployment
/// and support robots) opens its session here.
pub async fn open_robot_session(
    options: &ZenohOptions,
    who: &str,
) -> anyhow::Result<zenoh::Session> {
    let mut config = options.to_config().map_err(|e| anyhow::anyhow!("{e}"))?;
    if stinger_client::exposure::listen_on_loopback_by_default(&mut config)? {
        tracing::info!(
            "listening on {} (loopback only; --listen to be reached from elsewhere)",
            stinger_client::exposure::LOOPBACK_LISTEN
        );
    }
    stinger_client::limits::cap_message_size(
        &mut config,
        stinger_client::limits::ROBOT_MAX_MESSAGE_BYTES,
    )?;
    for warning in stinger_client::exposure::warnings(&config) {
        tracing::warn!("{warning}");
        eprintln!("{who}: warning: {warning}");
    }
    zenoh::open(config)
        .await
        .map_err(|e| anyhow::anyhow!("zenoh session: {e}"))
}

/// Waits for SIGINT or SIGTERM; says which (every robot program ends on these).
pub async fn signalled() -> &'static str {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => tokio::select! {
                _ = tokio::signal::ctrl_c() => "SIGINT",
                _ = term.recv() => "SIGTERM",
            },
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
                "SIGINT"
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
        "SIGINT"
    }
}

/// Runs a robot program's body: logging to stderr by `RUST_LOG`, a multi-thread runtime (Zenoh
/// needs one), exit 0 when the body ends well, 2 with the error when not.
pub fn run_program<F, Fut>(body: F) -> ExitCode
where
    F: FnOnce() -> Fut,
    Fut: std::future::Future<Output = anyhow::Result<()>>,
{
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            return ExitCode::from(2);
        }
    };
    match runtime.block_on(body()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
