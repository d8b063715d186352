//! The Zenoh shell around the control loop: thin, and never in the loop's way.
//!
//! - [`control`]: the control loop on its own thread at a fixed rate; its `holder` part binds
//!   the robot's one holder (`cmd/holder/{id}`, stale after `HOLDER_STALE_AFTER_S`).
//! - [`queries`]: status, config, workspace, events and command queryables.
//! - [`report`]: controller view to wire messages (pure; `stinger_control::report`).
//!
//! The publishers, the shared queryables and the lifecycle ([`Declared`]) are `stinger-node`'s,
//! the same for every robot of the fleet.
//!
//! [`Agent::start`] declares everything, the liveliness token last (so a client that sees the
//! token finds the queryables), and [`Agent::shutdown`] undoes it in reverse: stop drilling and
//! hold the brace, publish the last status and events, undeclare, close the session.

pub mod control;
pub mod queries;
pub use stinger_control::report;

use std::sync::mpsc as std_mpsc;

use stinger_proto::fleet::SimKeys;
use stinger_proto::keys::RobotKeys;
use stinger_proto::wire::{ConfigReport, LinkHealth, StatusReport, WIRE_VERSION};
use stinger_proto::SensorFrame;
use tokio::sync::{mpsc, watch};

use crate::config::AgentConfig;
use control::{ControlLoop, LoopParams, Outputs, Request};
use stinger_control::backend::Backend;
use stinger_control::controller::Controller;
pub use stinger_node::{publish, Declared, ServiceError};

/// Telemetry samples queued for the publisher before new ones are dropped.
const TELEMETRY_QUEUE: usize = 64;

/// A running agent.
pub struct Agent {
    keys: RobotKeys,
    session: zenoh::Session,
    requests: std_mpsc::Sender<Request>,
    control: Option<std::thread::JoinHandle<()>>,
    declared: Option<Declared>,
    status: watch::Receiver<StatusReport>,
    /// The deployment robots' tokens (`--holder remote`): a holder that goes is forgotten.
    _holders: Option<zenoh::pubsub::Subscriber<()>>,
}

