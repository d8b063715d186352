//! The brace as the compliant structure it is (statics (5) of docs/bracing.md): the legs are
//! not two-force members (the side joints' worm gears and the central leg's mount hold torque),
//! so a stuck tip is a spring in two directions, and what it carries follows the body's small
//! displacement, not the leg's axis.
//!
//! Each tip is a 2x2 spring: the leg's axial compliance (`legs.stiffness_n_per_m`) along the
//! leg, in series with the rock's normal and tangential (stick) compliance at the contact
//! (`BraceCompliance`, the simulator's rock). The body's stiffness is the sum of the tips'
//! through their lever arms (and the holder's grip while it holds). Through the controller's
//! sequence, all linear:
//!
//! 1. **Hard bracing**, the holder gripping (its grip a spring carrying the weight): every leg
//!    extends at the same speed, each stopping once it reaches the hard threshold; a stopped leg
//!    stays stopped while its partners push on (the controller's preload, not a planned one).
//! 2. **Hand-over**: the holder's load goes onto the brace (the body settles by the brace's
//!    compliance; `Settled`), then every leg that fell a tenth under the threshold pushes back
//!    to it (`HandedOver`, the preload the drill starts from).
//! 3. **Drilling** at a thrust, as the controller does it: the thrust ramps up with the legs
//!    locked until a side leg sags `sag_fraction` under its pre-drill force (`ThrustOn`); then
//!    the controller holds it in that band (by the central leg when it points up, by itself
//!    when down; `HeldLow`, `HeldHigh`); at depth the thrust ramps off from either end of the
//!    band, the central leg shortening while a down-pointing side leg sags under it
//!    (`Unloading`, `Unloaded`), and the retract pulls the other way (`Retract`). The thrust
//!    gone at once (a halt) is judged by the load path (4) only.
//!
//! In every state each tip must keep `contact_floor_n` of normal force and a tangential share
//! within `mu * tip_friction_fraction` (hard-braced in the grip, within `mu`: a slip while held
//! refuses the brace but drops nothing).

use nalgebra::{Matrix2, Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use stinger_proto::compliance::BraceCompliance;
use stinger_proto::{Leg, Vec2};

/// How far under the hard threshold a leg falls before the hand-over pushes it back (the
/// controller's re-brace trigger: a tenth).
pub const HANDOVER_REBRACE_FRACTION: f64 = stinger_proto::compliance::HANDOVER_REBRACE_FRACTION;

/// A state of the compliant brace, in the order the controller goes through them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SettleState {
    /// Hard-braced, the holder still gripping.
    HardBraced,
    /// The holder let go, before any leg pushed back.
    Settled,
    /// The hand-over done: the legs it unloaded pushed back to the hard threshold.
    HandedOver,
    /// The thrust rising with the legs locked, until a side leg is re-braced.
    ThrustOn,
    /// The thrust on, each sagging side leg held at the bottom of its band.
    HeldLow,
    /// The thrust on, each sagging side leg brought back to its pre-drill force.
    HeldHigh,
    /// The thrust coming off, a down-pointing side leg at the bottom of its band.
    Unloading,
    /// The thrust off, the central leg shortened to keep a down-pointing side leg in its band.
    Unloaded,
    /// The retract pulling the bit back, once the thrust is off.
    Retract,
}

impl std::fmt::Display for SettleState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SettleState::HardBraced => "hard-braced in the grip",
            SettleState::Settled => "once the holder lets go",
            SettleState::HandedOver => "after the hand-over",
            SettleState::ThrustOn => "as the thrust rises",
            SettleState::HeldLow => "under the thrust, its side leg sagging",
            SettleState::HeldHigh => "under the thrust, its side leg re-braced",
            SettleState::Unloading => "as the thrust comes off",
            SettleState::Unloaded => "once the thrust is off",
            SettleState::Retract => "while the retract pulls the bit",
        })
    }
}

/// One leg's geometry for the compliant model (world axes, relative to the body point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipGeometry {
    /// The tip relative to the body point.
    pub tip_rel_m: Vec2,
    /// Unit leg direction, hip to tip.
    pub dir: Vec2,
    /// Unit normal of the rock there, out of the rock.
    pub normal: Vec2,
}

/// The brace's compliant model: geometry, stiffness, loads.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleModel {
    tips: [TipGeometry; 3],
    k_tip: [Matrix2<f64>; 3],
    k_body: Matrix3<f64>,
    k_holder: Matrix3<f64>,
    weight: Vector3<f64>,
    /// The wrench on the body per newton of thrust.
    thrust: Vector3<f64>,
    hard_n: f64,
    side_up: [bool; 2],
    landing_n: f64,
}

