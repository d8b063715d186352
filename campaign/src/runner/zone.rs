//! A zone stop met mid-campaign (docs/fleet.md, "Zone stop"): a step that ended short because
//! a stopped zone holds its Stinger or the deployer with it waits until every zone holding them
//! is cleared, then the runner sends each robot the zone stopped its own `reset`, and the step
//! runs again. A step that failed with no zone holding either robot fails as before.

use std::time::{Duration, Instant};

use stinger_client::{ClientError, Robot, RoleRobot};
use stinger_fleet::campaign::{ActivityKind, ZoneWait};
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::support::SupportStatus;
use stinger_proto::mission::Phase;
use stinger_proto::wire::RejectCode;
use stinger_proto::zone::Fence;

use super::Ctx;

/// How often a stopped robot's status is asked while the campaign waits on its zone.
const ZONE_POLL: Duration = Duration::from_millis(250);

/// How long a robot may take to leave its stop once reset.
const RESET_SETTLE: Duration = Duration::from_secs(5);

/// How many times one step may be stopped by a zone and run again: each time needs an order
/// from a person, so more than this is a zone stopped and cleared in a loop, not traffic.
pub(super) const MAX_ZONE_STOPS: u32 = 8;

/// A robot a zone may stop, as the runner asks and resets it.
#[derive(Clone, Copy)]
pub(super) enum ZoneRobot<'a> {
    /// A Stinger.
    Stinger(&'a Robot),
    /// A deployment robot.
    Deployer(&'a RoleRobot),
    /// A support robot.
    Support(&'a RoleRobot),
}

impl ZoneRobot<'_> {
    fn id(&self) -> &str {
        match self {
            ZoneRobot::Stinger(r) => r.id(),
            ZoneRobot::Deployer(d) | ZoneRobot::Support(d) => d.keys().id(),
        }
    }

    /// The zone stop behind its stop, by its own status.
    async fn zone_stop(&self) -> Result<Option<Fence>, ClientError> {
        Ok(match self {
            ZoneRobot::Stinger(r) => r.status().await?.zone_stop,
            ZoneRobot::Deployer(d) => d.status::<DeployerStatus>().await?.zone_stop,
            ZoneRobot::Support(p) => p.status::<SupportStatus>().await?.zone_stop,
        })
    }

    /// Its own reset, then its stop left (`Ok(false)`: refused because a zone holds it again).
    async fn reset(&self) -> Result<bool, String> {
        let sent = match self {
            ZoneRobot::Stinger(r) => r.reset().await,
            ZoneRobot::Deployer(d) | ZoneRobot::Support(d) => d
                .command("reset", &stinger_proto::wire::NoArgs {})
                .await
                .map(|_| ()),
        };
        match sent {
            Ok(()) => {}
            Err(ClientError::Rejected(r)) if r.code == RejectCode::ZoneStopped => return Ok(false),
            // Not stopped any more (reset by someone else): nothing to do.
            Err(ClientError::Rejected(r)) if r.code == RejectCode::WrongPhase => return Ok(true),
            Err(e) => return Err(format!("reset {}: {e}", self.id())),
        }
        let settled = match self {
            ZoneRobot::Stinger(r) => r
                .wait_status("its stop to end", RESET_SETTLE, |s| {
                    !matches!(s.phase, Phase::EStop)
                })
                .await
                .map(|_| ()),
            ZoneRobot::Deployer(d) => d
                .wait_status("its stop to end", RESET_SETTLE, |s: &DeployerStatus| {
                    s.state != "e_stop"
                })
                .await
                .map(|_| ()),
            ZoneRobot::Support(p) => p
                .wait_status("its stop to end", RESET_SETTLE, |s: &SupportStatus| {
                    s.state != "e_stop"
                })
                .await
                .map(|_| ()),
        };
        settled
            .map(|()| true)
            .map_err(|e| format!("reset {}: {e}", self.id()))
    }
}

/// Waits out the zone stop behind any of `robots`' stops (their status's `zone_stop`) for the
/// site `site` of `stinger` (`None`: a robot serving no site, a support robot): `Ok(false)` if no zone stopped any of them (the step failed for
/// another reason), `Ok(true)` once each robot a zone stopped was reset (its reset is refused
/// until its zone is cleared; the wait is on the timeline and in the site's `zone_waits`);
/// `Err` when a zone stayed stopped past the campaign's `zone_wait`, or a robot's reset went
/// unanswered for longer than its `lost_after`.
pub(super) async fn wait_out_zone(
    ctx: &Ctx,
    stinger: Option<&str>,
    site: Option<&str>,
    robots: &[ZoneRobot<'_>],
) -> Result<bool, String> {
    let start_s = ctx.clock.now_s();
    let since = Instant::now();
    // Per robot, the zone stop behind its stop, and whether its reset went through.
    let mut held: Vec<Option<Fence>> = vec![None; robots.len()];
    let mut reset = vec![false; robots.len()];
    // Per robot, since when its reset has gone unanswered.
    let mut unheard: Vec<Option<Instant>> = vec![None; robots.len()];
    let mut first = true;
    loop {
        for ((r, seen), done) in robots.iter().zip(held.iter_mut()).zip(&reset) {
            if *done {
                continue;
            }
            if let Ok(Some(f)) = r.zone_stop().await {
                seen.get_or_insert(f);
            }
        }
        if first && held.iter().all(Option::is_none) {
            return Ok(false);
        }
        first = false;
        for (i, r) in robots.iter().enumerate() {
            if held[i].is_none() || reset[i] {
                continue;
            }
            match r.reset().await {
                Ok(done) => {
                    reset[i] = done;
                    unheard[i] = None;
                }
                // A robot out of reach for a moment (a link dropped, a router restarting) is
                // given the campaign's `lost_after` before its stop fails the step.
                Err(why) => {
                    let since = *unheard[i].get_or_insert_with(Instant::now);
                    if since.elapsed() > ctx.options.lost_after {
                        return Err(why);
                    }
                }
            }
        }
        if held.iter().zip(&reset).all(|(h, d)| h.is_none() || *d) {
            break;
        }
        if since.elapsed() > ctx.options.zone_wait {
            let zones: Vec<_> = held.iter().flatten().map(|f| f.zone.as_str()).collect();
            return Err(format!(
                "zone {} stayed stopped for {:.0} s (the campaign waits {:.0} s)",
                zones.join(", "),
                since.elapsed().as_secs_f64(),
                ctx.options.zone_wait.as_secs_f64()
            ));
        }
        tokio::time::sleep(ZONE_POLL).await;
    }
    let end_s = ctx.clock.now_s();
    let Some(fence) = held.iter().flatten().next().cloned() else {
        return Ok(false);
    };
    let mut stopped = Vec::new();
    for (r, seen) in robots.iter().zip(&held) {
        if seen.is_some() {
            ctx.record(r.id(), ActivityKind::ZoneStop, site, start_s, true);
            stopped.push(r.id().to_string());
        }
    }
    let words = format!(
        "zone {} (stopped by {}) cleared after {:.1} s; reset {}",
        fence.zone,
        fence.by,
        end_s - start_s,
        stopped.join(", ")
    );
    ctx.say(stinger.unwrap_or(robots[0].id()), &words);
    if let Some(stinger) = stinger {
        let wait = ZoneWait {
            zone: fence.zone,
            by: fence.by,
            robots: stopped,
            start_s,
            end_s,
        };
        ctx.with_result(stinger, |r| r.zone_waits.push(wait));
    }
    Ok(true)
}
