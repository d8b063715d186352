//! The drill unit in the stepping core: the bit against the rock along the drill axis, and the
//! cutting (advance with thrust above a threshold, capped; wear; fluid).

use stinger_proto::Vec2;

use super::model::SimModel;
use super::path::Hole;
use super::state::SimState;
use super::{cross, JointRates};
use crate::contact::ContactResult;

/// A bit meeting the face within this of a hole's mouth is at that hole again.
const HOLE_SAME_M: f64 = 0.01;

impl SimState {
    /// The bit against the rock along the drill axis. Once a hole is collared it is a line fixed
    /// in the rock (its mouth and axis): while the bit is in it, its bottom is `depth_m` beyond
    /// the mouth along that axis, whatever the body does (the rock's face around the mouth no
    /// longer matters, so a body that shifts or turns a little cannot make the bit meet the face
    /// anew). Outside a hole the face is found along the drill axis. The reaction acts along the
    /// drill axis through the body point, so it has no moment.
    /// `rot` turns a body-frame vector into the world frame (the step's one sin/cos of the
    /// yaw).
    pub(super) fn bit_force(
        &mut self,
        m: &SimModel,
        rot: impl Fn(Vec2) -> Vec2,
        rates: &JointRates,
    ) -> (Vec2, f64) {
        let d = &m.spec.drill;
        let (s, c) = self.drill_trig.of(self.drill_align);
        let axis = rot(Vec2::new(-s, c));
        let reach = d.base_reach_m + self.drill_ext;
        let bit = self.pos + axis * reach;
        let in_hole = self.hole.filter(|h| (bit - h.mouth).dot(&h.axis) > 0.0);
        self.bit_in_hole = in_hole.is_some();
        // In open air with room to spare (and no hole under way), skip the ray cast.
        let moved = (bit - self.bit_probe_at).norm();
        if in_hole.is_none() && self.depth_m == 0.0 && self.bit_clearance_m - moved > 0.0 {
            self.truth.bit.set(bit, &ContactResult::default(), 0.0);
            self.truth.bit_force_n = 0.0;
            return (Vec2::zeros(), 0.0);
        }
        // The clearance only serves the skip above, which needs `depth_m == 0`; once a hole
        // is under way `depth_m` stays above 0 (it is reset only with a new hole, which cuts at
        // once, or by a placement, which forgets the probe), so a probe then would never be read.
        if self.depth_m == 0.0 {
            self.bit_probe_at = bit;
            self.bit_clearance_m = m.tunnel.probe(bit).clearance_m;
        } else if in_hole.is_none() && self.drill_path.clear(&m.tunnel, self.pos, bit, reach) {
            // Out of its hole (drawn back after it), with the drill's whole line in open air:
            // the ray cast would meet the wall beyond the bit (or not at all), so no
            // penetration, the same result as the full path below gives then.
            self.truth.bit.set(bit, &ContactResult::default(), 0.0);
            self.truth.bit_force_n = 0.0;
            return (Vec2::zeros(), cross(bit - self.pos, Vec2::zeros()));
        }
        let pen = match in_hole {
            Some(h) => Some((bit - h.mouth).dot(&h.axis) - self.depth_m),
            None => m.tunnel.ray_to_wall(self.pos, axis, reach + 0.5).map(|w| {
                let mouth = self.pos + axis * w;
                let depth = match self.hole {
                    Some(h) if (h.mouth - mouth).norm() < HOLE_SAME_M => self.depth_m,
                    _ => 0.0,
                };
                reach - w - depth
            }),
        };
        let mut r = ContactResult::default();
        if let Some(pen) = pen.filter(|&p| p > 0.0) {
            let rate = rates.drill_mps + self.vel.dot(&axis);
            let fb = m.law.normal_force(pen, rate);
            r = ContactResult {
                force_n: -axis * fb,
                normal_force_n: fb,
                tangential_force_n: 0.0,
                normal: -axis,
                penetration_m: pen,
                in_contact: fb > 0.0,
                slipping: false,
            };
        }
        self.truth.bit.set(bit, &r, 0.0);
        self.truth.bit_force_n = r.normal_force_n;
        (r.force_n, cross(bit - self.pos, r.force_n))
    }

    /// Cuts rock when the spinning bit presses hard enough; returns the advance this step.
    pub(super) fn drill(&mut self, m: &SimModel, spin: bool, dt_s: f64) -> f64 {
        if spin && self.fluid_l > 0.0 {
            self.fluid_l = (self.fluid_l - m.power.fluid_rate_l_per_s * dt_s).max(0.0);
        }
        let fb = self.truth.bit_force_n;
        if !spin || fb <= m.rock.drill_threshold_n || self.wear >= 1.0 {
            return 0.0;
        }
        let rate = (m.rock.drill_rate_mps_per_n * (fb - m.rock.drill_threshold_n))
            .min(m.rock.drill_max_rate_mps)
            * (1.0 - 0.7 * self.wear);
        let advance = rate * dt_s;
        // A bit still in its hole deepens it; else it collars a hole where its axis meets the
        // face (the same hole again when that is within `HOLE_SAME_M` of its mouth).
        if !self.bit_in_hole {
            let d = &m.spec.drill;
            let (s, c) = self.drill_trig.of(self.drill_align);
            let axis = self.pose().rotate(Vec2::new(-s, c));
            let wall = m
                .tunnel
                .ray_to_wall(self.pos, axis, d.base_reach_m + d.stroke_m + 0.5);
            if let Some(w) = wall {
                let mouth = self.pos + axis * w;
                match self.hole {
                    Some(h) if (h.mouth - mouth).norm() < HOLE_SAME_M => {}
                    _ => {
                        self.hole = Some(Hole { mouth, axis });
                        self.depth_m = 0.0;
                    }
                }
            }
        }
        self.depth_m += advance;
        self.wear = (self.wear + advance * m.rock.bit_wear_per_m).min(1.0);
        advance
    }
}
