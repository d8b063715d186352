//! Statics of a brace as small linear programs solved by `clarabel`.
//!
//! Model: every leg is a two-force member, so the rock's push on a tip reaches the body along
//! the leg's axis (a side leg's worm gear could take some torque, the central leg some bending;
//! the model claims neither). A contact therefore holds iff its leg's axis lies inside the
//! friction cone, a purely geometric test made before the statics (in the plane the cone is a
//! wedge, two half-planes: exact, no linearised pyramid). The unknowns are the three leg forces
//! and the drill thrust; the body's balance of forces (and of moments about the body point, when
//! the hips are offset and the lines of action do not meet there) are equalities, the force
//! limits are bounds. Gravity acts at the body point. The compliant brace, whose tips carry
//! force off their legs' axes, is `crate::settle` (statics (5) of docs/bracing.md).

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
    /// The drilling load path (locked legs, one re-brace): a state of it at its bound.
    LoadPath,
    /// A tip's friction in the compliant brace (statics (5)): a state of it at its margin.
    TipFriction,
}

impl std::fmt::Display for ThrustLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ThrustLimit::DrillLimit => f.write_str("the drill's own thrust limit"),
            ThrustLimit::LegLimit { leg } => write!(f, "the {leg} leg at its force limit"),
            ThrustLimit::ContactFloor { leg } => {
                write!(f, "the {leg} leg down to its contact floor")
            }
            ThrustLimit::LoadPath => f.write_str("the drilling load path with the legs locked"),
            ThrustLimit::TipFriction => {
                f.write_str("a tip's friction as the brace's compliance loads it")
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

/// A state of the drilling load path, in the order the controller goes through them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoadState {
    /// The thrust on, the legs still locked at the preload (before any re-brace).
    ThrustOn,
    /// The thrust on, the sagging side leg brought back to its preload by re-bracing.
    Rebraced,
    /// The thrust gone at once (the bit through, a halt), the re-brace still in the legs.
    ThrustOff,
    /// The retract pulling the bit back out of the hole (the load reversed).
    Retract,
}

impl std::fmt::Display for LoadState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LoadState::ThrustOn => "with the thrust on",
            LoadState::Rebraced => "re-braced under the thrust",
            LoadState::ThrustOff => "when the thrust comes off",
            LoadState::Retract => "while the retract pulls the bit",
        })
    }
}

/// The leg forces of each load-path state, by `Leg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoadPath {
    /// `ThrustOn`.
    pub thrust_on_n: [f64; 3],
    /// `Rebraced`.
    pub rebraced_n: [f64; 3],
    /// `ThrustOff`.
    pub thrust_off_n: [f64; 3],
    /// `Retract`.
    pub retract_n: [f64; 3],
}

impl LoadPath {
    /// Each state with its forces.
    pub fn states(&self) -> [(LoadState, [f64; 3]); 4] {
        [
            (LoadState::ThrustOn, self.thrust_on_n),
            (LoadState::Rebraced, self.rebraced_n),
            (LoadState::ThrustOff, self.thrust_off_n),
            (LoadState::Retract, self.retract_n),
        ]
    }
}

fn solve2(m: [[f64; 2]; 2], b: [f64; 2]) -> Option<[f64; 2]> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    (det.abs() > 1e-12).then(|| {
        [
            (b[0] * m[1][1] - m[0][1] * b[1]) / det,
            (m[0][0] * b[1] - m[1][0] * b[0]) / det,
        ]
    })
}

fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(m);
    if d.abs() < 1e-9 {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut mk = m;
        for r in 0..3 {
            mk[r][k] = b[r];
        }
        *xk = det(mk) / d;
    }
    Some(x)
}

