//! The consumables as a fleet sees them: refilled or swapped by a support robot, and carried
//! over when the deployment robot moves the body to another section (they are the state's; the
//! full levels are the model's).

use stinger_proto::fleet::Supply;
use stinger_proto::Consumables;

use super::model::SimModel;
use super::state::SimState;

impl SimState {
    /// Energy drawn from the battery in use (since the start, or the last battery swap).
    pub(super) fn battery_used_j(&self) -> f64 {
        self.energy_j - self.battery_swapped_at_j
    }

    /// Battery energy left, drilling fluid left and bit wear now, under the model's battery.
    pub fn consumables(&self, m: &SimModel) -> Consumables {
        Consumables {
            battery_energy_j: (m.power.battery_energy_j - self.battery_used_j()).max(0.0),
            drilling_fluid_l: self.fluid_l,
            bit_wear: self.wear,
        }
    }

    /// A support robot swaps in a charged battery, fills the tank or fits a new bit. The
    /// energy used since the start keeps counting (it is what the robot spent).
    pub fn refill(&mut self, m: &SimModel, supply: Supply) {
        match supply {
            Supply::Battery => self.battery_swapped_at_j = self.energy_j,
            Supply::Fluid => self.fluid_l = m.power.drilling_fluid_l,
            Supply::Bit => self.wear = 0.0,
            // A grip is not refilled (the protocol refuses it before it gets here).
            Supply::Hold => {}
        }
        let now = self.consumables(m);
        self.truth.battery_energy_j = now.battery_energy_j;
        self.truth.drilling_fluid_l = now.drilling_fluid_l;
        self.truth.bit_wear = now.bit_wear;
    }
}

impl SimModel {
    /// The full levels: a charged battery, a full tank, a new bit.
    pub fn full_consumables(&self) -> Consumables {
        Consumables {
            battery_energy_j: self.power.battery_energy_j,
            drilling_fluid_l: self.power.drilling_fluid_l,
            bit_wear: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Scenario, Simulator};
    use stinger_proto::fleet::Supply;
    use stinger_proto::Setpoints;

    #[test]
    fn refills_restore_full_levels_and_the_energy_spent_keeps_counting() {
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
        let spent = sim.frame().energy_used_j;
        sim.refill(Supply::Battery);
        sim.refill(Supply::Fluid);
        let refilled = sim.consumables();
        assert_eq!(refilled.battery_energy_j, full.battery_energy_j);
        assert_eq!(refilled.drilling_fluid_l, full.drilling_fluid_l);
        assert_eq!(refilled.bit_wear, used.bit_wear);
        sim.step(&Setpoints::STOP, 0.001);
        assert!(sim.frame().energy_used_j > spent);
    }
}
