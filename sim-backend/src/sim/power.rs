//! The holder's grip and the electrical side of the stepping core (energy used, battery, supply
//! voltage with its sag and the voltage-drop fault).

use stinger_proto::Vec2;

use super::{JointRates, Simulator};

impl Simulator {
    /// The grip: a spring-damper to its anchor, capped; past the cap it gives way and
    /// re-anchors where the spring alone carries the capped load. Easing lowers the cap to its
    /// fraction of the load carried when the easing began.
    pub(super) fn holder_force(&mut self) -> (Vec2, f64) {
        let h = &self.holder_spec;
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
        let mut m =
            -(self.yaw - anchor_yaw) * h.stiffness_nm_per_rad - self.omega * h.damping_nm_s_per_rad;
        if m.abs() > max_torque_nm {
            m = max_torque_nm * m.signum();
            if h.stiffness_nm_per_rad > 0.0 {
                self.holder_anchor.1 = self.yaw + m / h.stiffness_nm_per_rad;
            }
        }
        (f, m)
    }

    pub(super) fn account_energy(
        &mut self,
        rates: &JointRates,
        spin: bool,
        advance: f64,
        dt_s: f64,
    ) {
        let p = &self.power;
        let eff = p.drive_efficiency;
        let mut watts = p.idle_power_w;
        for i in 0..3 {
            let v = rates.leg_mps[i];
            if v != 0.0 {
                watts += 2.0 + (self.truth.leg_axial_force_n[i] * v).abs() / eff;
            }
        }
        for i in 0..2 {
            let w = rates.side_rad_s[i];
            if w != 0.0 {
                watts += 2.0 + (self.truth.side_load_torque_nm[i] * w).abs() / eff;
            }
        }
        if rates.drill_mps != 0.0 {
            watts += 2.0 + (self.truth.bit_force_n * rates.drill_mps).abs() / eff;
        }
        if spin {
            watts += p.spin_power_w + self.truth.bit_force_n * advance / dt_s / eff;
        }
        self.energy_j += watts * dt_s;
        let soc = if p.battery_energy_j > 0.0 {
            (1.0 - self.battery_used_j() / p.battery_energy_j).max(0.0)
        } else {
            0.0
        };
        let mut volts = p.nominal_voltage_v * (0.85 + 0.15 * soc)
            - watts / p.nominal_voltage_v * p.internal_resistance_ohm;
        if let Some((drop, until)) = self.voltage_drop {
            if self.time_s < until {
                volts -= drop;
            } else {
                self.voltage_drop = None;
            }
        }
        self.truth.supply_voltage_v = volts.max(0.0);
    }
}
