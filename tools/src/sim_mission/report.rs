//! What `sim-mission` says about a run: the hole's summary, the text report beside the paper's
//! bracing forces, and the JSON object.

use serde_json::json;
use stinger_control::runner::{MissionReport, Outcome};
use stinger_proto::mission::{EventKind, GoalOutcome, Phase, Verb};
use stinger_sim::Scenario;

/// The paper's forces at the end of a phase (central, left, right, bit), where this model is
/// comparable: the bracing phases. Its drilling forces (1000/273/261 N, bit 239 N) are not in
/// static balance for a drill coaxial with the central leg (docs/bracing.md).
fn paper_forces(phase: Phase) -> Option<([f64; 3], Option<f64>)> {
    match phase {
        Phase::InitialBracing => Some(([20.0, 10.0, 10.0], None)),
        Phase::HardBracing => Some(([280.0, 140.0, 140.0], None)),
        _ => None,
    }
}

/// What became of the hole: asked, reached, and why it stopped short.
#[derive(Debug, Clone, PartialEq)]
pub struct DrillSummary {
    /// Depth the plan asked for.
    pub depth_asked_m: f64,
    /// Deepest depth the drill reported.
    pub depth_reached_m: f64,
    /// The drill goal succeeded.
    pub succeeded: bool,
    /// Why the hole stopped short (a safety halt, or the fault that ended the run).
    pub halt_reason: Option<String>,
}

impl DrillSummary {
    /// Read the hole's fate from the run's events and samples.
    pub fn of(r: &MissionReport, depth_asked_m: f64) -> Self {
        let drill_goal = r.events.iter().find_map(|e| match e.kind {
            EventKind::GoalAccepted {
                goal_id,
                verb: Verb::Drill,
            } => Some(goal_id),
            _ => None,
        });
        let outcome = r.events.iter().find_map(|e| match e.kind {
            EventKind::GoalFinished {
                goal_id, outcome, ..
            } if Some(goal_id) == drill_goal => Some(outcome),
            _ => None,
        });
        let sampled = r
            .samples
            .iter()
            .map(|s| s.drill_depth_m)
            .fold(0.0, f64::max);
        let reported = r
            .events
            .iter()
            .filter_map(|e| match e.kind {
                EventKind::DrillDepthReached { depth_m } => Some(depth_m),
                EventKind::GoalFinished {
                    outcome: GoalOutcome::Halted { depth_m, .. },
                    ..
                } => Some(depth_m),
                _ => None,
            })
            .fold(sampled, f64::max);
        let halt_reason = match outcome {
            Some(GoalOutcome::Succeeded) => None,
            Some(GoalOutcome::Halted { halt, .. }) => Some(halt.to_string()),
            Some(GoalOutcome::Failed { fault }) => Some(fault.to_string()),
            Some(GoalOutcome::Cancelled) => Some("the drill goal was cancelled".into()),
            None => Some(match &r.outcome {
                Outcome::Fault { text, .. } => format!("no hole: {text}"),
                _ => "no hole: the drill never ran".into(),
            }),
        };
        Self {
            depth_asked_m,
            depth_reached_m: reported,
            succeeded: outcome == Some(GoalOutcome::Succeeded),
            halt_reason,
        }
    }

    /// The hole was drilled to its depth.
    pub fn drilled(&self) -> bool {
        self.succeeded
    }
}

fn outcome_words(o: &Outcome, drill: &DrillSummary) -> (String, Option<String>) {
    match o {
        Outcome::Done { .. } if !drill.drilled() => ("halted".into(), drill.halt_reason.clone()),
        Outcome::Done { .. } => ("succeeded".into(), None),
        Outcome::Fault { reason, text } => (reason.name().into(), Some(text.clone())),
        Outcome::Rejected { rejection } => ("rejected".into(), Some(rejection.to_string())),
        Outcome::EStopped => ("estop".into(), None),
        Outcome::TimedOut { phase } => ("timed_out".into(), Some(format!("still in {phase}"))),
    }
}

/// The `--json` object.
pub fn json_report(
    scenario: &Scenario,
    r: &MissionReport,
    drill: &DrillSummary,
) -> serde_json::Value {
    let (outcome, reason) = outcome_words(&r.outcome, drill);
    let phases: Vec<_> = r
        .phases
        .iter()
        .map(|p| {
            json!({
                "name": p.phase.name(),
                "start_s": p.start_s,
                "duration_s": p.duration_s,
                "leg_force_n": {
                    "central": p.leg_force_n[0],
                    "left": p.leg_force_n[1],
                    "right": p.leg_force_n[2],
                },
                "bit_force_n": p.bit_force_n,
            })
        })
        .collect();
    json!({
        "scenario": scenario.name,
        "outcome": outcome,
        "reason": reason,
        "end_time_s": r.end_time_s,
        "steps": r.steps,
        "phases": phases,
        "drill": {
            "depth_asked_m": drill.depth_asked_m,
            "depth_reached_m": drill.depth_reached_m,
            "halt_reason": drill.halt_reason,
        },
    })
}

/// The human-readable report: outcome, phases, and the force table beside the paper's values.
pub fn human(scenario: &Scenario, r: &MissionReport, drill: &DrillSummary) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let (outcome, reason) = outcome_words(&r.outcome, drill);
    let _ = writeln!(o, "scenario {}: {outcome}", scenario.name);
    if let Some(reason) = reason {
        let _ = writeln!(o, "  {reason}");
    }
    let _ = writeln!(o);
    let _ = writeln!(o, "{:<18} {:>9} {:>10}", "phase", "start s", "duration s");
    for p in &r.phases {
        let _ = writeln!(
            o,
            "{:<18} {:>9.2} {:>10.2}",
            p.phase.name(),
            p.start_s,
            p.duration_s
        );
    }
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "forces at the end of each phase, N (paper's Figure 5 bracing forces in brackets)"
    );
    let _ = writeln!(
        o,
        "{:<18} {:>16} {:>16} {:>16} {:>14}   split %",
        "phase", "central", "left", "right", "bit"
    );
    for p in &r.phases {
        let paper = paper_forces(p.phase);
        let cell = |v: f64, reference: Option<f64>| match reference {
            Some(x) => format!("{v:.0} [{x:.0}]"),
            None => format!("{v:.0}"),
        };
        let legs = p.leg_force_n;
        let total: f64 = legs.iter().map(|f| f.max(0.0)).sum();
        let split = if total > 1.0 {
            format!(
                "{:.0}/{:.0}/{:.0}",
                100.0 * legs[0].max(0.0) / total,
                100.0 * legs[1].max(0.0) / total,
                100.0 * legs[2].max(0.0) / total
            )
        } else {
            "-".into()
        };
        let _ = writeln!(
            o,
            "{:<18} {:>16} {:>16} {:>16} {:>14}   {split}",
            p.phase.name(),
            cell(legs[0], paper.map(|x| x.0[0])),
            cell(legs[1], paper.map(|x| x.0[1])),
            cell(legs[2], paper.map(|x| x.0[2])),
            cell(p.bit_force_n, paper.and_then(|x| x.1)),
        );
    }
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "hole: {:.1} of {:.1} mm{}",
        1000.0 * drill.depth_reached_m,
        1000.0 * drill.depth_asked_m,
        drill
            .halt_reason
            .as_ref()
            .map(|r| format!(" ({r})"))
            .unwrap_or_default()
    );
    o
}
