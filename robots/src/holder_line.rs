//! One line of holder reports per Stinger: the model's reports (`cmd/holder/{id}`) go out in
//! order, each answered back to the model, and while the last one says the grip carries
//! something it is said again every [`HOLDER_REPORT_PERIOD_S`] of wall time (the Stinger takes a
//! report older than `HOLDER_STALE_AFTER_S` for no grip). One task per Stinger, so a repeat
//! never overtakes a newer report.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use stinger_client::{ClientError, Robot};
use stinger_fleet::deployer::ActionResult;
use stinger_proto::fleet::{HolderArgs, HOLDER_REPORT_PERIOD_S, HOLDER_STALE_AFTER_S};
use stinger_proto::wire::RejectCode;
use tokio::sync::mpsc;

use crate::again::{again_on_no_reply, done_or_failed};

/// Where a report's answer goes.
pub type Done = Box<dyn FnOnce(ActionResult) + Send>;

struct Report {
    args: HolderArgs,
    done: Done,
}

/// The lines, by Stinger id.
#[derive(Default)]
pub struct HolderLines {
    lines: Mutex<HashMap<String, mpsc::UnboundedSender<Report>>>,
}

impl HolderLines {
    /// Sends `args` to `stinger` (through `robot`, its handle) after the reports before it;
    /// `done` gets the answer.
    pub fn send(
        &self,
        stinger: &str,
        robot: impl FnOnce() -> Option<Robot>,
        args: HolderArgs,
        done: Done,
    ) {
        let Ok(mut lines) = self.lines.lock() else {
            return done(ActionResult::Failed("holder lines poisoned".into()));
        };
        let mut report = Report { args, done };
        if let Some(line) = lines.get(stinger) {
            match line.send(report) {
                Ok(()) => return,
                // Its task ended: start another.
                Err(mpsc::error::SendError(r)) => report = r,
            }
        }
        let Some(robot) = robot() else {
            return (report.done)(ActionResult::Failed(format!("no handle on {stinger}")));
        };
        let (tx, rx) = mpsc::unbounded_channel();
        let _ = tx.send(report);
        lines.insert(stinger.to_string(), tx);
        tokio::spawn(line(robot, rx));
    }
}

/// How long a report refused `holder_offline` is sent again: the Stinger missed this robot's
/// own session token, which a link that drops and reconnects takes away for a moment
/// (docs/security.md, "Why QUIC").
const OFFLINE_AGAIN_FOR: Duration = Duration::from_secs(5);

/// How long a report waits for its answer before it is said again: half the Stinger's stale
/// age, so a lost reply (the report itself arrived) never leaves the Stinger a grip older than
/// that. The report sets an absolute state: saying it twice changes nothing.
fn answer_within() -> Duration {
    Duration::from_secs_f64(HOLDER_STALE_AFTER_S / 2.0)
}

/// One report, asked again while nobody answers or the Stinger has not seen this robot's token.
async fn send(robot: &Robot, args: &HolderArgs) -> Result<(), ClientError> {
    let deadline = std::time::Instant::now() + OFFLINE_AGAIN_FOR;
    loop {
        match again_on_no_reply(|| robot.holder(args)).await {
            Err(ClientError::Rejected(r))
                if r.code == RejectCode::HolderOffline && std::time::Instant::now() < deadline =>
            {
                tracing::info!("holder report refused ({r}); asking again");
                tokio::time::sleep(Duration::from_millis(250)).await;
            }
            other => return other,
        }
    }
}

/// Sends each report in turn, and repeats the last every period (from when it was last said,
/// answered or not) while it says the grip carries something.
async fn line(robot: Robot, mut reports: mpsc::UnboundedReceiver<Report>) {
    let period = Duration::from_secs_f64(HOLDER_REPORT_PERIOD_S);
    // Before, each repeat waited out the client's 5 s default on a lost reply, and the line
    // fell silent past the Stinger's stale age: a grip that carried the body counted as none.
    let robot = robot.with_timeout(answer_within());
    let mut last: Option<HolderArgs> = None;
    let mut said_at = Instant::now();
    loop {
        let next = match &last {
            Some(_) => {
                let wait = period.saturating_sub(said_at.elapsed());
                tokio::time::timeout(wait, reports.recv()).await
            }
            None => Ok(reports.recv().await),
        };
        said_at = Instant::now();
        match next {
            Ok(Some(Report { args, done })) => {
                let r = send(&robot, &args).await;
                last = (r.is_ok() && args.load_fraction > 0.0).then(|| args.clone());
                done(done_or_failed(r));
            }
            // The robot's shell is gone.
            Ok(None) => return,
            Err(_quiet) => {
                let Some(args) = last.clone() else { continue };
                match robot.holder(&args).await {
                    Ok(()) => {}
                    Err(ClientError::Rejected(r)) if r.code == RejectCode::HeldByOther => {
                        tracing::warn!("holder report refused, no longer repeated: {r}");
                        last = None;
                    }
                    // Said again next period: a link down for a moment is not a lost grip.
                    Err(e) => tracing::info!("holder report not taken: {e}"),
                }
            }
        }
    }
}
