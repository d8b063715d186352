//! The goals the runner sends: a Stinger's (brace, drill, release) and a deployer's, each under
//! its own request id, followed to the end, with the words the report keeps.

use stinger_client::{ClientError, Robot, RoleRobot};
use stinger_fleet::campaign::ActivityKind;
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::robot::{PlacedPlan, RobotOutcome};
use stinger_proto::mission::{BraceArgs, GoalId};
use stinger_proto::wire::{GoalState, GoalStatus};

use super::zone::{wait_out_zone, ZoneRobot, MAX_ZONE_STOPS};
use super::*;
use crate::deadline::{Overrun, RobotDeadline, Seen};

/// How often a goal's end and the robot's clock are asked of its status.
const GOAL_POLL: Duration = Duration::from_millis(300);

pub(super) fn brace_command(plan: &PlacedPlan) -> stinger_proto::mission::Command {
    stinger_proto::mission::Command::Brace(BraceArgs {
        side_angle_target_rad: Some(plan.side_angles_rad),
        thrust_capacity_n: Some(plan.thrust_capacity_n),
    })
}

pub(super) fn goal_words(g: &GoalStatus) -> String {
    if g.message.is_empty() {
        g.state.name().to_string()
    } else {
        g.message.clone()
    }
}

/// Runs a Stinger goal to its end, unless the Stinger disappears first; one that a zone stop
/// ended (the Stinger or the deployer holding it stopped) runs again once the zone is cleared
/// and they are reset ([`wait_out_zone`]).
pub(super) async fn stinger_goal(
    ctx: &Ctx,
    robot: &Robot,
    command: stinger_proto::mission::Command,
) -> Result<GoalStatus, Stop> {
    let mut stops = 0;
    loop {
        let ended = stinger_goal_once(ctx, robot, command).await;
        let short = match &ended {
            Ok(g) => !matches!(g.state, GoalState::Succeeded | GoalState::Halted),
            Err(Stop::Failed(_)) => true,
            Err(_) => false,
        };
        if !short || stops >= MAX_ZONE_STOPS {
            return ended;
        }
        let holders = holders_of(ctx, robot.id()).await;
        let mut robots = vec![ZoneRobot::Stinger(robot)];
        robots.extend(holders.iter().map(ZoneRobot::Deployer));
        let site = ctx.site_of(robot.id());
        match wait_out_zone(ctx, Some(robot.id()), site.as_deref(), &robots).await {
            Ok(true) => stops += 1,
            Ok(false) => return ended,
            Err(why) => {
                let ended = ended_words(ended, |g| goal_words(&g));
                return Err(Stop::Failed(format!("{ended}: {why}")));
            }
        }
    }
}

/// The deployers whose status says they hold Stinger `id`, all asked at once (a silent one
/// costs one status time-out, not one each).
async fn holders_of(ctx: &Ctx, id: &str) -> Vec<RoleRobot> {
    let asked = ctx.deployers.iter().map(|d| async move {
        let s = d.status::<DeployerStatus>().await.ok()?;
        s.holding
            .is_some_and(|h| h.stinger == id)
            .then(|| d.clone())
    });
    futures_util::future::join_all(asked)
        .await
        .into_iter()
        .flatten()
        .collect()
}

/// What ended a step, in words, for the failure a zone wait adds to.
fn ended_words<T>(ended: Result<T, Stop>, words: impl FnOnce(T) -> String) -> String {
    match ended {
        Ok(t) => words(t),
        Err(s) => super::stop_words(s),
    }
}