impl Agent {
    /// Starts an agent for `config` over `controller` and `backend` on `session`.
    pub async fn start(
        config: &AgentConfig,
        session: zenoh::Session,
        controller: Controller,
        mut backend: Box<dyn Backend + Send>,
    ) -> Result<Agent, ServiceError> {
        config.validate()?;
        let keys = RobotKeys::new(&config.namespace, &config.id)
            .map_err(crate::config::AgentConfigError::from)?;
        let spec = controller.spec().clone();
        let config_report = config_report(config, &controller);
        let first = report::status_report(
            &config.id,
            0,
            &controller.status(),
            &SensorFrame::default(),
            LinkHealth {
                backend: config.backend.name().into(),
                ..LinkHealth::default()
            },
        );
        let (status_tx, status_rx) = watch::channel(first);
        let (events_tx, events_rx) = mpsc::unbounded_channel();
        let (telemetry_tx, telemetry_rx) = mpsc::channel(TELEMETRY_QUEUE);
        let (requests_tx, requests_rx) = std_mpsc::channel();
        let telemetry_watched = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
        let queries_shed = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));

        let publishers = vec![
            publish::events_task(
                session.clone(),
                keys.events(),
                config.event_history,
                events_rx,
            )
            .await?,
            publish::status_task(
                session.clone(),
                keys.status(),
                config.status_hz,
                status_rx.clone(),
            )
            .await?,
            publish::telemetry_task(
                session.clone(),
                keys.clone(),
                telemetry_rx,
                telemetry_watched.clone(),
            )
            .await?,
        ];
        let shared = queries::Shared {
            keys: keys.clone(),
            status: status_rx.clone(),
            config: config_report,
            spec,
            requests: requests_tx.clone(),
            // Only a backend with a simulated world declares the world's keys.
            sim: match backend.sim_world() {
                Some(_) => Some(
                    SimKeys::new(&config.namespace, &config.id)
                        .map_err(crate::config::AgentConfigError::from)?,
                ),
                None => None,
            },
            taken: Default::default(),
            holders: (config.holder == crate::config::HolderMode::Remote).then(|| session.clone()),
            shed: queries_shed.clone(),
            queries_per_s: config.queries_per_s,
        };
        let mut queryables = queries::start(&session, shared).await?;
        queryables.extend(zone_queryables(&session, &config.namespace, &requests_tx).await?);

        let params = loop_params(config);
        let outputs = Outputs {
            status: status_tx,
            events: events_tx,
            telemetry: telemetry_tx,
            telemetry_watched,
            queries_shed,
        };
        let control = ControlLoop::new(controller, backend, params, requests_rx, outputs)
            .spawn()
            .map_err(|e| ServiceError::Loop(e.to_string()))?;
        let holders = match config.holder {
            crate::config::HolderMode::Remote => {
                Some(watch_holders(&session, &config.namespace, requests_tx.clone()).await?)
            }
            crate::config::HolderMode::World => None,
        };
        // The stops sent before it started hold it before it says it is there.
        learn_fences(&session, config, &requests_tx).await;
        let declared =
            Declared::new(session.clone(), publishers, queryables, keys.liveliness()).await?;
        tracing::info!("agent {} up on {}", keys.id(), keys.liveliness());
        Ok(Agent {
            keys,
            session,
            requests: requests_tx,
            control: Some(control),
            declared: Some(declared),
            status: status_rx,
            _holders: holders,
        })
    }

    /// The robot's keys.
    pub fn keys(&self) -> &RobotKeys {
        &self.keys
    }

    /// The agent's session.
    pub fn session(&self) -> &zenoh::Session {
        &self.session
    }

    /// The latest status (what `status` answers).
    pub fn status(&self) -> StatusReport {
        self.status.borrow().clone()
    }

    /// True while the control loop runs.
    pub fn is_running(&self) -> bool {
        self.control.as_ref().is_some_and(|h| !h.is_finished())
    }

    /// Stops drilling, holds the brace, publishes the last status and events, undeclares
    /// everything and closes the session.
    pub async fn shutdown(mut self, reason: &str) -> Result<StatusReport, ServiceError> {
        let _ = self.requests.send(Request::Shutdown {
            reason: reason.to_string(),
        });
        if let Some(control) = self.control.take() {
            tokio::task::spawn_blocking(move || control.join())
                .await
                .map_err(|e| ServiceError::Loop(e.to_string()))?
                .map_err(|_| ServiceError::Loop("control thread panicked".into()))?;
        }
        // The loop is gone, so its channels are closed: each publisher sends what is left
        // (the last status, the last events) and ends.
        let last = self.status.borrow().clone();
        if let Some(declared) = self.declared.take() {
            declared.close().await?;
        }
        Ok(last)
    }
}

impl Drop for Agent {
    fn drop(&mut self) {
        // Dropped without `shutdown` (a test ending early): still stop the loop thread.
        let _ = self.requests.send(Request::Shutdown {
            reason: "agent dropped".into(),
        });
    }
}

/// How long a holder's token must stay away before the holder counts as gone: a link that drops
/// and reconnects (a TLS link under load, docs/security.md "Why QUIC") is back within a
/// fraction of a second; a dead deployment robot never is.
const HOLDER_GONE_AFTER: std::time::Duration = std::time::Duration::from_secs(2);

/// Follows the deployment robots' liveliness tokens: when one goes and stays away for
/// [`HOLDER_GONE_AFTER`], the control loop forgets its holder report if it was the holder (a
/// dead deployer's last "full grip" must not let the Stinger release).
async fn watch_holders(
    session: &zenoh::Session,
    namespace: &str,
    requests: std_mpsc::Sender<Request>,
) -> Result<zenoh::pubsub::Subscriber<()>, ServiceError> {
    let key =
        stinger_proto::fleet::liveliness_of_role(namespace, stinger_proto::fleet::Role::Deployer);
    let prefix = format!("{}/", key.trim_end_matches("/*"));
    let runtime = tokio::runtime::Handle::current();
    // Per holder: how many times its token came (a going is final only if none came since).
    let comings: std::sync::Arc<std::sync::Mutex<std::collections::HashMap<String, u64>>> =
        Default::default();
    session
        .liveliness()
        .declare_subscriber(key)
        .callback(move |sample: zenoh::sample::Sample| {
            let Some(holder_id) = sample.key_expr().as_str().strip_prefix(&prefix) else {
                return;
            };
            // Its presence token only (a deployer's session token is `{id}/session/{zid}`).
            if holder_id.contains('/') {
                return;
            }
            let holder_id = holder_id.to_string();
            let Ok(mut c) = comings.lock() else { return };
            let count = c.entry(holder_id.clone()).or_insert(0);
            if sample.kind() == zenoh::sample::SampleKind::Put {
                *count += 1;
                return;
            }
            let seen = *count;
            let (comings, requests) = (comings.clone(), requests.clone());
            runtime.spawn(async move {
                tokio::time::sleep(HOLDER_GONE_AFTER).await;
                let back = comings
                    .lock()
                    .map(|c| c.get(&holder_id).copied() != Some(seen))
                    .unwrap_or(true);
                if !back {
                    let _ = requests.send(Request::HolderGone { holder_id });
                }
            });
        })
        .await
        .map_err(ServiceError::zenoh)
}

