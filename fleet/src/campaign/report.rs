//! What a campaign did: one [`SiteResult`] per site and the [`CampaignReport`] with its table
//! (text) and JSON form, and the verdict (exit code 0 only when every site was drilled or
//! skipped with the planner's reason).

use serde::{Deserialize, Serialize};
use stinger_proto::fleet::Supply;
use stinger_proto::kinematics::BodyPose;

use super::timeline::{Activity, Wait};
use crate::traffic::check::{self, Tracks};
use crate::traffic::sim::{BlockSpan, HoldSpan};
use crate::traffic::zones::Drift;

/// How a site ended. The words are the goals' own (`docs/zenoh-interface.md`): `succeeded`
/// for a hole drilled to its depth, `halted` for a drill stopped safely short of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", tag = "outcome")]
pub enum SiteOutcome {
    /// The hole was drilled to its depth.
    Succeeded,
    /// The drill halted safely short of the depth.
    Halted {
        /// Why it stopped short.
        reason: String,
    },
    /// The planner refused the site: nowhere to brace.
    Skipped {
        /// The planner's reason.
        reason: String,
    },
    /// Something went wrong (a fault, a robot lost, a refusal, a time-out).
    Failed {
        /// What.
        reason: String,
    },
}

impl SiteOutcome {
    /// The outcome of a hole drilled: `succeeded`, or `halted` with the reason it stopped short.
    pub fn drilled(halted: Option<String>) -> SiteOutcome {
        match halted {
            None => SiteOutcome::Succeeded,
            Some(reason) => SiteOutcome::Halted { reason },
        }
    }

    /// One word: succeeded, halted, skipped, failed.
    pub fn word(&self) -> &'static str {
        match self {
            SiteOutcome::Succeeded => "succeeded",
            SiteOutcome::Halted { .. } => "halted",
            SiteOutcome::Skipped { .. } => "skipped",
            SiteOutcome::Failed { .. } => "failed",
        }
    }

    /// True when the drill ran at the site (to depth or halted short of it).
    pub fn was_drilled(&self) -> bool {
        matches!(self, SiteOutcome::Succeeded | SiteOutcome::Halted { .. })
    }

    /// True for an outcome the campaign accepts: drilled (to depth, or halted safely short
    /// with a reason), or skipped with a reason.
    pub fn is_acceptable(&self) -> bool {
        match self {
            SiteOutcome::Succeeded => true,
            SiteOutcome::Halted { reason } | SiteOutcome::Skipped { reason } => {
                !reason.trim().is_empty()
            }
            SiteOutcome::Failed { .. } => false,
        }
    }

    /// The outcome in words, with its reason.
    pub fn words(&self) -> String {
        match self {
            SiteOutcome::Succeeded => "succeeded".into(),
            SiteOutcome::Halted { reason } => format!("halted: {reason}"),
            SiteOutcome::Skipped { reason } => format!("skipped: {reason}"),
            SiteOutcome::Failed { reason } => format!("failed: {reason}"),
        }
    }
}

/// What happened at one site.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SiteResult {
    /// The site's id.
    pub site: String,
    /// Where it is along the tunnel, metres.
    pub station_m: f64,
    /// The Stinger that took it (`None`: nobody could).
    pub stinger: Option<String>,
    /// The deployment robot that placed it.
    pub deployer: Option<String>,
    /// The planner's body pose, section frame.
    pub planned_pose: Option<BodyPose>,
    /// The planner's side angles, left, right.
    pub side_angles_rad: Option<[f64; 2]>,
    /// The plan's thrust capacity, newtons.
    pub thrust_capacity_n: Option<f64>,
    /// Leg forces once braced (central, left, right), newtons.
    pub brace_forces_n: Option<[f64; 3]>,
    /// Thrust asked of the drill (the campaign's, held under the capacity), newtons.
    pub thrust_n: Option<f64>,
    /// Depth drilled, metres.
    pub depth_m: f64,
    /// When the Stinger took the site, campaign seconds.
    pub start_s: f64,
    /// When the site ended, campaign seconds.
    pub end_s: f64,
    /// Supplies brought to the Stinger while it was on the site.
    pub resupplies: Vec<Supply>,
    /// Each hole of the site's pattern, in order (one on the up axis without a pattern).
    #[serde(default)]
    pub holes: Vec<HoleResult>,
    /// The zone stops its robots waited out, in order.
    #[serde(default)]
    pub zone_waits: Vec<ZoneWait>,
    /// How it ended.
    pub outcome: SiteOutcome,
}

