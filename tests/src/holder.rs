//! [`HandHolder`]: a deployment robot played by hand in a test, as a Stinger sees a real one:
//! its presence and session tokens on the network (`{ns}/deployer/{id}` and
//! `{ns}/deployer/{id}/session/{zid}`, as its service declares them) and its holder reports on
//! `cmd/holder/{id}`, repeated every `HOLDER_REPORT_PERIOD_S` while it says it grips.

use std::sync::Arc;
use std::time::Duration;

use stinger_client::{ClientError, Robot};
use stinger_proto::fleet::{HolderArgs, Role, RoleKeys, HOLDER_REPORT_PERIOD_S};
use tokio::sync::Mutex;
use zenoh::liveliness::LivelinessToken;

/// A hand-played holder; its tokens go and its repeats stop when it is dropped.
pub struct HandHolder {
    id: String,
    robot: Robot,
    /// The report repeated while it grips; locked across each send, so a repeat never
    /// overtakes a newer report.
    last: Arc<Mutex<Option<HolderArgs>>>,
    repeat: tokio::task::JoinHandle<()>,
    _tokens: [LivelinessToken; 2],
}

impl HandHolder {
    /// Holder `id` of `robot`, its tokens declared on `session` (namespace `ns`).
    pub async fn declare(
        session: &zenoh::Session,
        ns: &str,
        id: &str,
        robot: Robot,
    ) -> anyhow::Result<HandHolder> {
        let keys = RoleKeys::new(ns, Role::Deployer, id)?;
        let live = session.liveliness();
        let session_token = live
            .declare_token(format!("{}/session/{}", keys.liveliness(), session.zid()))
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let token = live
            .declare_token(keys.liveliness())
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let last: Arc<Mutex<Option<HolderArgs>>> = Arc::default();
        let repeat = tokio::spawn(repeat(robot.clone(), last.clone()));
        Ok(HandHolder {
            id: id.to_string(),
            robot,
            last,
            repeat,
            _tokens: [session_token, token],
        })
    }

    /// Reports a grip of `load_fraction` (felt motion `moved_m`, at `station_m`) in its own
    /// name, and repeats it from now on while it is above 0.
    pub async fn report(
        &self,
        load_fraction: f64,
        moved_m: f64,
        station_m: Option<f64>,
    ) -> Result<(), ClientError> {
        self.send(HolderArgs {
            holder_id: self.id.clone(),
            load_fraction,
            moved_m,
            station_m,
        })
        .await
    }

    /// Sends `args` as they are (whatever id they name) and, if taken, repeats them.
    pub async fn send(&self, args: HolderArgs) -> Result<(), ClientError> {
        let mut last = self.last.lock().await;
        let r = self.robot.holder(&args).await;
        *last = (r.is_ok() && args.load_fraction > 0.0).then_some(args);
        r
    }

    /// Stops repeating (a holder fallen silent: its link cut, its process hung).
    pub async fn fall_silent(&self) {
        *self.last.lock().await = None;
    }
}

impl Drop for HandHolder {
    fn drop(&mut self) {
        self.repeat.abort();
    }
}

async fn repeat(robot: Robot, last: Arc<Mutex<Option<HolderArgs>>>) {
    let period = Duration::from_secs_f64(HOLDER_REPORT_PERIOD_S);
    loop {
        tokio::time::sleep(period).await;
        let last = last.lock().await;
        if let Some(args) = last.as_ref() {
            if let Err(e) = robot.holder(args).await {
                eprintln!("hand holder {}: repeat not taken: {e}", args.holder_id);
            }
        }
    }
}