/// The rock's force on one tip, split along the normal and the face.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TipForce {
    /// Along the normal (pushing the tip off the rock), N.
    pub normal_n: f64,
    /// Along the face, signed (the normal turned +90 deg), N; the landing's share included.
    pub tangential_n: f64,
    /// Along the leg (its compression, what its sensor reads), N.
    pub axial_n: f64,
}

/// A state's tip forces, by `Leg`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateForces {
    /// Which state.
    pub state: SettleState,
    /// The tips' forces.
    pub tips: [TipForce; 3],
}

/// A brace state: the legs' extensions past first contact and the body's displacement.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pose {
    ext: [f64; 3],
    u: Vector3<f64>,
}

fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// A tip's stiffness: the leg's axial compliance in series with the rock's normal compliance,
/// both along the contact's normal, and the stick spring along the face, as the simulator's
/// contact law has it. (Taken along the leg's axis instead, the leg's compliance couples the two
/// directions and gives a smaller tangential share: on `Asymmetric-1` 0.001/0.285 against the
/// simulator's 0.132/0.445 hard-braced, where this law gives 0.126/0.399.)
fn tip_stiffness(t: &TipGeometry, k_leg: f64, c: &BraceCompliance) -> Option<Matrix2<f64>> {
    let outer = |v: Vec2| Matrix2::new(v.x * v.x, v.x * v.y, v.y * v.x, v.y * v.y);
    let tan = perp(t.normal);
    let compliance = outer(t.normal) / k_leg
        + outer(t.normal) / c.rock_normal_stiffness_n_per_m
        + outer(tan) / c.rock_tangential_stiffness_n_per_m;
    compliance.try_inverse()
}

/// The 2x3 map from the body's (dx, dy, dyaw) to the tip's displacement.
fn jac(r: Vec2) -> nalgebra::Matrix2x3<f64> {
    let p = perp(r);
    nalgebra::Matrix2x3::new(1.0, 0.0, p.x, 0.0, 1.0, p.y)
}

impl SettleModel {
    /// The model of a brace; `None` when a spring is degenerate (a stiffness not positive).
    pub fn new(
        tips: [TipGeometry; 3],
        leg_stiffness_n_per_m: f64,
        compliance: &BraceCompliance,
        weight_n: Vec2,
        drill_axis: Vec2,
        drill_origin_rel_m: Vec2,
        side_angles_rad: [f64; 2],
    ) -> Option<SettleModel> {
        let mut k_tip = [Matrix2::zeros(); 3];
        let mut k_body = Matrix3::zeros();
        for (i, t) in tips.iter().enumerate() {
            k_tip[i] = tip_stiffness(t, leg_stiffness_n_per_m, compliance)?;
            let j = jac(t.tip_rel_m);
            k_body += j.transpose() * k_tip[i] * j;
        }
        let push = -drill_axis;
        let thrust = Vector3::new(
            push.x,
            push.y,
            drill_origin_rel_m.x * push.y - drill_origin_rel_m.y * push.x,
        );
        Some(SettleModel {
            tips,
            k_tip,
            k_body,
            k_holder: Matrix3::from_diagonal(&Vector3::new(
                compliance.holder_stiffness_n_per_m,
                compliance.holder_stiffness_n_per_m,
                compliance.holder_stiffness_nm_per_rad,
            )),
            weight: Vector3::new(weight_n.x, weight_n.y, 0.0),
            thrust,
            hard_n: compliance.hard_threshold_n,
            side_up: side_angles_rad.map(|a| a > 0.0),
            landing_n: 0.0,
        })
    }

    /// The same brace with each tip keeping `tangential_n` along the rock from its landing, in
    /// whichever direction is worse: a tip lands sliding (the legs approach at the contact
    /// speed and the stick spring's damping drags it), so its spring keeps up to `mu` times the
    /// soft-bracing force when the leg stops.
    pub fn with_landing(mut self, tangential_n: f64) -> SettleModel {
        self.landing_n = tangential_n.max(0.0);
        self
    }

    /// The body's balance for extensions `ext` under `load` (relative to the holder's rest,
    /// which carries the weight), with or without the grip.
    fn balance(&self, ext: [f64; 3], load: Vector3<f64>, held: bool) -> Option<Pose> {
        let mut rhs = load;
        for ((t, k), e) in self.tips.iter().zip(&self.k_tip).zip(ext) {
            rhs -= jac(t.tip_rel_m).transpose() * (k * t.dir) * e;
        }
        let k = if held {
            self.k_body + self.k_holder
        } else {
            self.k_body
        };
        let u = k.lu().solve(&rhs)?;
        Some(Pose { ext, u })
    }

    fn forces(&self, p: &Pose) -> [TipForce; 3] {
        std::array::from_fn(|i| {
            let t = &self.tips[i];
            let s = jac(t.tip_rel_m) * p.u + t.dir * p.ext[i];
            let f = -(self.k_tip[i] * s);
            let along = f.dot(&perp(t.normal));
            TipForce {
                normal_n: f.dot(&t.normal),
                tangential_n: along + self.landing_n.copysign(along),
                axial_n: -f.dot(&t.dir),
            }
        })
    }

