//! [`SimWorld`]: what the fleet's simulated robots do physically to a simulated Stinger's world
//! (`docs/fleet.md`, keys `{ns}/sim/stinger/{id}/...`): place the body in a new section, grip
//! or ease it, refill its consumables. Only the simulator backend has a world; a real robot's
//! backend has none ([`crate::Backend::sim_world`] is `None`). Refusals are the wire's
//! ([`Rejected`], `out_of_range` naming the field); nothing changes on a refusal.

use stinger_proto::fleet::{SimGrip, SimGripReport, SimPlace, SimWorldReport, Supply};
use stinger_proto::wire::{RejectCode, Rejected};
use stinger_sim::{InitialJoints, PlacementMode, Simulator, Tunnel, TunnelSource};

use crate::sim_backend::SimBackend;

/// A simulated world the fleet acts on.
pub trait SimWorld {
    /// Replace the world: the same robot, power, sensors and grip, in a new section at a pose,
    /// gravity and friction; the body gripped at full load, the joints as they are (stowed);
    /// the clock and the consumables carry over. The caller checks the robot is stowed.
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

impl SimWorld for SimBackend {
    fn place(&mut self, place: &SimPlace) -> Result<SimWorldReport, Rejected> {
        place.check()?;
        let old = self.simulator();
        let mut s = self.scenario().clone();
        s.name = format!("{} at station {} m", s.name, place.station_m);
        s.tunnel =
            Tunnel::from_points(&s.name, &place.section_m).map_err(|e| refused("section_m", e))?;
        s.tunnel_source = TunnelSource::Polygon {
            points_m: place.section_m.clone(),
        };
        s.placement = place.pose;
        s.placement_mode = PlacementMode::Fixed;
        s.reach = None;
        s.gravity_mps2 = place.gravity_mps2;
        s.rock.friction_mu = place.friction_mu;
        // The joints stay as they are (the robot is stowed), so no encoder jumps.
        let truth = old.truth();
        s.initial = InitialJoints {
            leg_length_m: Some(truth.actuator_length_m),
            side_angle_rad: Some(truth.side_angle_rad),
        };
        s.holder.engaged = true;
        s.holder.release_at_s = None;
        // Scheduled faults belonged to the old world.
        s.faults.clear();
        s.validate().map_err(|e| refused("place", e))?;
        let mut sim = Simulator::new(&s).map_err(|e| refused("place", e))?;
        sim.continue_from(old);
        let report = world_report(&sim);
        self.replace_world(s, sim);
        Ok(report)
    }

    fn grip(&mut self, grip: SimGrip) -> Result<SimGripReport, Rejected> {
        grip.check()?;
        let sim = self.simulator_mut();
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
        let sim = self.simulator_mut();
        for s in supplies {
            sim.refill(*s);
        }
        Ok(world_report(sim))
    }
}
