//! The progress of a goal, estimated from the status: how far through its verb's phases the
//! robot is, and within the long phases how far the measured quantity is from its target.

use stinger_proto::mission::{Phase, Verb};
use stinger_proto::wire::StatusReport;

/// The phases a goal of `verb` goes through, in order (the controller's own path).
pub fn phases_of(verb: Verb) -> &'static [Phase] {
    Phase::path(verb)
}

/// Fraction done (0 to 1) of a goal of `verb` in status `s`, given the hard-bracing force and
/// the target depth.
pub fn fraction(verb: Verb, s: &StatusReport, hard_threshold_n: f64, depth_m: f64) -> f64 {
    let phases = phases_of(verb);
    if phases.is_empty() {
        return 0.0;
    }
    // The last occurrence (drill starts and ends in braced: only the end counts once moving).
    let index = phases.iter().rposition(|p| *p == s.phase);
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
    let steps = (phases.len() - 1).max(1) as f64;
    if i + 1 == phases.len() && s.goal.as_ref().is_some_and(|g| g.state.is_final()) {
        return 1.0;
    }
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

    #[test]
    fn brace_phases_are_in_mission_order() {
        let p = phases_of(Verb::Brace);
        assert!(
            p.iter().position(|x| *x == Phase::InitialBracing)
                < p.iter().position(|x| *x == Phase::HardBracing)
        );
    }
}
