//! The robots' tracks over a campaign (`docs/fleet.md`, "The report"): each deployment and
//! support robot's station and place (zone or refuge) from its status publications, and each
//! Stinger's spans with its legs out at a station, so the traffic rules can be checked from
//! the report alone ([`TrafficFindings`]).
//!
//! A track is sampled at the robots' status rate (about 10 Hz of wall clock, so every 5 s of
//! campaign time at 50x): a robot that crosses a short stretch between two samples is seen on
//! either side of it, not in it. The checks are as good as that.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use stinger_client::{Robot, RoleRobot};
use stinger_fleet::campaign::TrafficFindings;
use stinger_fleet::deployer::DeployerStatus;
use stinger_fleet::support::SupportStatus;
use stinger_fleet::traffic::check::Tracks;
use stinger_fleet::traffic::sim::{BlockSpan, HoldSpan, TrackPoint};
use stinger_fleet::traffic::zones::Drift;
use stinger_proto::mission::Phase;
use tokio::task::JoinHandle;

use crate::clock::Clock;

/// A move shorter than this is standing still, metres.
const STILL_M: f64 = 0.01;

/// What the recorder heard so far.
#[derive(Debug, Default)]
struct Heard {
    tracks: Tracks,
    blocks: Vec<BlockSpan>,
    /// Zone leases ended, and those held now by (robot, zone) since when.
    leases: Vec<HoldSpan>,
    holding: BTreeMap<(String, String), f64>,
}

impl Heard {
    /// Robot `robot` is at `station_m` at `time_s`: a point when it moved or changed place.
    fn at(&mut self, robot: &str, time_s: f64, station_m: f64, drift: &Drift) {
        let place = drift.name_of(drift.place_of(station_m)).to_string();
        let track = self.tracks.entry(robot.to_string()).or_default();
        let new = match track.last() {
            None => true,
            Some(last) => (station_m - last.station_m).abs() > STILL_M || last.place != place,
        };
        if new {
            track.push(TrackPoint {
                time_s,
                station_m,
                place,
            });
        }
    }

    /// Robot `robot` holds the leases `zones` at `time_s` (its status's `zones_held`): a span
    /// opens for each new one and closes for each gone.
    fn leases(&mut self, robot: &str, time_s: f64, zones: &[String]) {
        let gone: Vec<(String, String)> = self
            .holding
            .keys()
            .filter(|(r, z)| r == robot && !zones.contains(z))
            .cloned()
            .collect();
        for key in gone {
            if let Some(from_s) = self.holding.remove(&key) {
                self.leases.push(HoldSpan {
                    robot: key.0,
                    resource: key.1,
                    from_s,
                    to_s: time_s,
                });
            }
        }
        for z in zones {
            self.holding
                .entry((robot.to_string(), z.clone()))
                .or_insert(time_s);
        }
    }

    /// Every lease span, those still held closed at `end_s`, by start.
    fn lease_spans(&mut self, end_s: f64) -> Vec<HoldSpan> {
        let mut spans = std::mem::take(&mut self.leases);
        for ((robot, resource), from_s) in std::mem::take(&mut self.holding) {
            spans.push(HoldSpan {
                robot,
                resource,
                from_s,
                to_s: end_s.max(from_s),
            });
        }
        spans.sort_by(|a, b| a.from_s.total_cmp(&b.from_s));
        spans
    }

    /// Stinger `stinger` has its legs out at `station` (`None`: stowed, held or not placed).
    fn legs(&mut self, stinger: &str, time_s: f64, station: Option<f64>) {
        let open = self
            .blocks
            .iter_mut()
            .find(|b| b.stinger == stinger && b.to_s.is_none());
        if let Some(b) = open {
            if station.is_some_and(|at| (b.station_m - at).abs() <= STILL_M) {
                return;
            }
            b.to_s = Some(time_s);
        }
        if let Some(at) = station {
            self.blocks.push(BlockSpan {
                stinger: stinger.to_string(),
                station_m: at,
                from_s: time_s,
                to_s: None,
            });
        }
    }
}

