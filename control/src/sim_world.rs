//! [`SimWorld`]: what the fleet's simulated robots do physically to a simulated Stinger's world
//! (`docs/fleet.md`, keys `{ns}/sim/stinger/{id}/...`): place the body in a new section, grip
//! or ease it, refill its consumables. Only the simulator backend has a world; a real robot's
//! backend has none ([`crate::Backend::sim_world`] is `None`). Refusals are the wire's
//! ([`Rejected`], `out_of_range` naming the field); nothing changes on a refusal.

use stinger_proto::fleet::{SimGrip, SimGripReport, SimPlace, SimWorldReport, Supply};
use stinger_proto::wire::{RejectCode, Rejected};
use stinger_sim::{Simulator, Tunnel};

/// A simulated world the fleet acts on.
pub trait SimWorld {
    /// Place the body in a new section at a pose, gravity and friction: the simulator's model
    /// is swapped (the same robot, power, sensors and grip) and its state kept
    /// ([`stinger_sim::Simulator::place`]): the body gripped at full load, the joints as they
    /// are (stowed); the clock, the consumables and the sensors carry over. The caller checks
    /// the robot is stowed.
    fn place(&mut self, place: &SimPlace) -> Result<SimWorldReport, Rejected>;

    /// Grip, ease, release or only report the deployment robot's grip.
    fn grip(&mut self, grip: SimGrip) -> Result<SimGripReport, Rejected>;

    /// Refill or swap consumables.
    fn refill(&mut self, supplies: &[Supply]) -> Result<SimWorldReport, Rejected>;
}

fn refused(field: &str, e: impl std::fmt::Display) -> Rejected {
    Rejected {
        code: RejectCode::OutOfRange,
        reason: format!("{field}: {e}"),
    }
}

fn grip_report(sim: &Simulator) -> SimGripReport {
    SimGripReport {
        load_fraction: sim.holder_load_fraction(),
        moved_m: sim.holder_moved_m(),
    }
}

fn world_report(sim: &Simulator) -> SimWorldReport {
    SimWorldReport {
        grip: grip_report(sim),
        consumables: sim.consumables(),
    }
}

// The world is the simulator's own: the backend lends it (`SimBackend::sim_world`).
impl SimWorld for Simulator {
    fn place(&mut self, place: &SimPlace) -> Result<SimWorldReport, Rejected> {
        place.check()?;
        let name = format!("section at station {} m", place.station_m);
        let tunnel =
            Tunnel::from_points(&name, &place.section_m).map_err(|e| refused("section_m", e))?;
        let sim = self;
        let model = sim
            .model()
            .in_section(tunnel, place.gravity_mps2, place.friction_mu)
            .map_err(|e| refused("place", e))?;
        // The model is swapped, the state kept: the joints as they are (the robot is stowed, so
        // no encoder jumps), the clock, the consumables, the sensors.
        sim.place(model, place.pose)
            .map_err(|e| refused("pose", e))?;
        Ok(world_report(sim))
    }

    fn grip(&mut self, grip: SimGrip) -> Result<SimGripReport, Rejected> {
        grip.check()?;
        let sim = self;
        match grip {
            SimGrip::Grip => sim.grip(),
            SimGrip::Ease { load_fraction } => sim
                .ease(load_fraction)
                .map_err(|e| refused("load_fraction", e))?,
            SimGrip::Release => sim.release(),
            SimGrip::Report => {}
        }
        Ok(grip_report(sim))
    }

    fn refill(&mut self, supplies: &[Supply]) -> Result<SimWorldReport, Rejected> {
        stinger_proto::fleet::SimRefill {
            supplies: supplies.to_vec(),
        }
        .check()?;
        let sim = self;
        for s in supplies {
            sim.refill(*s);
        }
        Ok(world_report(sim))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim_backend::SimBackend;
    use crate::Backend;
    use stinger_proto::{BodyPose, Setpoints};
    use stinger_sim::Scenario;

    fn site(pose: BodyPose) -> SimPlace {
        SimPlace {
            section_m: vec![[-0.9, 0.0], [0.9, 0.0], [0.9, 1.8], [-0.9, 1.8]],
            pose,
            gravity_mps2: [0.0, -9.7],
            friction_mu: 0.5,
            station_m: 12.0,
        }
    }

    #[test]
    fn place_swaps_the_section_and_keeps_clock_and_supplies_and_a_refusal_changes_nothing() {
        let mut b = SimBackend::new(&Scenario::builtin("paper").unwrap(), 1e-3).unwrap();
        let spin = Setpoints {
            drill_spin: true,
            ..Setpoints::STOP
        };
        for _ in 0..500 {
            b.advance(&spin, 1e-3);
        }
        let (time_s, used) = (b.simulator().time_s(), b.simulator().consumables());
        let pose = BodyPose {
            x_m: 0.0,
            y_m: 0.9,
            yaw_rad: 0.0,
        };
        let world = b.sim_world().expect("the simulator has a world");
        let report = world.place(&site(pose)).unwrap();
        assert_eq!(report.consumables, used);
        assert_eq!(report.grip.load_fraction, 1.0);
        let sim = b.simulator();
        assert_eq!(sim.time_s(), time_s);
        assert_eq!(sim.truth().pose, pose);
        assert_eq!(sim.tunnel().points_m(), &site(pose).section_m[..]);
        assert_eq!(sim.model().gravity_mps2(), [0.0, -9.7]);
        assert_eq!(sim.rock().friction_mu, 0.5);
        let (model, truth) = (sim.model().clone(), *sim.truth());
        let outside = BodyPose { y_m: 3.0, ..pose };
        let e = b.sim_world().unwrap().place(&site(outside)).unwrap_err();
        assert!(e.reason.starts_with("pose"), "{e:?}");
        assert_eq!(b.simulator().model(), &model);
        assert_eq!(b.simulator().truth(), &truth);
    }
}
