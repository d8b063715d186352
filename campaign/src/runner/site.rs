//! One site's procedure: the deployer's mine and arm checked, the Stinger picked up, placed,
//! braced (the hand-over between the two robots), the deployer freed, the holes drilled.

use stinger_client::{Robot, RoleRobot};
use stinger_fleet::campaign::{ActivityKind, Campaign, SiteRef};
use stinger_fleet::deployer::wire::{GripArgs, PlaceArgs};
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::robot::{PlacedPlan, RobotOutcome};
use stinger_proto::mission::Phase;
use stinger_proto::wire::GoalState;

use super::zone::{wait_out_zone, ZoneRobot};
use super::*;

/// Refuses to start against a deployer that plans in another mine than the campaign's (its
/// sites' sections and holes would not be the ones the campaign was checked against), or
/// with another arm than the campaign file gives it (its reach decides which sites brace).
pub(super) async fn check_mine(d: &RoleRobot, campaign: &Campaign) -> Result<()> {
    let theirs: DeployerStatus = d.status().await?;
    let arm = campaign.robots.arm_of(d.keys().id());
    anyhow::ensure!(
        theirs.arm == arm,
        "deployer {} plans with arm {:?}, not the {:?} this campaign gives it: start it with \
         the campaign's arm (deployment-robot {})",
        d.keys().id(),
        theirs.arm,
        arm,
        stinger_fleet::deployer::arm_flags(&arm).join(" ")
    );
    let Some(ours) = &campaign.mine_digest else {
        return Ok(());
    };
    anyhow::ensure!(
        &theirs.mine_digest == ours,
        "deployer {} works in mine {:?} (digest {}), not this campaign's {} (digest {ours}): \
         start it with --mine {}",
        d.keys().id(),
        theirs.mine,
        if theirs.mine_digest.is_empty() {
            "none"
        } else {
            &theirs.mine_digest
        },
        campaign.mine.display(),
        campaign.mine.display()
    );
    Ok(())
}

/// A deployer goes to the Stinger and grips it (`grip` drives there); a braced Stinger is
/// released into its grip.
pub(super) async fn pick_up(
    ctx: &Ctx,
    robot: &Robot,
    d: &RoleRobot,
    state: &mut StingerState,
    site: Option<&str>,
) -> Result<(), Stop> {
    let id = robot.id();
    deployer_goal(
        ctx,
        d,
        id,
        "grip",
        &GripArgs {
            stinger: id.to_string(),
        },
        site,
        ActivityKind::Grip,
    )
    .await?;
    let mut status = resend::ask(id, "status", || robot.status()).await.ok();
    // Stopped by a zone (at the depot, say, not knowing its station): waited out and reset
    // before its phase decides what comes next.
    if status.as_ref().is_some_and(|s| s.zone_stop.is_some()) {
        let robots = [ZoneRobot::Stinger(robot), ZoneRobot::Deployer(d)];
        wait_out_zone(ctx, Some(id), site, &robots)
            .await
            .map_err(Stop::Failed)?;
        status = resend::ask(id, "status", || robot.status()).await.ok();
    }
    let phase = status.map(|s| s.phase);
    if state.braced || !matches!(phase, Some(Phase::Stowed) | None) {
        let t = ctx.clock.now_s();
        ctx.say(id, "release (held)");
        let g = stinger_goal(ctx, robot, stinger_proto::mission::Command::Release).await;
        let ok = matches!(&g, Ok(g) if g.state == GoalState::Succeeded);
        ctx.record(id, ActivityKind::Release, site, t, ok);
        let g = g?;
        if g.state != GoalState::Succeeded {
            return Err(Stop::Failed(format!("release: {}", goal_words(&g))));
        }
        state.braced = false;
    }
    Ok(())
}

/// One site; `Ok` with the halt reason, if the drill halted short, once drilled.
pub(super) async fn run_site(
    ctx: &Ctx,
    robot: &Robot,
    site: &SiteRef,
    state: &mut StingerState,
) -> Result<Option<String>, Stop> {
    let id = robot.id();
    // 1. Onto a deployer, lifted.
    let c = match state.held_by.take() {
        Some(c) => c,
        None => {
            let since = ctx.clock.now_s();
            let taken = ctx.take_deployer().await;
            ctx.record_wait(id, since, "no deployment robot free");
            let Some(d) = taken else {
                return Err(Stop::Failed("no deployment robot left".into()));
            };
            let picked = pick_up(ctx, robot, &d, state, Some(&site.id)).await;
            let c = Carrier { d, lifted: false };
            if let Err(e) = picked {
                state.held_by = Some(c);
                return Err(e);
            }
            c
        }
    };
    let d = c.d;
    if !c.lifted {
        if let Err(e) = deployer_goal(
            ctx,
            &d,
            id,
            "lift",
            &stinger_proto::wire::NoArgs {},
            Some(&site.id),
            ActivityKind::Place,
        )
        .await
        {
            state.held_by = Some(Carrier { d, lifted: false });
            return Err(e);
        }
    }
    ctx.with_result(id, |r| r.deployer = Some(d.keys().id().to_string()));
    // 2. Placed at the site with a plan (or refused by the planner: still lifted).
    let placed = deployer_goal(
        ctx,
        &d,
        id,
        "place",
        &PlaceArgs {
            site: site.id.clone(),
            depth_m: Some(site.depth_m),
            thrust_n: Some(site.thrust_n),
            holes_rad: site.holes_rad.clone(),
        },
        Some(&site.id),
        ActivityKind::Place,
    )
    .await;
    let lifted = matches!(placed, Err(Stop::Skipped(_)));
    state.held_by = Some(Carrier { d, lifted });
    let plan: PlacedPlan = match placed? {
        RobotOutcome::Succeeded { plan: Some(p) } => p,
        other => return Err(Stop::Failed(format!("place ended without a plan: {other}"))),
    };
    ctx.with_result(id, |r| {
        r.planned_pose = Some(plan.pose);
        r.side_angles_rad = Some(plan.side_angles_rad);
        r.thrust_capacity_n = Some(plan.thrust_capacity_n);
    });
    // 3. Brace with the plan; the hand-over lets the deployer go.
    let t = ctx.clock.now_s();
    ctx.say(
        id,
        &format!("brace (capacity {:.0} N)", plan.thrust_capacity_n),
    );
    let brace = stinger_goal(ctx, robot, brace_command(&plan)).await;
    let ok = matches!(&brace, Ok(g) if g.state == GoalState::Succeeded);
    ctx.record(id, ActivityKind::Brace, Some(&site.id), t, ok);
    let brace = brace?;
    if brace.state != GoalState::Succeeded {
        return Err(Stop::Failed(format!("brace: {}", goal_words(&brace))));
    }
    state.braced = true;
    state.last_braced = Some(site.clone());
    if let Some(c) = state.held_by.take() {
        ctx.give_back(c.d);
    }
    if let Ok(s) = resend::ask(id, "status", || robot.status()).await {
        ctx.with_result(id, |r| r.brace_forces_n = Some(s.forces.leg_force_n));
    }
    // 4. Drill each hole, the thrust held under what the brace takes for that hole.
    holes::drill_holes(ctx, robot, site, &plan).await
}
