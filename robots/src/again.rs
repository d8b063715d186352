//! An act on a Stinger or its simulated world, asked again while nobody answers, and its
//! result as the model takes it: shared by the deployer's acts and its holder lines.

use stinger_client::ClientError;
use stinger_fleet::deployer::ActionResult;

/// How long an act on a Stinger or its world is asked again when nobody answered: a link down
/// for a moment (the router restarting, a robot reconnecting, a TLS link dropped under load:
/// docs/security.md "Why QUIC") is not a failed grip. Each act sets an absolute state (a
/// grip to a share, a place at a pose, a report of the grip as it is): sending it twice is
/// harmless.
const AGAIN_FOR: std::time::Duration = std::time::Duration::from_secs(10);

/// `act()`, asked again while it gets no reply at all, for up to [`AGAIN_FOR`].
pub(crate) async fn again_on_no_reply<T, F, Fut>(mut act: F) -> Result<T, ClientError>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, ClientError>>,
{
    let deadline = std::time::Instant::now() + AGAIN_FOR;
    loop {
        match act().await {
            // Nobody answered, or the Stinger's session token is not back yet after a reconnect.
            Err(ClientError::NoReply { key } | ClientError::Untrusted { key, .. })
                if std::time::Instant::now() < deadline =>
            {
                tracing::info!("no (trusted) reply on {key}; asking again");
                tokio::time::sleep(std::time::Duration::from_millis(250)).await;
            }
            other => return other,
        }
    }
}

pub(crate) fn done_or_failed(r: Result<(), ClientError>) -> ActionResult {
    match r {
        Ok(()) => ActionResult::Done,
        Err(e) => ActionResult::Failed(e.to_string()),
    }
}