/// A zone stop that held a site's robots until it was cleared and they were reset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ZoneWait {
    /// The zone that held them (the first seen).
    pub zone: String,
    /// Who stopped it.
    pub by: String,
    /// The robots it held (each reset by the campaign once the zone was cleared).
    pub robots: Vec<String>,
    /// When the runner found them stopped, campaign seconds.
    pub start_s: f64,
    /// When they were reset, campaign seconds.
    pub end_s: f64,
}

/// One hole of a site: where it pointed, how deep it went, at what thrust, how it ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct HoleResult {
    /// Alignment from the body's up axis, radians.
    pub align_rad: f64,
    /// Depth drilled, metres (0 when not drilled).
    pub depth_m: f64,
    /// The thrust asked (the campaign's, held under this hole's capacity), newtons; `None`
    /// when the hole was not drilled.
    pub thrust_n: Option<f64>,
    /// This hole's thrust capacity from the brace (the planner's), newtons; `None` when the
    /// planner refused it.
    #[serde(default)]
    pub thrust_capacity_n: Option<f64>,
    /// The legs' forces (central, left, right) when the hole's drill goal was sent, newtons.
    #[serde(default)]
    pub forces_before_n: Option<[f64; 3]>,
    /// The legs' forces once it ended (the controller has given the brace its preload back).
    #[serde(default)]
    pub forces_after_n: Option<[f64; 3]>,
    /// `succeeded`, `halted: ...`, `refused: ...` (the planner's reason) or `failed: ...`.
    pub outcome: String,
}

impl SiteResult {
    /// A site that starts now with nothing known yet (failed until it says otherwise).
    pub fn begin(site: &str, station_m: f64, stinger: Option<&str>, start_s: f64) -> Self {
        SiteResult {
            site: site.into(),
            station_m,
            stinger: stinger.map(str::to_string),
            deployer: None,
            planned_pose: None,
            side_angles_rad: None,
            thrust_capacity_n: None,
            brace_forces_n: None,
            thrust_n: None,
            depth_m: 0.0,
            start_s,
            end_s: start_s,
            resupplies: Vec::new(),
            holes: Vec::new(),
            zone_waits: Vec::new(),
            outcome: SiteOutcome::Failed {
                reason: "not finished".into(),
            },
        }
    }

    /// Campaign seconds the site took.
    pub fn duration_s(&self) -> f64 {
        (self.end_s - self.start_s).max(0.0)
    }
}

/// The whole campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CampaignReport {
    /// The campaign's name.
    pub name: String,
    /// One result per site, in the campaign's order.
    pub sites: Vec<SiteResult>,
    /// What each robot did and when (campaign seconds).
    pub timeline: Vec<Activity>,
    /// Each span a robot waited and why (a braced Stinger in its way, no deployment robot
    /// free); each is a `wait` bar in the timeline too. Zone stops are in the sites'
    /// `zone_waits`.
    #[serde(default)]
    pub waits: Vec<Wait>,
    /// The fleet's time scale (campaign seconds per wall second, nominal).
    pub time_scale: f64,
    /// Campaign seconds from start to end.
    pub campaign_s: f64,
    /// Wall-clock seconds from start to end.
    pub wall_s: f64,
    /// Each Stinger's link as the campaign saw it: outages, events received.
    #[serde(default)]
    pub links: Vec<StingerLink>,
    /// Each deployment and support robot's track (campaign seconds, station, zone or refuge),
    /// from its status publications: a point at its first status, each place entered, each
    /// start and stop.
    #[serde(default)]
    pub tracks: Tracks,
    /// Each Stinger's spans with its legs out at a station (blocking the lane), from its
    /// status.
    #[serde(default)]
    pub blocks: Vec<BlockSpan>,
    /// The traffic rules checked from `tracks` and `blocks` alone.
    #[serde(default)]
    pub traffic: TrafficFindings,
    /// The zone leases the deployment and support robots held (`--reserve-zones`), from their
    /// status (`zones_held`): robot, zone (`resource`), from and to, campaign seconds.
    #[serde(default)]
    pub leases: Vec<HoldSpan>,
}

