//! The campaign's handles on the deployment and support robots: their verbs, typed, and
//! following a goal to its end (on `events`, with `status.goal` polled in case events were
//! lost), as `Robot::wait_goal` does for a Stinger; its time judged on the wall clock or on the
//! robot's own ([`GoalLimit`], [`crate::deadline`]).

use std::time::{Duration, Instant};

use serde::Serialize;
use stinger_client::{ClientError, EventStream, RoleRobot};
use stinger_fleet::robot::{RobotEventMessage, RobotGoal, RobotOutcome};
use stinger_proto::mission::GoalId;

use crate::deadline::{Overrun, RobotDeadline, Seen};
use crate::resend::{self, request_ids};

/// How often a goal's end is also asked of `status`.
const GOAL_POLL: Duration = Duration::from_millis(300);

/// A robot's goal ended, the command was refused, or the campaign gave the goal up.
#[derive(Debug, Clone)]
// One per goal followed, returned once: the size of the outcome costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
pub enum Ended {
    /// The goal ended with this outcome.
    Outcome(RobotOutcome),
    /// The robot refused the command (its reason).
    Refused(String),
    /// The goal ran past its time on the robot's own clock, or the robot's clock stood still:
    /// the campaign gave up waiting (the goal may still run on the robot).
    Overran(Overrun),
}

/// How long a goal may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GoalLimit {
    /// This long of wall clock.
    Wall(Duration),
    /// `limit_s` of the robot's own time (its status' `time_s`), however long that is on the
    /// wall; given up early only when its clock stands still (or its status does not answer)
    /// for `stall` of wall clock.
    RobotTime {
        /// Robot seconds.
        limit_s: f64,
        /// Wall time the robot's clock may stand still.
        stall: Duration,
    },
}

impl Ended {
    /// True when the goal succeeded.
    pub fn succeeded(&self) -> bool {
        matches!(self, Ended::Outcome(RobotOutcome::Succeeded { .. }))
    }

    /// In words.
    pub fn words(&self) -> String {
        match self {
            Ended::Outcome(o) => o.to_string(),
            Ended::Refused(r) => format!("refused ({r})"),
            Ended::Overran(o) => format!("given up: {o}"),
        }
    }
}

#[derive(serde::Deserialize)]
struct GoalOnly {
    #[serde(default)]
    goal: Option<RobotGoal>,
    /// The robot's model clock.
    #[serde(default)]
    time_s: Option<f64>,
}

/// Sends `verb` with `args` to `peer` and follows its goal to the end (`timeout` of wall clock).
pub async fn run_goal<A: Serialize>(
    peer: &RoleRobot,
    verb: &str,
    args: &A,
    timeout: Duration,
) -> Result<Ended, ClientError> {
    run_goal_within(peer, verb, args, GoalLimit::Wall(timeout)).await
}

/// Sends `verb` with `args` to `peer` and follows its goal to the end, within `limit`.
pub async fn run_goal_within<A: Serialize>(
    peer: &RoleRobot,
    verb: &str,
    args: &A,
    limit: GoalLimit,
) -> Result<Ended, ClientError> {
    // Subscribe first: a short goal may end before a later subscription would see it.
    let mut events: EventStream<RobotEventMessage> = peer.events().await?;
    let goal_id = match send_goal(peer, verb, args).await {
        Ok(Some(g)) => g,
        Ok(None) => return Ok(Ended::Outcome(RobotOutcome::Succeeded { plan: None })),
        Err(ClientError::Rejected(r)) => return Ok(Ended::Refused(r.to_string())),
        Err(e) => return Err(e),
    };
    wait_goal(peer, &mut events, goal_id, limit).await
}

/// Sends `verb` to `peer` under a new request id, sent again with it when the reply is lost.
pub async fn send_goal<A: Serialize>(
    peer: &RoleRobot,
    verb: &str,
    args: &A,
) -> Result<Option<GoalId>, ClientError> {
    let id = request_ids().next(verb);
    resend::send_goal(peer.keys().id(), verb, &id, |id| async move {
        peer.command_as(verb, args, &id).await
    })
    .await
}

/// Follows `goal_id` of `peer` on `events` (and `status`) until it ends, or `limit` gives it up
/// (a wall-clock limit is the error `Timeout`; a robot-time one [`Ended::Overran`]).
pub async fn wait_goal(
    peer: &RoleRobot,
    events: &mut EventStream<RobotEventMessage>,
    goal_id: GoalId,
    limit: GoalLimit,
) -> Result<Ended, ClientError> {
    let start = Instant::now();
    let (wall_limit, mut judge) = match limit {
        GoalLimit::Wall(t) => (Some(t), None),
        GoalLimit::RobotTime { limit_s, stall } => (
            None,
            Some(RobotDeadline::new(limit_s, stall.as_secs_f64(), 0.0)),
        ),
    };
    let mut poll = tokio::time::interval(GOAL_POLL);
    loop {
        // Without a wall limit the status poll wakes the loop (and judges the robot's time).
        let left = wall_limit.map_or(GOAL_POLL, |t| t.saturating_sub(start.elapsed()));
        if let Some(t) = wall_limit.filter(|_| left.is_zero()) {
            return Err(ClientError::Timeout {
                what: format!("{} {goal_id} to end", peer.keys().id()),
                after: t,
            });
        }
        tokio::select! {
            e = events.next() => match e {
                Ok(m) => {
                    if let Some((id, outcome)) = m.finished_goal() {
                        if id == goal_id {
                            return Ok(Ended::Outcome(outcome.clone()));
                        }
                    }
                }
                Err(ClientError::EventsMissed { .. }) => {}
                Err(e) => return Err(e),
            },
            _ = poll.tick() => {
                let seen = match peer.status::<GoalOnly>().await {
                    Ok(s) => {
                        if let Some(g) = s.goal.filter(|g| g.goal_id == goal_id && g.state.is_final()) {
                            if let Some(o) = g.outcome {
                                return Ok(Ended::Outcome(o));
                            }
                        }
                        s.time_s.map_or(Seen::Unheard, Seen::Clock)
                    }
                    Err(_) => Seen::Unheard,
                };
                if let Some(j) = &mut judge {
                    if let Err(o) = j.observe(start.elapsed().as_secs_f64(), seen) {
                        return Ok(Ended::Overran(o));
                    }
                }
            }
            _ = tokio::time::sleep(left) => {}
        }
    }
}
