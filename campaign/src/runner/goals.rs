//! The goals the runner sends: a Stinger's (brace, drill, release) and a deployer's, each under
//! its own request id, followed to the end, with the words the report keeps.

use stinger_client::{ClientError, Robot, RoleRobot};
use stinger_fleet::campaign::ActivityKind;
use stinger_fleet::robot::{PlacedPlan, RobotOutcome};
use stinger_proto::mission::{BraceArgs, GoalId};
use stinger_proto::wire::GoalStatus;

use super::*;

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

/// Runs a Stinger goal to its end, unless the Stinger disappears first.
pub(super) async fn stinger_goal(
    ctx: &Ctx,
    robot: &Robot,
    command: stinger_proto::mission::Command,
) -> Result<GoalStatus, Stop> {
    let verb = command.verb();
    let goal = match send_goal(robot, command).await {
        Ok(Some(g)) => g,
        Ok(None) => return Err(Stop::Failed(format!("{verb} accepted without a goal"))),
        Err(e) => return Err(client_stop(ctx, robot.id(), &format!("{verb}"), e)),
    };
    tokio::select! {
        r = robot.wait_goal(goal, ctx.goal_timeout) => r.map_err(|e| client_stop(ctx, robot.id(), &format!("{verb}"), e)),
        _ = ctx.lost(robot.id()) => Err(Stop::Lost(format!("{} lost during {verb} (its liveliness token went away)", robot.id()))),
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

/// A deployer goal that must succeed; the Stinger's loss wins over the deployer's answer.
pub(super) async fn deployer_goal<A: serde::Serialize>(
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
        r = run_goal(d, verb, args, ctx.goal_timeout) => r,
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