/// Where a Stinger blocks the lane: its station while its legs are out.
fn blocking_at(phase: Phase, station_m: Option<f64>) -> Option<f64> {
    match phase {
        Phase::Stowed | Phase::Held => None,
        _ => station_m,
    }
}

/// Follows a deployment or support robot's status (`T`, its station and zone leases by
/// `read`) into its track and lease spans; `None` (logged) when its status cannot be followed.
async fn follow_mover<T: serde::de::DeserializeOwned + Send + 'static>(
    robot: &RoleRobot,
    heard: Arc<Mutex<Heard>>,
    drift: &Drift,
    clock: Clock,
    read: fn(&T) -> (f64, &[String]),
) -> Option<JoinHandle<()>> {
    let id = robot.keys().id().to_string();
    let mut rx = match robot.statuses::<T>().await {
        Ok(rx) => rx,
        Err(e) => {
            tracing::warn!("no track of {id}: {e}");
            return None;
        }
    };
    let drift = drift.clone();
    Some(tokio::spawn(async move {
        while let Ok(st) = rx.next().await {
            let (station_m, zones) = read(&st);
            if let Ok(mut h) = heard.lock() {
                let now = clock.now_s();
                h.at(&id, now, station_m, &drift);
                h.leases(&id, now, zones);
            }
        }
    }))
}

/// Follows the robots' status publications for their tracks until [`TrackRecorder::finish`].
pub(super) struct TrackRecorder {
    heard: Arc<Mutex<Heard>>,
    drift: Drift,
    tasks: Vec<JoinHandle<()>>,
}

impl TrackRecorder {
    /// Subscribes to every robot's status; a robot whose status cannot be followed has no
    /// track (logged).
    pub(super) async fn start(
        drift: &Drift,
        clock: Clock,
        stingers: &[Robot],
        deployers: &[RoleRobot],
        supports: &[RoleRobot],
    ) -> Self {
        let heard = Arc::new(Mutex::new(Heard::default()));
        let mut tasks = Vec::new();
        for s in stingers {
            match s.statuses().await {
                Ok(mut rx) => {
                    let (id, heard) = (s.id().to_string(), heard.clone());
                    tasks.push(tokio::spawn(async move {
                        while let Ok(st) = rx.next().await {
                            let at = blocking_at(st.phase, st.station_m);
                            if let Ok(mut h) = heard.lock() {
                                h.legs(&id, clock.now_s(), at);
                            }
                        }
                    }));
                }
                Err(e) => tracing::warn!("no track of {}: {e}", s.id()),
            }
        }
        for d in deployers {
            tasks.extend(
                follow_mover(d, heard.clone(), drift, clock, |s: &DeployerStatus| {
                    (s.station_m, &s.zones_held)
                })
                .await,
            );
        }
        for p in supports {
            tasks.extend(
                follow_mover(p, heard.clone(), drift, clock, |s: &SupportStatus| {
                    (s.station_m, &s.zones_held)
                })
                .await,
            );
        }
        TrackRecorder {
            heard,
            drift: drift.clone(),
            tasks,
        }
    }

    /// The tracks, the braced spans, the rules checked over them and the zone leases, up to
    /// `end_s`.
    pub(super) fn finish(self, end_s: f64) -> Recorded {
        for t in &self.tasks {
            t.abort();
        }
        // An aborted task may still hold its handle for a moment: take what was heard.
        let mut heard = self
            .heard
            .lock()
            .map(|mut h| std::mem::take(&mut *h))
            .unwrap_or_default();
        let leases = heard.lease_spans(end_s);
        let traffic =
            TrafficFindings::check(&heard.tracks, &heard.blocks, &leases, end_s, &self.drift);
        Recorded {
            tracks: heard.tracks,
            blocks: heard.blocks,
            traffic,
            leases,
        }
    }
}

/// What the recorder gives the report.
#[derive(Debug, Default)]
pub(super) struct Recorded {
    pub tracks: Tracks,
    pub blocks: Vec<BlockSpan>,
    pub traffic: TrafficFindings,
    pub leases: Vec<HoldSpan>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use stinger_fleet::mine::koutzi_sample;