/// Runs a Stinger goal to its end, unless the Stinger disappears first. Its time is judged on
/// the Stinger's own clock ([`Ctx::goal_limit`]); a goal given up is aborted on the Stinger, so
/// its recovery finds it still (not retracting its drill, say).
async fn stinger_goal_once(
    ctx: &Ctx,
    robot: &Robot,
    command: stinger_proto::mission::Command,
) -> Result<GoalStatus, Stop> {
    let verb = command.verb();
    // Subscribed before the command goes: a short goal's end is not missed.
    let events = robot
        .events()
        .await
        .map_err(|e| client_stop(ctx, robot.id(), &format!("{verb}"), e))?;
    let goal = match send_goal(robot, command).await {
        Ok(Some(g)) => g,
        Ok(None) => return Err(Stop::Failed(format!("{verb} accepted without a goal"))),
        Err(e) => return Err(client_stop(ctx, robot.id(), &format!("{verb}"), e)),
    };
    let ended = tokio::select! {
        r = wait_stinger_goal(ctx, robot, events, goal) => r,
        _ = ctx.lost(robot.id()) => return Err(Stop::Lost(format!("{} lost during {verb} (its liveliness token went away)", robot.id()))),
    };
    match ended {
        Ok(Ok(g)) => Ok(g),
        Ok(Err(overrun)) => {
            ctx.say(robot.id(), &format!("{verb} given up: {overrun}; abort"));
            let stopped = abort_and_settle(ctx, robot).await;
            Err(Stop::Failed(format!("{verb} {overrun}; {stopped}")))
        }
        Err(e) => Err(client_stop(ctx, robot.id(), &format!("{verb}"), e)),
    }
}

/// Follows a Stinger's goal on its events and status until it ends (`Ok(Ok)`), or its time on
/// the Stinger's clock is up or that clock stands still (`Ok(Err)`).
async fn wait_stinger_goal(
    ctx: &Ctx,
    robot: &Robot,
    mut events: stinger_client::EventStream,
    goal_id: GoalId,
) -> Result<Result<GoalStatus, Overrun>, ClientError> {
    let stall_s = STALL_AFTER.as_secs_f64();
    let mut judge = RobotDeadline::new(ctx.goal_limit_s, stall_s, ctx.clock.wall_s());
    let mut poll = tokio::time::interval(GOAL_POLL);
    loop {
        tokio::select! {
            e = events.next() => match e {
                Ok(e) => {
                    if let Some(g) = e.finished_goal_status().filter(|g| g.goal_id == goal_id) {
                        return Ok(Ok(g));
                    }
                }
                // Lost for good: the status poll still tells how the goal ended.
                Err(ClientError::EventsMissed { .. }) => {}
                Err(e) => return Err(e),
            },
            _ = poll.tick() => {
                let seen = if !ctx.is_present(robot.id()) {
                    Seen::Away
                } else {
                    match robot.status().await {
                        Ok(s) => {
                            if let Some(g) = s.goal.filter(|g| g.goal_id == goal_id && g.state.is_final()) {
                                return Ok(Ok(g));
                            }
                            Seen::Clock(s.time_s)
                        }
                        Err(_) => Seen::Unheard,
                    }
                };
                if let Err(o) = judge.observe(ctx.clock.wall_s(), seen) {
                    return Ok(Err(o));
                }
            }
        }
    }
}

/// Aborts what a Stinger does and waits (on its clock) for it to stand still: what happened,
/// in words.
async fn abort_and_settle(ctx: &Ctx, robot: &Robot) -> String {
    if let Err(e) = robot.abort().await {
        return format!("abort refused: {e}");
    }
    // The abort retracts the drill: its own time-out bounds it on the robot.
    let stall_s = STALL_AFTER.as_secs_f64();
    let mut judge = RobotDeadline::new(f64::INFINITY, stall_s, ctx.clock.wall_s());
    loop {
        let seen = match robot.status().await {
            Ok(s) if !s.phase.is_moving() => return format!("aborted, it rests in {}", s.phase),
            Ok(s) => Seen::Clock(s.time_s),
            Err(_) => Seen::Unheard,
        };
        if let Err(o) = judge.observe(ctx.clock.wall_s(), seen) {
            return format!("aborted, but it did not come to rest: {o}");
        }
        tokio::time::sleep(GOAL_POLL).await;
    }
}

