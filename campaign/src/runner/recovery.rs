//! A Stinger whose site failed, recovered (reset, gripped, released into the grip), one parked
//! at the last site it braced at, a deployer freed or retired.

use std::time::Duration;

use stinger_client::{Robot, RoleRobot};
use stinger_fleet::campaign::{ActivityKind, SiteRef};
use stinger_fleet::deployer::wire::{GripArgs, PlaceArgs};
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::robot::RobotOutcome;
use stinger_proto::mission::Phase;
use stinger_proto::wire::GoalState;

use super::zone::{wait_out_zone, ZoneRobot};
use super::*;

/// Puts a carried Stinger back at the last site it braced at and braces it there (the
/// hand-over frees the deployer).
pub(super) async fn park(ctx: &Ctx, robot: &Robot, state: &mut StingerState) -> Result<(), String> {
    let site = state
        .last_braced
        .clone()
        .ok_or("it braced nowhere in this campaign")?;
    let c = state.held_by.take().ok_or("not carried")?;
    let id = robot.id();
    if !c.lifted {
        if let Err(e) = deployer_goal(
            ctx,
            &c.d,
            id,
            "lift",
            &stinger_proto::wire::NoArgs {},
            None,
            ActivityKind::Place,
        )
        .await
        {
            state.held_by = Some(c);
            return Err(stop_words(e));
        }
    }
    let placed = deployer_goal(
        ctx,
        &c.d,
        id,
        "place",
        &PlaceArgs {
            site: site.id.clone(),
            depth_m: Some(site.depth_m),
            thrust_n: Some(site.thrust_n),
            holes_rad: Vec::new(),
        },
        None,
        ActivityKind::Place,
    )
    .await;
    state.held_by = Some(Carrier {
        d: c.d,
        lifted: false,
    });
    let plan = match placed.map_err(stop_words)? {
        RobotOutcome::Succeeded { plan: Some(p) } => p,
        other => return Err(format!("place ended without a plan: {other}")),
    };
    let g = stinger_goal(ctx, robot, brace_command(&plan))
        .await
        .map_err(stop_words)?;
    if g.state != GoalState::Succeeded {
        return Err(format!("brace: {}", goal_words(&g)));
    }
    state.braced = true;
    if let Some(c) = state.held_by.take() {
        ctx.give_back(c.d);
    }
    Ok(())
}

/// A free deployer, gripping Stinger `id` for its recovery; freed again if the grip fails.
pub(super) async fn recovery_grip(
    ctx: &Ctx,
    id: &str,
    site: &SiteRef,
) -> Result<RoleRobot, String> {
    let d = ctx
        .take_deployer()
        .await
        .ok_or("no deployment robot left")?;
    let grip = deployer_goal(
        ctx,
        &d,
        id,
        "grip",
        &GripArgs {
            stinger: id.to_string(),
        },
        Some(&site.id),
        ActivityKind::Grip,
    )
    .await;
    if let Err(e) = grip {
        free_deployer(ctx, d).await;
        return Err(stop_words(e));
    }
    Ok(d)
}

