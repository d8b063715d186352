//! A goal command whose reply was lost with its link (a router restarting, a radio out of
//! range; Zenoh 1.10's `tls/` link under load: docs/security.md, "Why QUIC") is sent again under the same `request_id`: the robot takes
//! a repeated id as the same request and answers as it did the first time, so nothing is
//! guessed from its status and nothing starts twice. One rule for Stingers and fleet robots.

use std::future::Future;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use stinger_client::ClientError;
use stinger_proto::mission::GoalId;

/// How long a command that gets no reply is sent again: longer than a router's restart (3 to 7 s
/// measured in the compose fleet's test, the robots' sessions back within a second of it) with
/// room, and far shorter than any goal.
pub const RESEND_WINDOW: Duration = Duration::from_secs(20);
/// The first pause before sending again (a dropped TLS link reconnects within a few hundred ms);
/// it doubles up to [`RESEND_PAUSE_MAX`].
const RESEND_AFTER: Duration = Duration::from_millis(200);
/// The longest pause between two sendings.
const RESEND_PAUSE_MAX: Duration = Duration::from_secs(2);

/// Request ids of one campaign run: `{run}-{n}`, `run` new for every run of the program, so a
/// campaign run again against the same fleet never meets a robot's memory of the last run.
#[derive(Debug)]
pub struct RequestIds {
    run: String,
    next: AtomicU64,
}

impl Default for RequestIds {
    fn default() -> Self {
        let nanos = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        Self {
            run: format!("c{:x}.{:x}", std::process::id(), nanos & 0xffff_ffff_ffff),
            next: AtomicU64::new(1),
        }
    }
}

impl RequestIds {
    /// A new id, for one command (its resends carry it too).
    pub fn next(&self, verb: &str) -> String {
        let n = self.next.fetch_add(1, Ordering::Relaxed);
        format!("{}-{n}-{verb}", self.run)
    }
}

/// This program's request ids (one series for every campaign it runs).
pub fn request_ids() -> &'static RequestIds {
    static IDS: std::sync::OnceLock<RequestIds> = std::sync::OnceLock::new();
    IDS.get_or_init(RequestIds::default)
}

/// Sends a command (`send(id)`) under one request id until it is answered: a lost reply (no
/// reply at all: a dropped link, a router restarting) is sent again with the same id for up to
/// [`RESEND_WINDOW`].
pub async fn send_goal<S, SF>(
    who: &str,
    verb: &str,
    id: &str,
    send: S,
) -> Result<Option<GoalId>, ClientError>
where
    S: Fn(String) -> SF,
    SF: Future<Output = Result<Option<GoalId>, ClientError>>,
{
    let what = format!("{verb} ({id})");
    until_answered(who, &what, RESEND_WINDOW, || send(id.to_string())).await
}

/// A question that changes nothing (a status), asked again while it gets no reply, for up to
/// [`RESEND_WINDOW`].
pub async fn ask<T, Q, QF>(who: &str, what: &str, query: Q) -> Result<T, ClientError>
where
    Q: Fn() -> QF,
    QF: Future<Output = Result<T, ClientError>>,
{
    until_answered(who, what, RESEND_WINDOW, query).await
}