/// The fences handler of the Stinger: the control loop's fences (none once it has stopped).
fn fences_handler(requests: std_mpsc::Sender<Request>) -> stinger_node::zone::FencesHandler {
    std::sync::Arc::new(move || {
        let requests = requests.clone();
        Box::pin(async move {
            let (reply, rx) = tokio::sync::oneshot::channel();
            if requests.send(Request::Fences { reply }).is_err() {
                return Vec::new();
            }
            rx.await.unwrap_or_default()
        })
    })
}

/// The zone handler of the Stinger: the order into the control loop, its answer back.
fn zone_handler(requests: std_mpsc::Sender<Request>) -> stinger_node::zone::ZoneHandler {
    std::sync::Arc::new(move |zone, action, order| {
        let requests = requests.clone();
        Box::pin(async move {
            let (reply, rx) = tokio::sync::oneshot::channel();
            requests
                .send(Request::Zone {
                    zone,
                    action,
                    order,
                    reply,
                })
                .map_err(|_| stinger_node::query::unavailable("has stopped"))?;
            stinger_node::query::await_loop(rx).await?
        })
    })
}

/// What the agent answers on `config`: its identity, rates and limits, the controller's
/// configuration.
fn config_report(config: &AgentConfig, controller: &Controller) -> ConfigReport {
    ConfigReport {
        wire_version: WIRE_VERSION,
        robot_id: config.id.clone(),
        namespace: config.namespace.clone(),
        backend: config.backend.name().into(),
        loop_hz: config.loop_hz,
        time_scale: config.time_scale,
        status_hz: config.status_hz,
        telemetry_decimation: config.steps_per_tick().ceil().max(1.0) as u32,
        spec: controller.spec().clone(),
        controller: serde_json::to_value(controller.config()).unwrap_or_default(),
    }
}

/// The control loop's fixed parameters, from the agent's configuration.
fn loop_params(config: &AgentConfig) -> LoopParams {
    LoopParams {
        robot_id: config.id.clone(),
        backend_name: config.backend.name().into(),
        pacing: config.pacing(),
        nominal_dt_s: 1.0 / config.loop_hz,
        holder_remote: config.holder == crate::config::HolderMode::Remote,
        rest_hz: config.rest_hz(),
    }
}

/// The zone queryables (`zone` orders, `fences`), each feeding the control loop's requests.
async fn zone_queryables(
    session: &zenoh::Session,
    namespace: &str,
    requests: &std_mpsc::Sender<Request>,
) -> Result<Vec<tokio::task::JoinHandle<()>>, ServiceError> {
    Ok(vec![
        stinger_node::zone::zone_queryable(session, namespace, zone_handler(requests.clone()))
            .await?,
        stinger_node::zone::fences_queryable(session, namespace, fences_handler(requests.clone()))
            .await?,
    ])
}

/// Asks the fleet for the zones stopped before this agent started, and holds them.
async fn learn_fences(
    session: &zenoh::Session,
    config: &AgentConfig,
    requests: &std_mpsc::Sender<Request>,
) {
    let learnt = stinger_node::zone::learn_fences(
        session,
        &config.namespace,
        &zone_handler(requests.clone()),
    )
    .await;
    if learnt > 0 {
        tracing::warn!(
            "agent {}: {learnt} stopped zones learnt from the fleet",
            config.id
        );
    }
}
