//! The progress of a goal, estimated from the status: how far through its verb's phases
//! ([`Phase::path`], the controller's order) the robot is, and within the long phases how far the
//! measured quantity is from its target.

use stinger_proto::mission::{Phase, Verb};
use stinger_proto::wire::StatusReport;

/// Fraction done (0 to 1) of a goal of `verb` in status `s`, given the hard-bracing force and
/// the target depth.
pub fn fraction(verb: Verb, s: &StatusReport, hard_threshold_n: f64, depth_m: f64) -> f64 {
    let phases = Phase::path(verb);
    if phases.is_empty() {
        return 0.0;
    }
    let index = phases.iter().position(|p| *p == s.phase);
    let Some(i) = index else { return 0.0 };
    let within = match s.phase {
        Phase::HardBracing if hard_threshold_n > 0.0 => {
            let min = s
                .forces
                .leg_force_n
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            (min / hard_threshold_n).clamp(0.0, 1.0)
        }
        Phase::Drilling if depth_m > 0.0 => (s.drill_depth_m / depth_m).clamp(0.0, 1.0),
        _ => 0.0,
    };
    // The last phase is where the goal rests: reached, it is done.
    let steps = (phases.len() - 1).max(1) as f64;
    ((i as f64 + within) / steps).clamp(0.0, 1.0)
}

/// A text bar of `width` cells for `fraction`.
pub fn bar(fraction: f64, width: usize) -> String {
    let fraction = if fraction.is_nan() {
        0.0
    } else {
        fraction.clamp(0.0, 1.0)
    };
    let filled = ((fraction * width as f64).round() as usize).min(width);
    format!(
        "[{}{}] {:>3.0}%",
        "#".repeat(filled),
        ".".repeat(width - filled),
        fraction * 100.0
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bar_fills_with_the_fraction() {
        assert_eq!(bar(0.5, 4), "[##..]  50%");
        assert_eq!(bar(2.0, 2), "[##] 100%");
        assert_eq!(bar(0.0, 3), "[...]   0%");
    }

    fn status_in(phase: Phase) -> StatusReport {
        StatusReport {
            wire_version: 1,
            robot_id: "s1".into(),
            seq: 0,
            time_s: 0.0,
            phase,
            phase_since_s: 0.0,
            goal: None,
            joints: Default::default(),
            forces: Default::default(),
            drill_depth_m: 0.0,
            drill_spinning: false,
            faults: vec![],
            fault_text: vec![],
            link: Default::default(),
            consumables: None,
            holder: None,
            station_m: None,
            needs: vec![],
            zone_stop: None,
        }
    }

    #[test]
    fn progress_rises_along_the_verbs_path_and_ends_full() {
        for verb in [Verb::Open, Verb::Brace, Verb::Drill, Verb::Release] {
            let path = Phase::path(verb);
            let fractions: Vec<f64> = path
                .iter()
                .map(|p| fraction(verb, &status_in(*p), 280.0, 0.05))
                .collect();
            assert!(
                fractions.windows(2).all(|w| w[1] > w[0]),
                "{verb}: {fractions:?}"
            );
            assert_eq!(fractions.last(), Some(&1.0), "{verb}");
        }
        // A phase off the path (a fault) shows no progress.
        assert_eq!(
            fraction(Verb::Brace, &status_in(Phase::Fault), 280.0, 0.0),
            0.0
        );
    }
}
