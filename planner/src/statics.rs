//! Statics of a brace as small linear programs solved by `clarabel`.
//!
//! Model: every leg is a two-force member, so the rock's push on a tip reaches the body along
//! the leg's axis (a side leg's worm gear could take some torque, the central leg some bending;
//! the model claims neither). A contact therefore holds iff its leg's axis lies inside the
//! friction cone, a purely geometric test made before the statics (in the plane the cone is a
//! wedge, two half-planes: exact, no linearised pyramid). The unknowns are the three leg forces
//! and the drill thrust; the body's balance of forces (and of moments about the body point, when
//! the hips are offset and the lines of action do not meet there) are equalities, the force
//! limits are bounds. Gravity acts at the body point.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::NonnegativeConeT,
    SupportedConeT::ZeroConeT,
};
use serde::{Deserialize, Serialize};
use stinger_proto::{Leg, Vec2};

/// The geometry and loads of one brace, relative to the body point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Brace {
    /// Unit direction of each leg from its hip to its tip (world), by `Leg`.
    pub leg_dirs: [Vec2; 3],
    /// Each hip relative to the body point (world axes), by `Leg`.
    pub hips_rel_m: [Vec2; 3],
    /// Unit drill axis, from the drill towards the rock.
    pub drill_axis: Vec2,
    /// Where the drill's line of action passes, relative to the body point.
    pub drill_origin_rel_m: Vec2,
    /// Weight of the robot (mass times gravity), applied at the body point.
    pub weight_n: Vec2,
}

/// What limits the thrust capacity at its optimum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "by", rename_all = "snake_case")]
pub enum ThrustLimit {
    /// The drill's own highest thrust.
    DrillLimit,
    /// A leg at its force limit.
    LegLimit {
        /// Which leg.
        leg: Leg,
    },
    /// A leg down to its contact floor (it would leave the rock).
    ContactFloor {
        /// Which leg.
        leg: Leg,
    },
}

impl std::fmt::Display for ThrustLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ThrustLimit::DrillLimit => f.write_str("the drill's own thrust limit"),
            ThrustLimit::LegLimit { leg } => write!(f, "the {leg} leg at its force limit"),
            ThrustLimit::ContactFloor { leg } => {
                write!(f, "the {leg} leg down to its contact floor")
            }
        }
    }
}

/// The largest drill thrust a brace holds, the leg forces then, and what binds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Capacity {
    /// The thrust.
    pub thrust_n: f64,
    /// Leg forces at that thrust, by `Leg`.
    pub leg_forces_n: [f64; 3],
    /// The binding limit.
    pub limited_by: ThrustLimit,
}

/// Residual of the body's balance: force x, force y (N), moment about the body point (N m).
pub fn residual(b: &Brace, leg_forces_n: [f64; 3], thrust_n: f64, extra_n: Vec2) -> [f64; 3] {
    let mut force = b.weight_n + extra_n - b.drill_axis * thrust_n;
    let mut moment = cross(b.drill_origin_rel_m, -b.drill_axis * thrust_n);
    for ((dir, hip), f) in b.leg_dirs.iter().zip(&b.hips_rel_m).zip(leg_forces_n) {
        let push = -dir * f;
        force += push;
        moment += cross(*hip, push);
    }
    [force.x, force.y, moment]
}

fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Solves min `cost . x` over x = [f_c, f_l, f_r, T] with the brace in balance under `extra_n`
/// and `lo <= x <= hi`; `None` when no such x exists (or the solver gives up).
fn solve(b: &Brace, extra_n: Vec2, cost: [f64; 4], lo: [f64; 4], hi: [f64; 4]) -> Option<[f64; 4]> {
    let mut rows: Vec<[f64; 4]> = Vec::with_capacity(11);
    let mut rhs: Vec<f64> = Vec::with_capacity(11);
    let load = b.weight_n + extra_n;
    let mut moment_row = [0.0; 4];
    let mut fx = [0.0; 4];
    let mut fy = [0.0; 4];
    for i in 0..3 {
        fx[i] = -b.leg_dirs[i].x;
        fy[i] = -b.leg_dirs[i].y;
        moment_row[i] = cross(b.hips_rel_m[i], -b.leg_dirs[i]);
    }
    fx[3] = -b.drill_axis.x;
    fy[3] = -b.drill_axis.y;
    moment_row[3] = cross(b.drill_origin_rel_m, -b.drill_axis);
    rows.push(fx);
    rhs.push(-load.x);
    rows.push(fy);
    rhs.push(-load.y);
    // Concurrent lines of action (hips at the body point) balance moments by themselves; an
    // all-zero row would only make the system rank-deficient.
    let n_eq = if moment_row.iter().any(|v| v.abs() > 1e-12) {
        rows.push(moment_row);
        rhs.push(0.0);
        3
    } else {
        2
    };
    for k in 0..4 {
        let mut up = [0.0; 4];
        up[k] = 1.0;
        rows.push(up);
        rhs.push(hi[k]);
        let mut down = [0.0; 4];
        down[k] = -1.0;
        rows.push(down);
        rhs.push(-lo[k]);
    }
    let a = CscMatrix::from(&rows);
    let p = CscMatrix::<f64>::zeros((4, 4));
    let cones = [ZeroConeT(n_eq), NonnegativeConeT(8)];
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 100,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &cost, &a, &rhs, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            Some([x[0], x[1], x[2], x[3]])
        }
        _ => None,
    }
}