/// Sends a Stinger goal command under a new request id, sent again with it when the reply is
/// lost.
pub(super) async fn send_goal(
    robot: &Robot,
    command: stinger_proto::mission::Command,
) -> Result<Option<GoalId>, ClientError> {
    let verb = command.verb().to_string();
    let id = request_ids().next(&verb);
    resend::send_goal(robot.id(), &verb, &id, |id| async move {
        robot.command_as(command, &id).await
    })
    .await
}

pub(super) fn client_stop(ctx: &Ctx, stinger: &str, what: &str, e: ClientError) -> Stop {
    if !ctx.is_alive(stinger) {
        Stop::Lost(format!(
            "{stinger} lost during {what} (its liveliness token went away)"
        ))
    } else {
        Stop::Failed(format!("{what}: {e}"))
    }
}

/// A deployer goal that must succeed; the Stinger's loss wins over the deployer's answer. One
/// that a zone stop ended (the deployer or its Stinger stopped) runs again once the zone is
/// cleared and they are reset ([`wait_out_zone`]).
pub(super) async fn deployer_goal<A: serde::Serialize>(
    ctx: &Ctx,
    d: &RoleRobot,
    stinger: &str,
    verb: &str,
    args: &A,
    site: Option<&str>,
    kind: ActivityKind,
) -> Result<RobotOutcome, Stop> {
    let mut stops = 0;
    loop {
        let ended = deployer_goal_once(ctx, d, stinger, verb, args, site, kind).await;
        if !matches!(ended, Err(Stop::Failed(_))) || stops >= MAX_ZONE_STOPS {
            return ended;
        }
        let mut robots = vec![ZoneRobot::Deployer(d)];
        if let Some(s) = ctx.stingers.get(stinger) {
            robots.push(ZoneRobot::Stinger(s));
        }
        match wait_out_zone(ctx, Some(stinger), site, &robots).await {
            Ok(true) => stops += 1,
            Ok(false) => return ended,
            Err(why) => {
                let ended = ended_words(ended, |o| o.to_string());
                return Err(Stop::Failed(format!("{ended}: {why}")));
            }
        }
    }
}

async fn deployer_goal_once<A: serde::Serialize>(
    ctx: &Ctx,
    d: &RoleRobot,
    stinger: &str,
    verb: &str,
    args: &A,
    site: Option<&str>,
    kind: ActivityKind,
) -> Result<RobotOutcome, Stop> {
    let t = ctx.clock.now_s();
    ctx.say(d.keys().id(), &format!("{verb} ({stinger})"));
    let ended = tokio::select! {
        r = run_goal_within(d, verb, args, ctx.goal_limit()) => r,
        _ = ctx.lost(stinger) => {
            ctx.record(d.keys().id(), kind, site, t, false);
            return Err(Stop::Lost(format!("{stinger} lost while {} did {verb}", d.keys().id())));
        }
    };
    let ok = matches!(&ended, Ok(e) if e.succeeded());
    ctx.record(d.keys().id(), kind, site, t, ok);
    match ended {
        Ok(Ended::Outcome(o @ RobotOutcome::Succeeded { .. })) => Ok(o),
        Ok(Ended::Outcome(
            o @ RobotOutcome::Failed {
                plan_refused: Some(_),
                ..
            },
        )) if verb == "place" => Err(Stop::Skipped(match o {
            RobotOutcome::Failed { reason, .. } => reason,
            other => other.to_string(),
        })),
        Ok(other) => {
            if !ctx.is_alive(stinger) {
                return Err(Stop::Lost(format!(
                    "{stinger} lost while {} did {verb}",
                    d.keys().id()
                )));
            }
            Err(Stop::Failed(format!(
                "{} {verb}: {}",
                d.keys().id(),
                other.words()
            )))
        }
        Err(e) => Err(Stop::Failed(format!("{} {verb}: {e}", d.keys().id()))),
    }
}
