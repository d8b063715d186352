//! The consumables as a fleet sees them: refilled or swapped by a support robot, and carried
//! over when the deployment robot moves the body to another section (a new world, the same
//! robot and batteries).

use stinger_proto::fleet::Supply;
use stinger_proto::Consumables;

use super::Simulator;
use crate::scenario::PowerSpec;

impl Simulator {
    /// Energy drawn from the battery in use (since the start, or the last battery swap).
    pub(super) fn battery_used_j(&self) -> f64 {
        self.energy_j - self.battery_swapped_at_j
    }

    /// Battery energy left, drilling fluid left and bit wear now.
    pub fn consumables(&self) -> Consumables {
        Consumables {
            battery_energy_j: (self.power.battery_energy_j - self.battery_used_j()).max(0.0),
            drilling_fluid_l: self.fluid_l,
            bit_wear: self.wear,
        }
    }

    /// The full levels: a charged battery, a full tank, a new bit.
    pub fn full_consumables(&self) -> Consumables {
        Consumables {
            battery_energy_j: self.power.battery_energy_j,
            drilling_fluid_l: self.power.drilling_fluid_l,
            bit_wear: 0.0,
        }
    }

    /// Battery and consumable figures in use.
    pub fn power(&self) -> &PowerSpec {
        &self.power
    }

    /// A support robot swaps in a charged battery, fills the tank or fits a new bit. The
    /// energy used since the start keeps counting (it is what the robot spent).
    pub fn refill(&mut self, supply: Supply) {
        match supply {
            Supply::Battery => self.battery_swapped_at_j = self.energy_j,
            Supply::Fluid => self.fluid_l = self.power.drilling_fluid_l,
            Supply::Bit => self.wear = 0.0,
        }
        let now = self.consumables();
        self.truth.battery_energy_j = now.battery_energy_j;
        self.truth.drilling_fluid_l = now.drilling_fluid_l;
        self.truth.bit_wear = now.bit_wear;
    }

    /// This world takes over from `old` (the same robot placed in another section): the clock,
    /// the energy used, the battery, the fluid and the bit's wear carry over, so time never
    /// goes back and nothing is refilled by moving.
    pub fn continue_from(&mut self, old: &Simulator) {
        self.time_s = old.time_s;
        self.energy_j = old.energy_j;
        self.battery_swapped_at_j = old.battery_swapped_at_j;
        self.fluid_l = old.fluid_l;
        self.wear = old.wear;
        let (f, m) = (self.truth.net_force_n, self.truth.net_moment_nm);
        self.finish_truth(f, m, 0.0, &super::JointRates::default());
        self.truth.supply_voltage_v = old.truth.supply_voltage_v;
        self.frame = self.read_sensors();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;
    use stinger_proto::Setpoints;

    #[test]
    fn refills_restore_full_levels_and_a_new_world_keeps_the_old_levels() {
        let scenario = Scenario::builtin("paper").unwrap();
        let mut sim = Simulator::new(&scenario).unwrap();
        let spin = Setpoints {
            drill_spin: true,
            ..Setpoints::STOP
        };
        for _ in 0..2000 {
            sim.step(&spin, 0.001);
        }
        let used = sim.consumables();
        let full = sim.full_consumables();
        assert!(used.battery_energy_j < full.battery_energy_j);
        assert!(used.drilling_fluid_l < full.drilling_fluid_l);
        let mut next = Simulator::new(&scenario).unwrap();
        next.continue_from(&sim);
        assert_eq!(next.consumables(), used);
        assert_eq!(next.time_s(), sim.time_s());
        let frame = next.step(&Setpoints::STOP, 0.001);
        assert!(frame.time_s > sim.time_s());
        next.refill(Supply::Battery);
        next.refill(Supply::Fluid);
        let refilled = next.consumables();
        assert_eq!(refilled.battery_energy_j, full.battery_energy_j);
        assert_eq!(refilled.drilling_fluid_l, full.drilling_fluid_l);
        // The energy the robot spent keeps counting across the swap.
        assert!(next.frame().energy_used_j >= sim.frame().energy_used_j);
    }
}
