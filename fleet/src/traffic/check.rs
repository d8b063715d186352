//! The rules checked from a simulation's output alone (its tracks and braced Stingers, not
//! its reservation table): anyone holding a report can check them.

use super::sim::SimReport;
use super::zones::Drift;

/// Shortest overlap that counts, seconds (robots that hand a zone over at one instant do not
/// overlap).
const EPS_S: f64 = 1e-6;

/// The spans `[from, to)` each robot spends in each place, from its track.
fn spans(report: &SimReport) -> Vec<(String, String, f64, f64)> {
    let mut out = Vec::new();
    for (robot, track) in &report.tracks {
        for w in track.windows(2) {
            if w[1].time_s > w[0].time_s {
                out.push((robot.clone(), w[0].place.clone(), w[0].time_s, w[1].time_s));
            }
        }
        if let Some(last) = track.last() {
            if report.end_s > last.time_s {
                out.push((robot.clone(), last.place.clone(), last.time_s, report.end_s));
            }
        }
    }
    out
}

/// Every time two robots were in one zone's lane at once (refuges excepted), as text.
pub fn shared_lanes(report: &SimReport, drift: &Drift) -> Vec<String> {
    let zones: Vec<&str> = drift.zones.iter().map(|z| z.name.as_str()).collect();
    let spans: Vec<_> = spans(report)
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

/// Every time a robot drove past (or into) a braced Stinger, as text.
pub fn passed_braced(report: &SimReport) -> Vec<String> {
    let mut out = Vec::new();
    for b in &report.blocks {
        let until = b.to_s.unwrap_or(f64::INFINITY);
        for (robot, track) in &report.tracks {
            for w in track.windows(2) {
                let (lo, hi) = (
                    w[0].station_m.min(w[1].station_m),
                    w[0].station_m.max(w[1].station_m),
                );
                let moving = hi > lo;
                let across = b.station_m >= lo && b.station_m <= hi;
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