    #[test]
    fn a_track_has_a_point_where_a_robot_moved_or_changed_place() {
        let drift = koutzi_sample().unwrap().drift();
        let mut h = Heard::default();
        for (t, s) in [
            (0.0, 0.0),
            (1.0, 0.0),
            (2.0, 4.0),
            (3.0, 8.0),
            (4.0, 8.0),
            (5.0, 14.0),
        ] {
            h.at("d1", t, s, &drift);
        }
        let track = &h.tracks["d1"];
        let seen: Vec<_> = track.iter().map(|p| (p.time_s, p.place.as_str())).collect();
        assert_eq!(
            seen,
            [
                (0.0, "depot"),
                (2.0, "depot"),
                (3.0, "zone-0"),
                (5.0, "bay-15")
            ]
        );
    }

    #[test]
    fn a_stinger_blocks_from_its_legs_out_to_its_lift() {
        let mut h = Heard::default();
        h.legs("s1", 0.0, None);
        h.legs("s1", 1.0, blocking_at(Phase::InitialBracing, Some(23.5)));
        h.legs("s1", 2.0, blocking_at(Phase::Drilling, Some(23.5)));
        h.legs("s1", 9.0, blocking_at(Phase::Held, Some(23.5)));
        h.legs("s1", 12.0, blocking_at(Phase::Opening, Some(61.0)));
        assert_eq!(h.blocks.len(), 2, "{:?}", h.blocks);
        assert_eq!((h.blocks[0].from_s, h.blocks[0].to_s), (1.0, Some(9.0)));
        assert_eq!((h.blocks[1].station_m, h.blocks[1].to_s), (61.0, None));
    }

    #[test]
    fn the_rules_read_a_real_campaign_s_tracks() {
        let drift = koutzi_sample().unwrap().drift();
        let mut h = Heard::default();
        h.legs("s1", 0.0, Some(23.5));
        // d1 drives out past s1 braced at 23.5 m while u1 is in zone-1 too.
        for (t, s) in [(0.0, 0.0), (10.0, 20.0), (20.0, 30.0)] {
            h.at("d1", t, s, &drift);
        }
        for (t, s) in [(5.0, 19.0), (25.0, 19.0)] {
            h.at("u1", t, s, &drift);
        }
        // d2 set s1 down and backs away from it: work at it, not a pass.
        for (t, s) in [(1.0, 23.5), (3.0, 21.0)] {
            h.at("d2", t, s, &drift);
        }
        let f = TrafficFindings::check(&h.tracks, &h.blocks, &[], 30.0, &drift);
        assert_eq!(f.passed_braced.len(), 1, "only d1 passed: {f:?}");
        assert!(
            f.passed_braced[0].starts_with("d1 drove 20.0 to 30.0 m"),
            "{f:?}"
        );
        assert!(
            f.shared_lanes
                .iter()
                .any(|l| l.starts_with("d1 and u1 both in zone-1")),
            "{f:?}"
        );
    }

    #[test]
    fn a_lease_spans_from_the_status_that_first_holds_it_to_the_one_without_it() {
        let mut h = Heard::default();
        let z = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        h.leases("d1", 1.0, &z(&["zone-0", "zone-1"]));
        h.leases("d1", 2.0, &z(&["zone-1"]));
        h.leases("u1", 3.0, &z(&["zone-0"]));
        h.leases("d1", 4.0, &z(&[]));
        let spans: Vec<_> = h
            .lease_spans(9.0)
            .into_iter()
            .map(|s| (s.robot, s.resource, s.from_s, s.to_s))
            .collect();
        assert_eq!(
            spans,
            [
                ("d1".into(), "zone-0".into(), 1.0, 2.0),
                ("d1".into(), "zone-1".into(), 1.0, 4.0),
                ("u1".into(), "zone-0".into(), 3.0, 9.0),
            ]
        );
    }
}
