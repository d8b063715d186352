//! The rules checked from a report alone (its robots' tracks and braced Stingers, not a
//! reservation table): anyone holding a simulation's report, or a real campaign's, can check
//! them.

use std::collections::BTreeMap;

use super::sim::{BlockSpan, HoldSpan, SimReport, TrackPoint};
use super::zones::Drift;

/// Each robot's track, by robot.
pub type Tracks = BTreeMap<String, Vec<TrackPoint>>;

/// Shortest overlap that counts, seconds (robots that hand a zone over at one instant do not
/// overlap).
const EPS_S: f64 = 1e-6;

/// The spans `[from, to)` each robot spends in each place, from its track (the last point
/// holds until `end_s`).
fn spans(tracks: &Tracks, end_s: f64) -> Vec<(String, String, f64, f64)> {
    let mut out = Vec::new();
    for (robot, track) in tracks {
        for w in track.windows(2) {
            if w[1].time_s > w[0].time_s {
                out.push((robot.clone(), w[0].place.clone(), w[0].time_s, w[1].time_s));
            }
        }
        if let Some(last) = track.last() {
            if end_s > last.time_s {
                out.push((robot.clone(), last.place.clone(), last.time_s, end_s));
            }
        }
    }
    out
}

/// Every time two robots of a simulation were in one zone's lane at once, as text.
pub fn shared_lanes(report: &SimReport, drift: &Drift) -> Vec<String> {
    shared_lanes_of(&report.tracks, report.end_s, drift)
}

/// Every time two robots were in one zone's lane at once (refuges excepted), by their tracks
/// up to `end_s`, as text.
pub fn shared_lanes_of(tracks: &Tracks, end_s: f64, drift: &Drift) -> Vec<String> {
    let zones: Vec<&str> = drift.zones.iter().map(|z| z.name.as_str()).collect();
    let spans: Vec<_> = spans(tracks, end_s)
        .into_iter()
        .filter(|s| zones.contains(&s.1.as_str()))
        .collect();
    let mut out = Vec::new();
    for (i, a) in spans.iter().enumerate() {
        for b in &spans[i + 1..] {
            if a.0 != b.0 && a.1 == b.1 {
                let (from, to) = (a.2.max(b.2), a.3.min(b.3));
                if to - from > EPS_S {
                    out.push(format!(
                        "{} and {} both in {} from {from:.2} to {to:.2} s",
                        a.0, b.0, a.1
                    ));
                }
            }
        }
    }
    out
}

/// Every time a robot of a simulation drove past (or into) a braced Stinger, as text.
pub fn passed_braced(report: &SimReport) -> Vec<String> {
    passed_braced_of(&report.tracks, &report.blocks, None)
}

/// Every time a robot drove past (or into) a braced Stinger, by the tracks and the braced
/// spans, as text. With `works_within_m`, a drive that starts or ends that close to the
/// Stinger is work at it (a real deployer stands at the Stinger it grips or sets down), not a
/// pass; without, every drive that meets it counts (the simulation's robots work at a
/// standoff).
pub fn passed_braced_of(
    tracks: &Tracks,
    blocks: &[BlockSpan],
    works_within_m: Option<f64>,
) -> Vec<String> {
    let mut out = Vec::new();
    for b in blocks {
        let until = b.to_s.unwrap_or(f64::INFINITY);
        for (robot, track) in tracks {
            for w in track.windows(2) {
                let (lo, hi) = (
                    w[0].station_m.min(w[1].station_m),
                    w[0].station_m.max(w[1].station_m),
                );
                let moving = hi > lo;
                let at_it = works_within_m.is_some_and(|m| {
                    (w[0].station_m - b.station_m).abs() <= m
                        || (w[1].station_m - b.station_m).abs() <= m
                });
                let across = b.station_m >= lo && b.station_m <= hi && !at_it;
                let overlap = w[1].time_s.min(until) - w[0].time_s.max(b.from_s);
                if moving && across && overlap > EPS_S {
                    out.push(format!(
                        "{robot} drove {:.1} to {:.1} m from {:.2} s past {} braced at {:.1} m",
                        w[0].station_m, w[1].station_m, w[0].time_s, b.stinger, b.station_m
                    ));
                }
            }
        }
    }
    out
}

/// Every point of a track where a robot that reserves zones (one that held any) stood or
/// drove in a lane zone it did not hold then, by its track and its lease spans, as text. The
/// track and the leases of a campaign come from the same status samples, so a robot that holds
/// its way is never caught between two of them.
pub fn unleased_of(tracks: &Tracks, leases: &[HoldSpan], drift: &Drift) -> Vec<String> {
    let zones: Vec<&str> = drift.zones.iter().map(|z| z.name.as_str()).collect();
    let mut out = Vec::new();
    for (robot, track) in tracks {
        let mine: Vec<&HoldSpan> = leases.iter().filter(|l| &l.robot == robot).collect();
        if mine.is_empty() {
            continue;
        }
        for p in track.iter().filter(|p| zones.contains(&p.place.as_str())) {
            let held = mine
                .iter()
                .any(|l| l.resource == p.place && l.from_s <= p.time_s && p.time_s <= l.to_s);
            if !held {
                out.push(format!(
                    "{robot} at {:.1} m in {} at {:.2} s without its lease",
                    p.station_m, p.place, p.time_s
                ));
            }
        }
    }
    out
}
