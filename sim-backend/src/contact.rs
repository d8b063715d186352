//! Penalty contact of a point (a leg tip) against the wall: normal force from penetration with
//! damping, and Coulomb friction as a tangential spring anchored at the stick point, capped at
//! mu * N (slipping drags the anchor along).

use stinger_proto::Vec2;

use crate::tunnel::{ProbeCache, Tunnel, WallProbe};

/// A leg tip's contact state, carried from step to step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct TipContact {
    /// Where the tip stuck to the rock (friction spring's anchor), while in contact.
    anchor: Option<Vec2>,
    /// A lower bound of the tip's clearance at `probe_at`, to skip wall queries in open air.
    clearance_m: f64,
    /// Where the last wall query was made.
    probe_at: Vec2,
    /// The rock under this tip has crumbled by this much (fault `TipSlip`).
    pub(crate) recess_m: f64,
    /// Friction there is scaled by this (1 = intact rock).
    pub(crate) mu_scale: f64,
    /// Distance slipped since the start.
    pub(crate) slip_total_m: f64,
    /// Wall segments near the tip, for fast queries while it rests on the rock.
    cache: ProbeCache,
}

/// The rock's parameters as the contact sees them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ContactLaw {
    /// Series stiffness of leg and rock.
    pub stiffness_n_per_m: f64,
    /// Hunt-Crossley damping: coefficient per newton of spring force.
    pub damping_s_per_m: f64,
    /// Cap of the normal damping coefficient.
    pub max_damping_n_s_per_m: f64,
    /// Stiffness of the stick spring.
    pub tangential_stiffness_n_per_m: f64,
    /// Damping of the stick spring.
    pub friction_damping_n_s_per_m: f64,
    /// Friction coefficient.
    pub mu: f64,
}

impl ContactLaw {
    /// Normal force at `depth_m` in the rock, deepening at `rate_mps`: spring plus
    /// Hunt-Crossley damping, which vanishes as the tip first touches (no force jump on
    /// contact) and grows with the load; never pulling.
    pub(crate) fn normal_force(&self, depth_m: f64, rate_mps: f64) -> f64 {
        let spring = self.stiffness_n_per_m * depth_m;
        let c = (self.damping_s_per_m * spring).min(self.max_damping_n_s_per_m);
        (spring + c * rate_mps).max(0.0)
    }
}

/// What one contact produced this step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactResult {
    /// Force of the rock on the robot at the tip, world frame.
    pub force_n: Vec2,
    /// Normal force (pushing the tip out of the rock), >= 0.
    pub normal_force_n: f64,
    /// Tangential (friction) force, signed along the wall tangent (normal rotated +90 deg).
    pub tangential_force_n: f64,
    /// Unit wall normal into the tunnel.
    pub normal: Vec2,
    /// How deep the tip is in the rock.
    pub penetration_m: f64,
    /// Pressing on the rock.
    pub in_contact: bool,
    /// Friction is at its cap and the tip slides.
    pub slipping: bool,
}

impl TipContact {
    /// A fresh contact that knows nothing yet.
    pub(crate) fn new() -> Self {
        Self {
            anchor: None,
            clearance_m: 0.0,
            probe_at: Vec2::zeros(),
            recess_m: 0.0,
            mu_scale: 1.0,
            slip_total_m: 0.0,
            cache: ProbeCache::default(),
        }
    }

    /// Contact force on a tip at `p` moving at `v`.
    pub(crate) fn update(
        &mut self,
        tunnel: &Tunnel,
        law: &ContactLaw,
        p: Vec2,
        v: Vec2,
    ) -> ContactResult {
        // The wall cannot come closer than the distance the tip moved since the last query.
        // (A tip in the rock has no clearance to spend: no distance to take then.)
        if self.clearance_m > 0.0 && self.clearance_m - (p - self.probe_at).norm() > 0.0 {
            self.anchor = None;
            return ContactResult::default();
        }
        let probe: WallProbe = tunnel.probe_cached(p, &mut self.cache);
        let depth = -probe.clearance_m - self.recess_m;
        self.probe_at = p;
        self.clearance_m = -depth;
        if depth <= 0.0 {
            self.anchor = None;
            return ContactResult::default();
        }
        let n = probe.normal;
        let t = Vec2::new(-n.y, n.x);
        let fn_ = law.normal_force(depth, -v.dot(&n));
        let anchor = *self.anchor.get_or_insert(p);
        let s = (p - anchor).dot(&t);
        let kt = law.tangential_stiffness_n_per_m;
        let ft_trial = -kt * s - law.friction_damping_n_s_per_m * v.dot(&t);
        let cap = law.mu * self.mu_scale * fn_;
        let (ft, slipping) = if ft_trial.abs() <= cap {
            (ft_trial, false)
        } else {
            let ft = cap * ft_trial.signum();
            // Re-anchor so the spring alone carries the capped force.
            let new_anchor = p + t * (ft / kt);
            self.slip_total_m += (new_anchor - anchor).norm();
            self.anchor = Some(new_anchor);
            (ft, true)
        };
        ContactResult {
            force_n: n * fn_ + t * ft,
            normal_force_n: fn_,
            tangential_force_n: ft,
            normal: n,
            penetration_m: depth,
            in_contact: fn_ > 0.0,
            slipping,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::rectangle;

    fn law(mu: f64) -> ContactLaw {
        ContactLaw {
            stiffness_n_per_m: 1.0e5,
            damping_s_per_m: 0.0,
            max_damping_n_s_per_m: 0.0,
            tangential_stiffness_n_per_m: 1.0e5,
            friction_damping_n_s_per_m: 0.0,
            mu,
        }
    }

    #[test]
    fn pressing_gives_normal_force_and_dragging_is_capped_at_mu_n() {
        let t = rectangle(2.0, 2.0).unwrap();
        let mut c = TipContact::new();
        let r = c.update(&t, &law(0.5), Vec2::new(0.0, -0.001), Vec2::zeros());
        assert!((r.normal_force_n - 100.0).abs() < 1e-9);
        // Drag 0.2 mm along the floor: the spring asks for 20 N, below the 50 N cap: sticks.
        let r = c.update(&t, &law(0.5), Vec2::new(0.0002, -0.001), Vec2::zeros());
        assert!(!r.slipping && (r.force_n.x + 20.0).abs() < 1e-9, "{r:?}");
        // Drag 5 mm: 500 N asked, 50 N given, slipping.
        let r = c.update(&t, &law(0.5), Vec2::new(0.005, -0.001), Vec2::zeros());
        assert!(r.slipping && (r.force_n.x + 50.0).abs() < 1e-9, "{r:?}");
        assert!((r.tangential_force_n.abs() - 0.5 * r.normal_force_n).abs() < 1e-9);
        // Back off the wall: no force, anchor forgotten.
        let r = c.update(&t, &law(0.5), Vec2::new(0.005, 0.01), Vec2::zeros());
        assert!(!r.in_contact && r.force_n == Vec2::zeros());
    }
}
