//! The Stinger's braced token (`stinger_proto::zone::braced`): while its legs may be out at a
//! known station the agent holds `{ns}/stinger/{id}/braced/{mm}`, so every mobile robot
//! refuses to drive past it. The token follows the status (a new station, legs in) within one
//! [`PERIOD`].

use std::time::Duration;

use stinger_proto::keys::RobotKeys;
use stinger_proto::wire::StatusReport;
use stinger_proto::zone::braced::{blocking_at, braced_key, station_mm};
use tokio::sync::watch;
use tokio::task::JoinHandle;
use zenoh::liveliness::LivelinessToken;

/// How often the status is read for the token: far inside the time a deployment robot
/// takes to set a Stinger down and let go.
const PERIOD: Duration = Duration::from_millis(50);

/// Keeps the braced token of the robot of `keys` in step with its `status` until aborted
/// (the token goes with the task, or with the session).
pub fn spawn(
    session: zenoh::Session,
    keys: &RobotKeys,
    mut status: watch::Receiver<StatusReport>,
) -> JoinHandle<()> {
    let robot_token = keys.liveliness();
    tokio::spawn(async move {
        let mut held: Option<(i64, LivelinessToken)> = None;
        let mut tick = tokio::time::interval(PERIOD);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            tick.tick().await;
            if status.has_changed().is_err() {
                // The control loop is gone: the token stays until the session closes (the
                // body is where it was).
                std::future::pending::<()>().await;
            }
            let at = {
                let s = status.borrow_and_update();
                blocking_at(s.phase, s.station_m)
            };
            let want = at.map(|m| (station_mm(m), m));
            if held.as_ref().map(|h| h.0) == want.map(|w| w.0) {
                continue;
            }
            // Declared before the old one goes, so the lane is never shown free between.
            let new = match want {
                Some((mm, m)) => {
                    let key = braced_key(&robot_token, m);
                    match session.liveliness().declare_token(key.as_str()).await {
                        Ok(t) => Some((mm, t)),
                        Err(e) => {
                            tracing::warn!("braced token {key}: {e}; tried again");
                            continue;
                        }
                    }
                }
                None => None,
            };
            if let Some((_, old)) = std::mem::replace(&mut held, new) {
                let _ = old.undeclare().await;
            }
        }
    })
}
