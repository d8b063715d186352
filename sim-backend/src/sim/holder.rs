//! The deployment robot's grip on the body: what it is asked (grip, ease, release), what it
//! reports (load fraction, how far the body moved) and the force it exerts.

use stinger_proto::Vec2;

use super::event_index;
use super::model::SimModel;
use super::state::SimState;
use crate::error::SimError;
use crate::fault::FaultEvent;

impl SimState {
    /// The deployment robot grips the body with its full grip: where the body is now if it had
    /// let go; a grip already closed keeps where it holds the body (its anchor) and takes back
    /// its full load, as `ease(1.0)` does. Re-anchored where the body hangs, a grip that only
    /// repeats itself would let the body sink its sag again (as the legs let go in `release`,
    /// the deployer's repeated grip dropped the body 2.8 mm more).
    pub fn grip(&mut self) {
        if self.holder_engaged {
            self.holder_load_fraction = 1.0;
            self.holder_ease_base = None;
            self.holder_release_at_s = None;
        } else {
            self.engage_holder();
        }
    }

    /// The deployment robot eases its grip to carry `load_fraction` (0 to 1) of the load (force
    /// and torque) it carried when it began to ease: 0 lets go, 1 grips fully again; a grip taken
    /// while released closes where the body is now. Bad input changes nothing.
    pub fn ease(&mut self, load_fraction: f64) -> Result<(), SimError> {
        if !(0.0..=1.0).contains(&load_fraction) {
            return Err(SimError::OutOfRange {
                field: "load_fraction",
                value: load_fraction,
                allowed: "0 ..= 1".into(),
            });
        }
        if load_fraction == 0.0 {
            self.release_holder();
            return Ok(());
        }
        if !self.holder_engaged {
            self.engage_holder();
        }
        if load_fraction >= 1.0 {
            self.holder_ease_base = None;
        } else if self.holder_ease_base.is_none() {
            self.holder_origin = self.pos;
            self.holder_ease_base = Some((
                self.truth.holder_force_n.norm(),
                self.truth.holder_torque_nm.abs(),
            ));
        }
        self.holder_load_fraction = load_fraction;
        Ok(())
    }

    /// The deployment robot lets go of the body.
    pub fn release_holder(&mut self) {
        if self.holder_engaged {
            self.holder_engaged = false;
            self.holder_load_fraction = 0.0;
            self.holder_ease_base = None;
            self.truth.holder_engaged = false;
            self.seen[event_index(FaultEvent::HolderReleased)] = true;
        }
    }

    /// The deployment robot grips the body again where it is now.
    pub fn engage_holder(&mut self) {
        self.holder_engaged = true;
        self.holder_load_fraction = 1.0;
        self.holder_ease_base = None;
        self.holder_origin = self.pos;
        self.holder_release_at_s = None;
        self.holder_anchor = (self.pos, self.yaw);
        self.truth.holder_engaged = true;
    }

    /// True while the deployment robot grips the body.
    pub fn holder_engaged(&self) -> bool {
        self.holder_engaged
    }

    /// How far the body has moved from where the holder last gripped it or began to ease (what
    /// the deployment robot's arm encoders see), 0 when released.
    pub fn holder_moved_m(&self) -> f64 {
        if self.holder_engaged {
            (self.pos - self.holder_origin).norm()
        } else {
            0.0
        }
    }

    /// The share of its full grip the holder carries now (0 when released).
    pub fn holder_load_fraction(&self) -> f64 {
        if self.holder_engaged {
            self.holder_load_fraction
        } else {
            0.0
        }
    }

    /// The grip: a spring-damper to its anchor, capped; past the cap it gives way and
    /// re-anchors where the spring alone carries the capped load. Easing lowers the cap to its
    /// fraction of the load carried when the easing began.
    pub(super) fn holder_force(&mut self, m: &SimModel) -> (Vec2, f64) {
        let h = &m.holder;
        let (anchor, anchor_yaw) = self.holder_anchor;
        let mut f = -(self.pos - anchor) * h.stiffness_n_per_m - self.vel * h.damping_n_s_per_m;
        let fmag = f.norm();
        let (max_force_n, max_torque_nm) = match self.holder_ease_base {
            Some((force_n, torque_nm)) => (
                h.max_force_n.min(force_n * self.holder_load_fraction),
                h.max_torque_nm.min(torque_nm * self.holder_load_fraction),
            ),
            None => (h.max_force_n, h.max_torque_nm),
        };
        if fmag > max_force_n {
            f *= max_force_n / fmag.max(f64::MIN_POSITIVE);
            if h.stiffness_n_per_m > 0.0 {
                self.holder_anchor.0 = self.pos + f / h.stiffness_n_per_m;
            }
        }
        let mut torque =
            -(self.yaw - anchor_yaw) * h.stiffness_nm_per_rad - self.omega * h.damping_nm_s_per_rad;
        if torque.abs() > max_torque_nm {
            torque = max_torque_nm * torque.signum();
            if h.stiffness_nm_per_rad > 0.0 {
                self.holder_anchor.1 = self.yaw + torque / h.stiffness_nm_per_rad;
            }
        }
        (f, torque)
    }
}