    /// Extends the legs of `moving` at one speed from `p` (load and grip fixed) until each
    /// leg `watch[k]` reaches `target[k]`, stopping the mover of a watched leg when it does.
    /// `None` when a watched leg does not gain force from its mover.
    fn extend_until(
        &self,
        p: Pose,
        movers: &[(usize, usize, f64)],
        load: Vector3<f64>,
        held: bool,
    ) -> Option<Pose> {
        let base = self.balance(p.ext, load, held)?;
        let mut moving: Vec<(usize, usize, f64)> = movers.to_vec();
        let mut cur = base;
        // Each pass stops at least one mover.
        for _ in 0..6 {
            if moving.is_empty() {
                break;
            }
            let now = self.forces(&cur);
            let mut step = cur.ext;
            for &(m, _, _) in &moving {
                step[m] += 1e-4;
            }
            let probe = self.forces(&self.balance(step, load, held)?);
            let mut best: Option<(f64, usize)> = None;
            for (k, &(_, w, target)) in moving.iter().enumerate() {
                let rate = (probe[w].axial_n - now[w].axial_n) / 1e-4;
                if rate <= 1e-6 {
                    continue;
                }
                let t = ((target - now[w].axial_n) / rate).max(0.0);
                if best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, k));
                }
            }
            let (t, k) = best.or_else(|| {
                // A single mover may run either way: the unloading's central leg shortens.
                let &[(_, w, target)] = moving.as_slice() else {
                    return None;
                };
                let rate = (probe[w].axial_n - now[w].axial_n) / 1e-4;
                (rate < -1e-6).then(|| ((target - now[w].axial_n) / rate, 0))
            })?;
            let mut ext = cur.ext;
            for &(m, _, _) in &moving {
                ext[m] += t;
            }
            cur = self.balance(ext, load, held)?;
            moving.remove(k);
        }
        Some(cur)
    }

    /// Hard bracing in the grip, then the hand-over: the states' forces and the brace the drill
    /// starts from. `None` when a leg could not reach its threshold.
    pub fn hand_over(&self) -> Option<(Vec<StateForces>, HandedOver)> {
        let zero = Vector3::zeros();
        let start = Pose {
            ext: [0.0; 3],
            u: zero,
        };
        let all: Vec<(usize, usize, f64)> = (0..3).map(|i| (i, i, self.hard_n)).collect();
        let hard = self.extend_until(start, &all, zero, true)?;
        // The grip carried the weight at rest and the brace's reaction since: it all moves onto
        // the brace.
        let settled = self.balance(hard.ext, self.weight, false)?;
        let mut out = vec![
            StateForces {
                state: SettleState::HardBraced,
                tips: self.forces(&hard),
            },
            StateForces {
                state: SettleState::Settled,
                tips: self.forces(&settled),
            },
        ];
        let mut cur = settled;
        for _ in 0..3 {
            let f = self.forces(&cur);
            let low: Vec<(usize, usize, f64)> = (0..3)
                .filter(|&i| f[i].axial_n < HANDOVER_REBRACE_FRACTION * self.hard_n)
                .map(|i| (i, i, self.hard_n))
                .collect();
            if low.is_empty() {
                break;
            }
            cur = self.extend_until(cur, &low, self.weight, false)?;
        }
        let tips = self.forces(&cur);
        out.push(StateForces {
            state: SettleState::HandedOver,
            tips,
        });
        Some((
            out,
            HandedOver {
                ext: cur.ext,
                preload_n: tips.map(|t| t.axial_n),
            },
        ))
    }

    /// The drilling states at `thrust_n` from the handed-over brace, as the controller drills:
    /// the thrust ramps up with the legs locked until a side leg sags `sag_fraction` under its
    /// pre-drill force (`ThrustOn`); from there that leg is held in its band, between that and
    /// its pre-drill force, by the central leg when it points up and by itself when down
    /// (`Held`, both ends of the band); the retract pulls `pull_n` once the thrust is off and
    /// the preload given back (`Retract`). The forces are affine in the thrust along each
    /// stretch and the friction cone is convex, so these ends cover the whole ramp.
    pub fn drilling(
        &self,
        from: &HandedOver,
        thrust_n: f64,
        pull_n: f64,
        sag_fraction: f64,
    ) -> Option<Vec<StateForces>> {
        let pre = from.preload_n;
        let at = |t: f64| -> Option<(Vector3<f64>, Pose)> {
            let load = self.weight + self.thrust * t;
            Some((load, self.balance(from.ext, load, false)?))
        };
        let (load, on) = at(thrust_n)?;
        let f_on = self.forces(&on);
        let sides = [Leg::Left.index(), Leg::Right.index()];
        let low = |i: usize| (1.0 - sag_fraction) * pre[i];
        // The thrust at which the first side leg reaches the bottom of its band, locked.
        let mut t_lock = thrust_n;
        for i in sides {
            let drop = pre[i] - f_on[i].axial_n;
            if f_on[i].axial_n < low(i) && drop > 0.0 {
                t_lock = t_lock.min(thrust_n * (pre[i] - low(i)) / drop);
            }
        }
        let locked = at(t_lock)?.1;
        let held = |target: &dyn Fn(usize) -> f64| -> Pose {
            let mut movers: Vec<(usize, usize, f64)> = sides
                .into_iter()
                .filter(|&i| f_on[i].axial_n < low(i))
                .map(|i| {
                    let up = self.side_up[i - Leg::Left.index()];
                    (if up { Leg::Central.index() } else { i }, i, target(i))
                })
                .collect();
            // Both held by the central leg: it stops once the first is back.
            movers.dedup_by_key(|m| m.0);
            self.extend_until(on, &movers, load, false).unwrap_or(on)
        };
        let bottom = held(&low);
        let top = held(&|i| pre[i]);
        let mut out = vec![
            StateForces {
                state: SettleState::ThrustOn,
                tips: self.forces(&locked),
            },
            StateForces {
                state: SettleState::HeldLow,
                tips: self.forces(&bottom),
            },
            StateForces {
                state: SettleState::HeldHigh,
                tips: self.forces(&top),
            },
        ];
        // The hole done, the thrust ramps off from wherever in the band the side legs stand;
        // a down-pointing side leg sagging under the band's bottom has the central leg shorten
        // (the body lowered back) until it holds it again; then the retract pulls.
        for drilled in [bottom, top] {
            let (ramp, end) = self.unload(&drilled, thrust_n, &low)?;
            let back = self.balance(end.ext, self.weight - self.thrust * pull_n, false)?;
            out.extend(
                [(SettleState::Unloading, ramp), (SettleState::Unloaded, end)].map(|(state, p)| {
                    StateForces {
                        state,
                        tips: self.forces(&p),
                    }
                }),
            );
            out.push(StateForces {
                state: SettleState::Retract,
                tips: self.forces(&back),
            });
        }
        Some(out)
    }

    /// The thrust ramped off from `drilled` (at `thrust_n`): the state where the first
    /// down-pointing side leg reaches the bottom of its band (`low`), and the end (thrust off,
    /// the central leg shortened to keep that leg there). Both the thrust-off state when none
    /// sags.
    fn unload(
        &self,
        drilled: &Pose,
        thrust_n: f64,
        low: &dyn Fn(usize) -> f64,
    ) -> Option<(Pose, Pose)> {
        let off = self.balance(drilled.ext, self.weight, false)?;
        let (f_on, f_off) = (self.forces(drilled), self.forces(&off));
        let sagging = [Leg::Left.index(), Leg::Right.index()]
            .into_iter()
            .filter(|&i| !self.side_up[i - Leg::Left.index()] && f_off[i].axial_n < low(i))
            .map(|i| {
                let span = f_on[i].axial_n - f_off[i].axial_n;
                let left = if span > 1e-9 {
                    ((low(i) - f_off[i].axial_n) / span).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                (i, left * thrust_n)
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((i, t)) = sagging else {
            return Some((off, off));
        };
        let ramp = self.balance(drilled.ext, self.weight + self.thrust * t, false)?;
        let c = Leg::Central.index();
        let end = self
            .extend_until(off, &[(c, i, low(i))], self.weight, false)
            .unwrap_or(off);
        Some((ramp, end))
    }
}

/// The brace after the hand-over: the legs' extensions and their forces (the preload the
/// controller drills from).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandedOver {
    ext: [f64; 3],
    /// The legs' axial forces, by `Leg`.
    pub preload_n: [f64; 3],
}

/// The first tip of a state outside its limits: too little normal force, or a tangential share
/// above `mu_use`. `None` when every tip holds.
pub fn first_failure(s: &StateForces, floor_n: f64, mu_use: f64) -> Option<(Leg, TipForce)> {
    Leg::ALL.into_iter().find_map(|leg| {
        let t = s.tips[leg.index()];
        (t.normal_n < floor_n || t.tangential_n.abs() > mu_use * t.normal_n).then_some((leg, t))
    })
}

/// The tangential share of a tip's normal force (infinite when it carries none).
pub fn share(t: &TipForce) -> f64 {
    if t.normal_n > 0.0 {
        t.tangential_n.abs() / t.normal_n
    } else {
        f64::INFINITY
    }
}

mod check;
mod screen;
pub use check::{check, of_plan, states, tips_of, variants, Checked};
pub(crate) use screen::planned_contacts_hold;

#[cfg(test)]
mod tests;
