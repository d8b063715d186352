//! The forces a mission measured beside the paper's (section "Simulation"), and the
//! telemetry it received as a headless run's report and as a CSV file.

use serde::Serialize;
use stinger_control::runner::{MissionReport, Outcome, PhaseSpan, Sample};
use stinger_proto::mission::{Event, Phase};
use stinger_proto::wire::TelemetrySample;

/// Forces at one moment of the mission, with the paper's figures for it.
#[derive(Debug, Clone, Serialize)]
pub struct ForceRow {
    /// Which moment.
    pub moment: &'static str,
    /// Measured leg forces, central, left, right.
    pub leg_force_n: [f64; 3],
    /// Measured bit force.
    pub bit_force_n: f64,
    /// The paper's leg forces.
    pub paper_leg_force_n: [f64; 3],
    /// The paper's bit force, where it gives one.
    pub paper_bit_force_n: Option<f64>,
}

/// The paper's simulated forces (section "Simulation").
pub fn paper_rows() -> [(&'static str, [f64; 3], Option<f64>); 3] {
    [
        ("after initial bracing", [20.0, 10.0, 10.0], None),
        ("after hard bracing", [280.0, 140.0, 140.0], None),
        ("drilling (peak)", [1000.0, 273.0, 261.0], Some(239.0)),
    ]
}

/// Prints the table of forces beside the paper's.
pub fn print_table(rows: &[ForceRow]) {
    println!();
    println!("{:<22} {:>26}   {:>26}", "", "measured (N)", "paper (N)");
    println!(
        "{:<22} {:>6} {:>6} {:>6} {:>6}   {:>6} {:>6} {:>6} {:>6}",
        "moment", "centr", "left", "right", "bit", "centr", "left", "right", "bit"
    );
    for r in rows {
        let [c, l, rt] = r.leg_force_n;
        let [pc, pl, pr] = r.paper_leg_force_n;
        let pb = r
            .paper_bit_force_n
            .map(|b| format!("{b:>6.0}"))
            .unwrap_or_else(|| format!("{:>6}", "-"));
        println!(
            "{:<22} {c:>6.0} {l:>6.0} {rt:>6.0} {:>6.0}   {pc:>6.0} {pl:>6.0} {pr:>6.0} {pb}",
            r.moment, r.bit_force_n
        );
    }
    println!(
        "(the paper's drilling row is shown, not matched: for a drill coaxial with the central leg \
         its figures are not in static balance, 239 + sin 75 deg x (273 + 261) = 755 N, not \
         1000 N; here the thrust is held within the brace's capacity: docs/bracing.md)"
    );
}

/// The measured forces beside the paper's: at the end of initial and of hard bracing, and at
/// the drilling's peak on the central leg.
pub(super) fn force_rows(
    at_end_of: &[(Phase, [f64; 3])],
    samples: &[TelemetrySample],
) -> Vec<ForceRow> {
    let end_of = |phase: Phase| at_end_of.iter().find(|(p, _)| *p == phase).map(|(_, f)| *f);
    let drilling: Vec<_> = samples
        .iter()
        .filter(|s| s.phase == Phase::Drilling)
        .collect();
    let peak = drilling
        .iter()
        .max_by(|a, b| a.frame.leg_force_n[0].total_cmp(&b.frame.leg_force_n[0]));
    let [initial, hard, drill] = paper_rows();
    let mut rows = Vec::new();
    for ((moment, paper, paper_bit), measured) in [
        (initial, end_of(Phase::InitialBracing).map(|f| (f, 0.0))),
        (hard, end_of(Phase::HardBracing).map(|f| (f, 0.0))),
        (
            drill,
            peak.map(|s| (s.frame.leg_force_n, s.frame.drill.bit_force_n)),
        ),
    ] {
        if let Some((leg_force_n, bit_force_n)) = measured {
            rows.push(ForceRow {
                moment,
                leg_force_n,
                bit_force_n,
                paper_leg_force_n: paper,
                paper_bit_force_n: paper_bit,
            });
        }
    }
    rows
}

/// The telemetry and events received, in the shape of a headless run's report, so the same
/// plotter draws both.
pub(super) fn as_report(samples: &[TelemetrySample], events: Vec<Event>) -> MissionReport {
    let series: Vec<Sample> = samples
        .iter()
        .map(|s| Sample {
            time_s: s.frame.time_s,
            phase: s.phase,
            leg_force_n: s.frame.leg_force_n,
            bit_force_n: s.frame.drill.bit_force_n,
            leg_length_m: s.frame.leg_length_m,
            side_angle_rad: s.frame.side_angle_rad,
            drill_extension_m: s.frame.drill.extension_m,
            drill_depth_m: s.frame.drill.depth_m,
            drill_spin: s.frame.drill.spinning,
        })
        .collect();
    let end_time_s = series.last().map_or(0.0, |s| s.time_s);
    let mut phases: Vec<PhaseSpan> = Vec::new();
    for s in &series {
        match phases.last_mut() {
            Some(p) if p.phase == s.phase => {
                p.duration_s = s.time_s - p.start_s;
                p.leg_force_n = s.leg_force_n;
                p.bit_force_n = s.bit_force_n;
            }
            _ => phases.push(PhaseSpan {
                phase: s.phase,
                start_s: s.time_s,
                duration_s: 0.0,
                leg_force_n: s.leg_force_n,
                bit_force_n: s.bit_force_n,
            }),
        }
    }
    MissionReport {
        outcome: Outcome::Done {
            phase: series.last().map_or(Phase::Stowed, |s| s.phase),
        },
        phases,
        events,
        steps: series.len() as u64,
        end_time_s,
        samples: series,
    }
}

/// Writes the force series as CSV.
pub(super) fn write_csv(path: &std::path::Path, samples: &[TelemetrySample]) -> anyhow::Result<()> {
    use std::io::Write;
    crate::svg::ensure_parent(path)?;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "time_s,phase,central_n,left_n,right_n,bit_n")?;
    for s in samples {
        let f = s.frame.leg_force_n;
        writeln!(
            out,
            "{:.4},{},{:.2},{:.2},{:.2},{:.2}",
            s.frame.time_s,
            s.phase.name(),
            f[0],
            f[1],
            f[2],
            s.frame.drill.bit_force_n
        )?;
    }
    out.flush()?;
    Ok(())
}
