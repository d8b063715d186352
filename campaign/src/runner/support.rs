//! The support robots over a campaign: their resupplies go to the site their Stinger is on,
//! their busy spells onto the timeline, and one stopped by a zone is reset once it is cleared.

use std::sync::Arc;

use stinger_client::{ClientError, RoleRobot};
use stinger_fleet::campaign::ActivityKind;
use stinger_fleet::robot::{RobotEvent, RobotEventMessage};

use super::{zone, Ctx};

/// A support robot's events: resupplies go to the site their Stinger is on, its busy spells
/// onto the timeline.
pub(super) async fn follow_support(ctx: Arc<Ctx>, peer: RoleRobot) {
    // The history before the campaign started is not the campaign's.
    let before = peer
        .recent_events::<RobotEventMessage>()
        .await
        .ok()
        .and_then(|v| v.iter().map(|m| m.seq).max());
    let Ok(mut events) = peer.events::<RobotEventMessage>().await else {
        return;
    };
    let mut open: Option<(ActivityKind, f64)> = None;
    loop {
        let m = match events.next().await {
            Ok(m) => m,
            Err(ClientError::EventsMissed { .. }) => continue,
            Err(_) => break,
        };
        if before.is_some_and(|b| m.seq <= b) {
            continue;
        }
        match &m.event {
            RobotEvent::Resupplied {
                stinger, supplies, ..
            } => {
                ctx.say(peer.keys().id(), &m.text);
                let supplies = supplies.clone();
                ctx.with_result(stinger, |r| r.resupplies.extend(supplies));
            }
            // Stopped by a zone: reset once it is cleared, so it serves the Stingers again.
            RobotEvent::Zone(z) if z.stopped_now => {
                let robots = [zone::ZoneRobot::Support(&peer)];
                if let Err(why) = zone::wait_out_zone(&ctx, None, None, &robots).await {
                    ctx.say(peer.keys().id(), &format!("left stopped: {why}"));
                }
            }
            RobotEvent::StateChanged { to, .. } => {
                if let Some((kind, t)) = open.take() {
                    ctx.record(peer.keys().id(), kind, None, t, true);
                }
                // The support robot's states (docs/fleet.md, "The support robot").
                let kind = match to.as_str() {
                    "resupplying" | "waiting" | "restocking" => Some(ActivityKind::Resupply),
                    "driving" => Some(ActivityKind::Travel),
                    _ => None,
                };
                open = kind.map(|k| (k, ctx.clock.now_s()));
            }
            _ => {}
        }
    }
}
