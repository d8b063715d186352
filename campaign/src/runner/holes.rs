//! A site's holes from one brace: each hole the planner accepted from the placed brace
//! (`PlacedPlan::holes`), drilled at its own capacity, the controller giving the preload back
//! after each; the report's `holes` row per hole.

use stinger_client::Robot;
use stinger_fleet::campaign::{ActivityKind, HoleResult, SiteRef};
use stinger_fleet::robot::PlacedPlan;
use stinger_proto::mission::{DrillArgs, GoalOutcome};
use stinger_proto::wire::GoalState;

use super::{goal_words, stinger_goal, Ctx, Stop};

/// The site's holes from one brace (the controller gives the preload back after each): each
/// hole the planner accepted, at `min(thrust, its capacity)`; a hole it refused is not drilled.
/// `Ok` with the first halt's reason, if a hole halted short; a hole that fails ends the site.
pub(super) async fn drill_holes(
    ctx: &Ctx,
    robot: &Robot,
    site: &SiteRef,
    plan: &PlacedPlan,
) -> Result<Option<String>, Stop> {
    let id = robot.id();
    let holes: Vec<(Option<f64>, Result<f64, String>)> = if plan.holes.is_empty() {
        vec![(None, Ok(plan.thrust_capacity_n))]
    } else {
        plan.holes
            .iter()
            .map(|h| {
                let cap = h.thrust_capacity_n.ok_or_else(|| {
                    h.refused
                        .clone()
                        .unwrap_or_else(|| "no capacity for it".into())
                });
                (Some(h.align_rad), cap)
            })
            .collect()
    };
    let mut first_halt = None;
    let mut drilled_any = false;
    for (align_rad, capacity) in holes {
        let mut hole = HoleResult {
            align_rad: align_rad.unwrap_or(0.0),
            depth_m: 0.0,
            thrust_n: None,
            thrust_capacity_n: capacity.as_ref().ok().copied(),
            forces_before_n: None,
            forces_after_n: None,
            outcome: String::new(),
        };
        let capacity = match capacity {
            Ok(c) => c,
            Err(why) => {
                ctx.say(id, &format!("hole refused: {why}"));
                hole.outcome = format!("refused: {why}");
                ctx.with_result(id, |r| r.holes.push(hole));
                continue;
            }
        };
        hole.forces_before_n = leg_forces(robot).await;
        let result = drill_one(ctx, robot, site, align_rad, capacity).await;
        if !matches!(result, Err(Stop::Lost(_))) {
            hole.forces_after_n = leg_forces(robot).await;
        }
        let (depth, thrust, r) = match result {
            Ok((depth, thrust, halted)) => (depth, Some(thrust), Ok(halted)),
            Err(e) => (0.0, None, Err(e)),
        };
        hole.depth_m = depth;
        hole.thrust_n = thrust;
        hole.outcome = match &r {
            Ok(None) => "succeeded".into(),
            Ok(Some(h)) => format!("halted: {h}"),
            Err(Stop::Skipped(e) | Stop::Failed(e) | Stop::Lost(e)) => format!("failed: {e}"),
        };
        ctx.with_result(id, |r| {
            r.holes.push(hole);
            r.depth_m = r.depth_m.max(depth);
        });
        match r {
            Ok(halted) => {
                drilled_any = true;
                first_halt = first_halt.or(halted);
            }
            Err(e) => return Err(e),
        }
    }
    if !drilled_any {
        return Err(Stop::Failed(
            "the planner refused every hole of the pattern from this brace".into(),
        ));
    }
    Ok(first_halt)
}

/// The legs' forces now, by the Stinger's status (`None` if it does not answer).
async fn leg_forces(robot: &Robot) -> Option<[f64; 3]> {
    crate::resend::ask(robot.id(), "status", || robot.status())
        .await
        .ok()
        .map(|s| s.forces.leg_force_n)
}

/// One hole: `Ok` with its depth, the thrust asked and the halt reason, if it halted short.
async fn drill_one(
    ctx: &Ctx,
    robot: &Robot,
    site: &SiteRef,
    align_rad: Option<f64>,
    capacity_n: f64,
) -> Result<(f64, f64, Option<String>), Stop> {
    let id = robot.id();
    let thrust = site.thrust_n.min(capacity_n);
    ctx.with_result(id, |r| r.thrust_n = Some(thrust));
    let t = ctx.clock.now_s();
    ctx.say(
        id,
        &format!(
            "drill {:.0} mm at {thrust:.0} N{}",
            site.depth_m * 1000.0,
            align_rad.map_or_else(String::new, |a| format!(", {:+.1} deg", a.to_degrees()))
        ),
    );
    let drill = stinger_goal(
        ctx,
        robot,
        stinger_proto::mission::Command::Drill(DrillArgs {
            depth_m: site.depth_m,
            thrust_n: thrust,
            align_rad,
        }),
    )
    .await;
    let ok = matches!(&drill, Ok(g) if matches!(g.state, GoalState::Succeeded | GoalState::Halted));
    ctx.record(id, ActivityKind::Drill, Some(&site.id), t, ok);
    let drill = drill?;
    let depth = match drill.outcome {
        Some(GoalOutcome::Halted { depth_m, .. }) => depth_m,
        _ => robot
            .status()
            .await
            .map(|s| s.drill_depth_m)
            .unwrap_or(site.depth_m),
    };
    match drill.state {
        GoalState::Succeeded => Ok((depth, thrust, None)),
        GoalState::Halted => Ok((depth, thrust, Some(goal_words(&drill)))),
        _ => Err(Stop::Failed(format!("drill: {}", goal_words(&drill)))),
    }
}