/// Recovers a Stinger whose site failed: reset (if it faulted; a fault whose cause persists
/// leaves it where it is, no deployer tied to it), then a deployer grips it (one still holding
/// it after a refused hand-over has gripped again by itself) and it is released into the grip;
/// it stays on the deployer for its next site. `Ok` with what the report should add to the
/// site's reason (a hold after a slip), if anything.
pub(super) async fn recover(
    ctx: &Ctx,
    robot: &Robot,
    site: &SiteRef,
    state: &mut StingerState,
) -> Result<Option<String>, String> {
    let id = robot.id();
    if !ctx.is_alive(id) {
        return Err(format!("{id} is gone"));
    }
    let t = ctx.clock.now_s();
    ctx.say(id, "recovering");
    let failed = |why: String| {
        ctx.record(id, ActivityKind::Recover, Some(&site.id), t, false);
        why
    };
    let status = resend::ask(id, "status", || robot.status())
        .await
        .map_err(|e| failed(e.to_string()))?;
    // A slip while nobody held it: a deployer grips it before anything else moves (its reset
    // is refused until then).
    let hold = status
        .needs
        .iter()
        .any(|n| n.supply == stinger_proto::fleet::Supply::Hold);
    let mut note = None;
    if hold {
        ctx.say(
            id,
            "slipped while unheld: a deployment robot grips it first",
        );
        let d = match state.held_by.take() {
            Some(c) => c.d,
            None => recovery_grip(ctx, id, site)
                .await
                .map_err(|e| failed(format!("hold: {e}")))?,
        };
        note = Some(format!(
            "it slipped while nobody held it: {} gripped it before anything moved",
            d.keys().id()
        ));
        // Gripping now: the release below goes into this grip.
        state.held_by = Some(Carrier { d, lifted: false });
        robot
            .wait_status("the hold to be met", Duration::from_secs(5), |s| {
                !s.needs
                    .iter()
                    .any(|n| n.supply == stinger_proto::fleet::Supply::Hold)
            })
            .await
            .map_err(|e| failed(format!("hold: {e}")))?;
    }
    if status.zone_stop.is_some() {
        // A zone's stop: its reset waits for the zone's clear.
        let robots = [ZoneRobot::Stinger(robot)];
        wait_out_zone(ctx, Some(id), Some(&site.id), &robots)
            .await
            .map_err(|e| failed(format!("reset: {e}")))?;
    } else if matches!(status.phase, Phase::Fault | Phase::EStop) {
        robot
            .reset()
            .await
            .map_err(|e| failed(format!("reset: {e}")))?;
        robot
            .wait_status("the fault to clear", Duration::from_secs(5), |s| {
                !matches!(s.phase, Phase::Fault | Phase::EStop)
            })
            .await
            .map_err(|e| failed(format!("reset: {e}")))?;
    }
    let phase = resend::ask(id, "status", || robot.status()).await;
    if matches!(phase.map(|s| s.phase), Ok(Phase::Stowed)) {
        // Nothing out: it stays as it is (on its deployer, if one carries it).
        state.braced = false;
        ctx.record(id, ActivityKind::Recover, Some(&site.id), t, true);
        return Ok(note);
    }
    let d = match state.held_by.take() {
        Some(c) => c.d,
        None => recovery_grip(ctx, id, site).await.map_err(failed)?,
    };
    match stinger_goal(ctx, robot, stinger_proto::mission::Command::Release).await {
        Ok(g) if g.state == GoalState::Succeeded => {}
        Ok(g) => {
            state.held_by = Some(Carrier { d, lifted: false });
            return Err(failed(format!("release: {}", goal_words(&g))));
        }
        Err(e) => {
            free_deployer(ctx, d).await;
            return Err(failed(stop_words(e)));
        }
    }
    state.braced = false;
    state.held_by = Some(Carrier { d, lifted: false });
    ctx.record(id, ActivityKind::Recover, Some(&site.id), t, true);
    Ok(note.map(|n| format!("{n}, then reset and released into the grip")))
}

/// A deployer whose Stinger is gone or stuck: abort what it does, reset it, back to the pool;
/// unless it still holds the Stinger (lost mid-release, say), which it must not drop: then it
/// stays, holding, out of the campaign, until people set the Stinger down.
pub(super) async fn free_deployer(ctx: &Ctx, d: RoleRobot) {
    let empty = stinger_proto::wire::NoArgs {};
    let _ = d.command("abort", &empty).await;
    let _ = d.command("reset", &empty).await;
    match resend::ask(d.keys().id(), "status", || d.status::<DeployerStatus>()).await {
        Ok(s) if s.holding.is_some() => {
            let held = s.holding.map(|h| h.stinger).unwrap_or_default();
            ctx.retire_deployer(
                &d,
                &format!("it holds {held}, which is gone; it keeps holding"),
            );
        }
        _ => {
            ctx.say(d.keys().id(), "freed");
            ctx.give_back(d);
        }
    }
}