/// How close to a Stinger a robot stands when it works at it (grips, sets down, lifts it:
/// the deployer's station is the Stinger's), metres.
pub const AT_STINGER_M: f64 = 0.05;

/// The traffic rules (docs/fleet.md, "Traffic") checked from a campaign's tracks and blocks:
/// each breach in words. The robots do not reserve zones yet, so a campaign with several
/// mobile robots may show some: this is where to read them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TrafficFindings {
    /// Two robots in one zone's lane at once.
    pub shared_lanes: Vec<String>,
    /// A robot driving past (or into) a braced Stinger.
    pub passed_braced: Vec<String>,
    /// A robot that reserves zones standing or driving in a lane zone without its lease.
    #[serde(default)]
    pub unleased: Vec<String>,
}

impl TrafficFindings {
    /// The rules checked over `tracks`, `blocks` and `leases` up to `end_s`, on `drift`.
    pub fn check(
        tracks: &Tracks,
        blocks: &[BlockSpan],
        leases: &[HoldSpan],
        end_s: f64,
        drift: &Drift,
    ) -> Self {
        TrafficFindings {
            shared_lanes: check::shared_lanes_of(tracks, end_s, drift),
            passed_braced: check::passed_braced_of(tracks, blocks, Some(AT_STINGER_M)),
            unleased: check::unleased_of(tracks, leases, drift),
        }
    }
}

/// One Stinger's link over the campaign: when its liveliness token went and came back, and the
/// events the campaign received from it (numbered from 0 per run of its agent).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct StingerLink {
    /// The Stinger.
    pub stinger: String,
    /// Its token's absences (campaign seconds; `back_s` none when it never came back).
    pub outages: Vec<Outage>,
    /// Events received (duplicates not counted).
    pub events: u64,
    /// The highest event number received in the agent's latest run.
    pub last_seq: Option<u64>,
    /// Event numbers received twice.
    pub duplicates: u64,
    /// Event numbers never received below `last_seq` (in the latest run).
    pub gaps: u64,
    /// Events Zenoh reported lost for good (gone from the agent's history).
    pub missed: u64,
    /// Runs of its agent seen (a restarted agent numbers its events from 0 again).
    pub runs: u32,
    /// True when it was out of the campaign (gone longer than the campaign waits).
    pub lost: bool,
}

/// A time a Stinger's liveliness token was gone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Outage {
    /// Campaign seconds when it went.
    pub gone_s: f64,
    /// Campaign seconds when it came back.
    pub back_s: Option<f64>,
}

impl CampaignReport {
    /// True when every site was drilled or skipped with a reason.
    pub fn succeeded(&self) -> bool {
        !self.sites.is_empty() && self.sites.iter().all(|s| s.outcome.is_acceptable())
    }

    /// Sites per outcome: (drilled: succeeded or halted, skipped, failed).
    pub fn counts(&self) -> (usize, usize, usize) {
        let n = |w: &str| self.sites.iter().filter(|s| s.outcome.word() == w).count();
        (n("succeeded") + n("halted"), n("skipped"), n("failed"))
    }

    /// Sites whose hole was drilled to its depth.
    pub fn succeeded_count(&self) -> usize {
        self.sites
            .iter()
            .filter(|s| s.outcome == SiteOutcome::Succeeded)
            .count()
    }

