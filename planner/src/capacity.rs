//! The thrust capacity handed to the controller: the controller drills at up to the plan's
//! capacity (less its own margin) when asked more than the request's thrust, so the capacity is
//! the largest thrust (up to the re-set brace's, statics (3)) whose whole load path (4) and
//! compliant brace (5) hold too.

use crate::candidate::Limits;
use crate::request::PlanRequest;
use crate::settle::Checked;
use crate::statics::{self, Brace, ThrustLimit};

/// Halvings of the bisection: the capacity to a hundredth of a newton.
const HALVINGS: usize = 16;

/// `(capacity, what binds, leg forces then)` from the re-set brace's `cap`, given that the load
/// path and the compliant brace hold at the request's thrust.
pub(crate) fn bounded(
    req: &PlanRequest,
    lim: &Limits,
    brace: &Brace,
    preload_n: [f64; 3],
    settled: &Checked,
    cap: (f64, ThrustLimit, [f64; 3]),
) -> (f64, ThrustLimit, [f64; 3]) {
    let m = &req.margins;
    let path_at = |t: f64| {
        statics::load_path(
            brace,
            preload_n,
            t,
            m.retract_pull_fraction * t,
            m.sag_fraction,
        )
    };
    let path_holds = |t: f64| {
        path_at(t).is_some_and(|p| {
            p.states().iter().all(|(_, f)| {
                f.iter()
                    .all(|&v| v >= m.contact_floor_n && v <= lim.force_use)
            })
        })
    };
    let holds = |t: f64| path_holds(t) && settled.fails_at(t).is_none();
    let (capacity, _, forces) = cap;
    if holds(capacity) {
        return cap;
    }
    let (mut lo, mut hi) = (req.thrust_n, capacity);
    for _ in 0..HALVINGS {
        let mid = 0.5 * (lo + hi);
        if holds(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let by = if path_holds(hi) {
        ThrustLimit::TipFriction
    } else {
        ThrustLimit::LoadPath
    };
    // The re-braced state at that thrust is a balance within every bound.
    let f = path_at(lo).map_or(forces, |p| p.rebraced_n);
    (lo, by, f)
}