/// The largest thrust (up to `max_thrust_n`) the brace holds with every leg force within
/// `[floor_n, limit_n]`; `None` when even zero thrust cannot be held.
pub fn thrust_capacity(
    b: &Brace,
    floor_n: f64,
    limit_n: f64,
    max_thrust_n: f64,
) -> Option<Capacity> {
    let x = solve(
        b,
        Vec2::zeros(),
        [0.0, 0.0, 0.0, -1.0],
        [floor_n, floor_n, floor_n, 0.0],
        [limit_n, limit_n, limit_n, max_thrust_n],
    )?;
    // Interior-point solutions sit a hair inside their bounds: clamp, then name the binding one.
    let tol = 1e-4 * limit_n.max(1.0);
    let forces = [
        x[0].clamp(floor_n, limit_n),
        x[1].clamp(floor_n, limit_n),
        x[2].clamp(floor_n, limit_n),
    ];
    let thrust = x[3].clamp(0.0, max_thrust_n);
    let limited_by = if max_thrust_n - thrust <= tol {
        ThrustLimit::DrillLimit
    } else if let Some(leg) = Leg::ALL
        .into_iter()
        .find(|l| limit_n - forces[l.index()] <= tol)
    {
        ThrustLimit::LegLimit { leg }
    } else {
        let leg = Leg::ALL
            .into_iter()
            .min_by(|a, b| forces[a.index()].total_cmp(&forces[b.index()]))
            .unwrap_or(Leg::Central);
        ThrustLimit::ContactFloor { leg }
    };
    Some(Capacity {
        thrust_n: thrust,
        leg_forces_n: forces,
        limited_by,
    })
}

/// The least-total preload at zero thrust with each leg at least `least_n` and at most
/// `limit_n`; `None` when no such balance exists.
pub fn preload(b: &Brace, least_n: [f64; 3], limit_n: f64) -> Option<[f64; 3]> {
    let x = solve(
        b,
        Vec2::zeros(),
        [1.0, 1.0, 1.0, 0.0],
        [least_n[0], least_n[1], least_n[2], 0.0],
        [limit_n, limit_n, limit_n, 0.0],
    )?;
    Some([x[0], x[1], x[2]])
}

/// True when the brace (no thrust) balances an extra force `extra_n` with every leg within
/// `[floor_n, limit_n]`.
pub fn holds(b: &Brace, extra_n: Vec2, floor_n: f64, limit_n: f64) -> bool {
    solve(
        b,
        extra_n,
        [0.0; 4],
        [floor_n, floor_n, floor_n, 0.0],
        [limit_n, limit_n, limit_n, 0.0],
    )
    .is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's symmetric Y: central down, sides at `theta` above horizontal.
    fn y_brace(theta: f64, weight_n: Vec2) -> Brace {
        Brace {
            leg_dirs: [
                Vec2::new(0.0, -1.0),
                Vec2::new(-theta.cos(), theta.sin()),
                Vec2::new(theta.cos(), theta.sin()),
            ],
            hips_rel_m: [Vec2::zeros(); 3],
            drill_axis: Vec2::new(0.0, 1.0),
            drill_origin_rel_m: Vec2::zeros(),
            weight_n,
        }
    }

    #[test]
    fn coaxial_drill_capacity_is_the_central_legs_headroom() {
        // Sides at their floor f: central = 2 f sin(theta) + T, so T = limit - 2 f sin(theta).
        let theta = 75f64.to_radians();
        let b = y_brace(theta, Vec2::zeros());
        let c = thrust_capacity(&b, 20.0, 900.0, 1500.0).unwrap();
        let expect = 900.0 - 2.0 * 20.0 * theta.sin();
        assert!((c.thrust_n - expect).abs() < 0.5, "{c:?}");
        assert_eq!(c.limited_by, ThrustLimit::LegLimit { leg: Leg::Central });
        let r = residual(&b, c.leg_forces_n, c.thrust_n, Vec2::zeros());
        assert!(r.iter().all(|v| v.abs() < 0.5), "{r:?}");
    }

    #[test]
    fn preload_meets_the_least_forces_in_balance() {
        let theta = 75f64.to_radians();
        let b = y_brace(theta, Vec2::new(0.0, -294.3));
        let p = preload(&b, [280.0, 140.0, 140.0], 900.0).unwrap();
        assert!(p[0] >= 280.0 - 1e-3 && p[1] >= 140.0 - 1e-3, "{p:?}");
        let r = residual(&b, p, 0.0, Vec2::zeros());
        assert!(r.iter().all(|v| v.abs() < 0.5), "{r:?}");
        // The weight rests on the central leg: central = 2 f sin(theta) + W.
        assert!(
            (p[0] - (2.0 * 140.0 * theta.sin() + 294.3)).abs() < 1.0,
            "{p:?}"
        );
    }

    #[test]
    fn legs_all_pointing_down_cannot_hold_a_lateral_push() {
        let b = y_brace(-80f64.to_radians(), Vec2::zeros());
        assert!(
            !holds(&b, Vec2::new(0.0, 1.0), 20.0, 900.0),
            "nothing pushes down"
        );
        let b = y_brace(75f64.to_radians(), Vec2::zeros());
        assert!(holds(&b, Vec2::new(30.0, 0.0), 20.0, 900.0));
        assert!(holds(&b, Vec2::new(-30.0, 0.0), 20.0, 900.0));
    }
}