    /// Campaign seconds per wall second, as achieved.
    pub fn speed_ratio(&self) -> f64 {
        if self.wall_s > 0.0 {
            self.campaign_s / self.wall_s
        } else {
            0.0
        }
    }

    /// Each robot's time waiting (longest first), with its longest wait's reason; empty
    /// when nobody waited.
    pub fn waits_line(&self) -> String {
        let mut per: Vec<(&str, f64, &Wait)> = Vec::new();
        for w in &self.waits {
            let d = w.end_s - w.start_s;
            match per.iter_mut().find(|(r, _, _)| *r == w.robot) {
                Some((_, total, longest)) => {
                    *total += d;
                    if d > longest.end_s - longest.start_s {
                        *longest = w;
                    }
                }
                None => per.push((&w.robot, d, w)),
            }
        }
        if per.is_empty() {
            return String::new();
        }
        per.sort_by(|a, b| b.1.total_cmp(&a.1));
        let each: Vec<String> = per
            .iter()
            .map(|(r, total, w)| format!("{r} {total:.0} s (longest: {})", w.why))
            .collect();
        format!("waits: {}\n", each.join("; "))
    }

    /// The table per site, for people.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let dash = || "-".to_string();
        out.push_str(&format!(
            "{:<8} {:<7} {:>7} {:<22} {:>16} {:>7} {:>6} {:>8} {:<10} outcome\n",
            "site",
            "stinger",
            "station",
            "planned pose x,y,yaw",
            "brace C/L/R (N)",
            "cap (N)",
            "depth",
            "time (s)",
            "resupply"
        ));
        for s in &self.sites {
            let pose = s.planned_pose.map_or_else(dash, |p| {
                format!("{:.2},{:.2},{:.1}deg", p.x_m, p.y_m, p.yaw_rad.to_degrees())
            });
            let forces = s
                .brace_forces_n
                .map_or_else(dash, |f| format!("{:.0}/{:.0}/{:.0}", f[0], f[1], f[2]));
            let cap = s.thrust_capacity_n.map_or_else(dash, |c| format!("{c:.0}"));
            let supplies = if s.resupplies.is_empty() {
                dash()
            } else {
                s.resupplies
                    .iter()
                    .map(|x| x.name())
                    .collect::<Vec<_>>()
                    .join(",")
            };
            out.push_str(&format!(
                "{:<8} {:<7} {:>7.1} {:<22} {:>16} {:>7} {:>4.0}mm {:>8.1} {:<10} {}\n",
                s.site,
                s.stinger.as_deref().unwrap_or("-"),
                s.station_m,
                pose,
                forces,
                cap,
                s.depth_m * 1000.0,
                s.duration_s(),
                supplies,
                s.outcome.words()
            ));
            for (i, h) in s.holes.iter().enumerate().filter(|_| s.holes.len() > 1) {
                let thrust = h.thrust_n.map_or_else(dash, |t| format!("{t:.0} N"));
                let legs = |f: Option<[f64; 3]>| {
                    f.map_or_else(dash, |f| format!("{:.0}/{:.0}/{:.0}", f[0], f[1], f[2]))
                };
                out.push_str(&format!(
                    "  hole {i} {:+5.1}deg {:>4.0}mm at {thrust}, legs {} -> {} N: {}\n",
                    h.align_rad.to_degrees(),
                    h.depth_m * 1000.0,
                    legs(h.forces_before_n),
                    legs(h.forces_after_n),
                    h.outcome
                ));
            }
        }
        let (d, k, f) = self.counts();
        let ok = self.succeeded_count();
        let halted = d - ok;
        out.push_str(&format!(
            "campaign {}: {ok} succeeded, {halted} halted, {k} skipped, {f} failed; {:.0} s of campaign time in {:.1} s of wall clock ({:.0}x real time)\n",
            self.name,
            self.campaign_s,
            self.wall_s,
            self.speed_ratio()
        ));
        out.push_str(&self.waits_line());
        let t = &self.traffic;
        if !t.shared_lanes.is_empty() || !t.passed_braced.is_empty() || !t.unleased.is_empty() {
            out.push_str(&format!(
                "traffic: {} times two robots shared a lane, {} drives past a braced Stinger, \
                 {} points in a lane without its lease (each in the JSON report's traffic)\n",
                t.shared_lanes.len(),
                t.passed_braced.len(),
                t.unleased.len()
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn site(outcome: SiteOutcome) -> SiteResult {
        let mut s = SiteResult::begin("A", 10.0, Some("s1"), 5.0);
        s.end_s = 65.0;
        s.outcome = outcome;
        s
    }

    fn report(sites: Vec<SiteResult>) -> CampaignReport {
        CampaignReport {
            links: Vec::new(),
            tracks: Default::default(),
            blocks: Vec::new(),
            traffic: Default::default(),
            leases: Vec::new(),
            name: "t".into(),
            sites,
            timeline: vec![],
            waits: Vec::new(),
            time_scale: 50.0,
            campaign_s: 100.0,
            wall_s: 2.0,
        }
    }

    #[test]
    fn the_verdict_accepts_drilled_and_reasoned_skips_only() {
        let drilled = site(SiteOutcome::Succeeded);
        let halted = site(SiteOutcome::drilled(Some("bit worn".into())));
        assert!(report(vec![drilled.clone(), halted]).succeeded());
        let skipped = site(SiteOutcome::Skipped {
            reason: "too wide: 3.1 m".into(),
        });
        assert!(report(vec![drilled.clone(), skipped]).succeeded());
        let silent = site(SiteOutcome::Skipped { reason: " ".into() });
        assert!(!report(vec![drilled.clone(), silent]).succeeded());
        let failed = site(SiteOutcome::Failed {
            reason: "fault".into(),
        });
        assert!(!report(vec![drilled, failed]).succeeded());
        assert!(!report(vec![]).succeeded());
    }

    #[test]
    fn the_table_has_a_row_per_site_with_its_reason_and_the_totals() {
        let mut a = site(SiteOutcome::Succeeded);
        a.brace_forces_n = Some([281.0, 140.0, 141.0]);
        a.depth_m = 0.05;
        a.resupplies = vec![Supply::Battery];
        let mut b = site(SiteOutcome::Skipped {
            reason: "too wide".into(),
        });
        b.site = "B".into();
        let r = report(vec![a, b]);
        let t = r.table();
        assert_eq!(t.lines().count(), 4, "{t}");
        assert!(t.contains("281/140/141") && t.contains("battery"), "{t}");
        assert!(t.contains("skipped: too wide"), "{t}");
        assert!(
            t.contains("1 succeeded, 0 halted, 1 skipped, 0 failed") && t.contains("50x"),
            "{t}"
        );
        let back: CampaignReport =
            serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
        assert_eq!(back, r);
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(
            json["sites"][0]["outcome"]["outcome"], "succeeded",
            "{json}"
        );
    }

    #[test]
    fn the_table_says_who_waited_how_long_and_why() {
        let mut r = report(vec![site(SiteOutcome::Succeeded)]);
        assert!(!r.table().contains("waits:"), "nobody waited");
        let wait = |robot: &str, start_s: f64, end_s: f64, why: &str| Wait {
            robot: robot.into(),
            start_s,
            end_s,
            why: why.into(),
        };
        r.waits = vec![
            wait("s1", 0.0, 10.0, "no deployment robot free"),
            wait("s2", 5.0, 105.0, "behind s1, braced at 30.0 m"),
            wait("s1", 20.0, 50.0, "behind s2, braced at 12.0 m"),
        ];
        assert_eq!(
            r.waits_line(),
            "waits: s2 100 s (longest: behind s1, braced at 30.0 m); \
             s1 40 s (longest: behind s2, braced at 12.0 m)\n"
        );
        assert!(r.table().contains(&r.waits_line()));
    }
}