/// The drilling load path from the preload `preload_n` with locked, equally stiff legs (the
/// legs' stiffness cancels out): the thrust `thrust_n` on, the sagging side leg (more than
/// `sag_fraction` under its preload) brought back by re-bracing, which adds the brace's
/// self-stress (a concurrent brace has one; a determinate one none), the thrust off at once,
/// and the retract pulling `pull_n` the other way. `None` for a degenerate brace.
pub fn load_path(
    b: &Brace,
    preload_n: [f64; 3],
    thrust_n: f64,
    pull_n: f64,
    sag_fraction: f64,
) -> Option<LoadPath> {
    let cols: [[f64; 3]; 3] = std::array::from_fn(|i| {
        let p = -b.leg_dirs[i];
        [p.x, p.y, cross(b.hips_rel_m[i], p)]
    });
    // The leg forces' change per newton of thrust: the body's balance, A df = -dLoad, with the
    // least-squares (equal-stiffness) solution df = A^T (A A^T)^-1 rhs.
    let a = b.drill_axis;
    let rhs = [a.x, a.y, cross(b.drill_origin_rel_m, a)];
    let concurrent = cols.iter().all(|c| c[2].abs() < 1e-9) && rhs[2].abs() < 1e-9;
    let (g, z): ([f64; 3], [f64; 3]) = if concurrent {
        let mut m = [[0.0; 2]; 2];
        for c in &cols {
            for r in 0..2 {
                for k in 0..2 {
                    m[r][k] += c[r] * c[k];
                }
            }
        }
        let y = solve2(m, [rhs[0], rhs[1]])?;
        let g = cols.map(|c| c[0] * y[0] + c[1] * y[1]);
        let p = b.leg_dirs.map(|d| -d);
        let z = [cross(p[1], p[2]), cross(p[2], p[0]), cross(p[0], p[1])];
        (g, z)
    } else {
        let m: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|k| cols[k][r]));
        (solve3(m, rhs)?, [0.0; 3])
    };
    let on: [f64; 3] = std::array::from_fn(|i| preload_n[i] + thrust_n * g[i]);
    // The controller brings back the side leg furthest under its preload (Leg::Left, Right).
    let sag = |i: usize| preload_n[i] - on[i];
    let s = [1usize, 2]
        .into_iter()
        .filter(|&i| sag(i) > sag_fraction * preload_n[i] && z[i].abs() > 1e-9)
        .max_by(|&i, &j| sag(i).total_cmp(&sag(j)))
        .map_or(0.0, |i| sag(i) / z[i]);
    Some(LoadPath {
        thrust_on_n: on,
        rebraced_n: std::array::from_fn(|i| on[i] + s * z[i]),
        thrust_off_n: std::array::from_fn(|i| preload_n[i] + s * z[i]),
        retract_n: std::array::from_fn(|i| preload_n[i] + s * z[i] - pull_n * g[i]),
    })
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

    #[test]
    fn the_load_path_of_the_papers_y_unloads_the_sides_under_thrust_and_balances() {
        let theta = 75f64.to_radians();
        let b = y_brace(theta, Vec2::new(0.0, -294.3));
        let p = preload(&b, [280.0, 140.0, 140.0], 900.0).unwrap();
        let lp = load_path(&b, p, 300.0, 30.0, 0.1).unwrap();
        // Locked legs: the thrust presses the body onto the central leg, the sides unload.
        assert!(
            lp.thrust_on_n[1] < p[1] - 50.0 && lp.thrust_on_n[0] > p[0] + 50.0,
            "{lp:?}"
        );
        let r = residual(&b, lp.thrust_on_n, 300.0, Vec2::zeros());
        assert!(r.iter().all(|v| v.abs() < 1e-6), "{r:?}");
        // Re-braced, the sides are back at their preload, still in balance.
        assert!((lp.rebraced_n[1] - p[1]).abs() < 1e-6, "{lp:?}");
        let r = residual(&b, lp.rebraced_n, 300.0, Vec2::zeros());
        assert!(r.iter().all(|v| v.abs() < 1e-6), "{r:?}");
        // This brace's self-stress presses every leg: off and retracting, all stay above preload.
        for (state, f) in [
            (LoadState::ThrustOff, lp.thrust_off_n),
            (LoadState::Retract, lp.retract_n),
        ] {
            assert!(
                f.iter().zip(&p).all(|(a, b)| a >= &(b - 40.0)),
                "{state}: {f:?}"
            );
        }
        let r = residual(&b, lp.retract_n, -30.0, Vec2::zeros());
        assert!(r.iter().all(|v| v.abs() < 1e-6), "{r:?}");
    }

    #[test]
    fn a_brace_standing_on_the_floor_is_lifted_off_by_the_retract() {
        // Both side legs down on the floor: only the weight holds the body down.
        let b = y_brace(-60f64.to_radians(), Vec2::new(0.0, -294.3));
        let p = preload(&b, [20.0, 20.0, 20.0], 900.0).unwrap();
        let lp = load_path(&b, p, 300.0, 400.0, 0.1).unwrap();
        assert!(lp.retract_n.iter().any(|&f| f < 0.0), "{lp:?}");
    }
}