/// `send()` again, pausing longer each time, while it gets no reply and `window` lasts.
async fn until_answered<T, S, SF>(
    who: &str,
    what: &str,
    window: Duration,
    send: S,
) -> Result<T, ClientError>
where
    S: Fn() -> SF,
    SF: Future<Output = Result<T, ClientError>>,
{
    let started = tokio::time::Instant::now();
    let mut pause = RESEND_AFTER;
    let mut tries = 0;
    loop {
        match send().await {
            Err(ClientError::NoReply { key }) if started.elapsed() + pause < window => {
                tries += 1;
                tracing::info!("{who}: {what} got no reply on {key}; sent again ({tries})");
                tokio::time::sleep(pause).await;
                pause = (pause * 2).min(RESEND_PAUSE_MAX);
            }
            other => return other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;
    use stinger_proto::wire::{RejectCode, Rejected};

    fn lost() -> ClientError {
        ClientError::NoReply {
            key: "fleet/stinger/s1/cmd/drill".into(),
        }
    }

    /// The robot's answer to each sending, in turn (no reply once they run out).
    fn robot(
        answers: Vec<Result<Option<GoalId>, ClientError>>,
    ) -> impl Fn() -> Result<Option<GoalId>, ClientError> {
        let answers = RefCell::new(answers);
        move || {
            let mut a = answers.borrow_mut();
            if a.is_empty() {
                Err(lost())
            } else {
                a.remove(0)
            }
        }
    }

    /// `send_goal` to that robot: what it got, and the ids it was sent.
    async fn run(
        answers: Vec<Result<Option<GoalId>, ClientError>>,
    ) -> (Result<Option<GoalId>, ClientError>, Vec<String>) {
        let answer = robot(answers);
        let ids = RefCell::new(Vec::new());
        let got = send_goal("s1", "drill", "r-1", |id| {
            ids.borrow_mut().push(id);
            let a = answer();
            async move { a }
        })
        .await;
        (got, ids.into_inner())
    }

    #[tokio::test]
    async fn a_lost_reply_is_sent_again_with_the_same_id() {
        let (got, ids) = run(vec![Err(lost()), Ok(Some(GoalId(4)))]).await;
        assert_eq!(got.unwrap(), Some(GoalId(4)));
        assert_eq!(ids, ["r-1", "r-1"]);
    }

    #[tokio::test]
    async fn a_refusal_is_never_sent_again() {
        let refused = Rejected {
            code: RejectCode::WrongPhase,
            reason: "braced".into(),
        };
        let (got, ids) = run(vec![Err(ClientError::Rejected(refused))]).await;
        assert!(matches!(got, Err(ClientError::Rejected(_))));
        assert_eq!(ids.len(), 1);
    }

    #[tokio::test]
    async fn a_robot_silent_for_a_while_is_sent_again_until_it_answers() {
        // Five lost replies: 0.2 + 0.4 + 0.8 + 1.6 + 2 s of pauses, within the window (a router
        // restart's outage).
        let mut answers: Vec<_> = (0..5).map(|_| Err(lost())).collect();
        answers.push(Ok(Some(GoalId(9))));
        let (got, ids) = run(answers).await;
        assert_eq!(got.unwrap(), Some(GoalId(9)));
        assert_eq!(ids.len(), 6);
        assert!(ids.iter().all(|i| i == "r-1"));
    }

    #[tokio::test]
    async fn a_robot_that_never_answers_is_given_up_at_the_end_of_the_window() {
        let window = Duration::from_millis(700);
        let t = tokio::time::Instant::now();
        let answer = robot(vec![]);
        let sent = std::cell::Cell::new(0);
        let got = until_answered("s1", "status", window, || {
            sent.set(sent.get() + 1);
            let a = answer();
            async move { a }
        })
        .await;
        assert!(matches!(got, Err(ClientError::NoReply { .. })));
        // 0.2 and 0.4 s of pauses fit; the next (0.8 s) would pass the window.
        assert_eq!(sent.get(), 3);
        assert!(t.elapsed() < window, "{:?}", t.elapsed());
    }

    #[test]
    fn ids_are_new_for_each_command_and_each_run() {
        let (a, b) = (RequestIds::default(), RequestIds::default());
        let (x, y) = (a.next("drill"), a.next("drill"));
        assert_ne!(x, y);
        assert!(x.len() <= 64 && y.len() <= 64, "{x}");
        // Two runs in one process differ by their clock.
        std::thread::sleep(Duration::from_millis(2));
        let c = RequestIds::default();
        assert_ne!(b.next("drill"), c.next("drill"));
    }
}
