//! The deployment robot sets the body down in another section: the [`SimModel`] is swapped,
//! the [`SimState`] kept, but for what belonged to the old section.

use stinger_proto::{BodyPose, Vec2};

use super::model::SimModel;
use super::state::SimState;
use super::Simulator;
use crate::contact::TipContact;
use crate::error::{check_range, ScenarioError, SimError};

impl Simulator {
    /// Places the body at `pose` in the section of `model` (the same robot elsewhere): the
    /// model is swapped and the state kept. What carries is the robot's: the clock, the joints
    /// and the drill, the energy, battery, fluid and bit wear, the sensors (their noise stream
    /// and faults), the actuator and supply faults, the fault log. What belonged to the old
    /// section does not: the body rests at `pose` in the holder's full grip, the tips have no
    /// contact yet (and no crumbled rock), there is no hole, and the scenario's scheduled faults
    /// are dropped. Refused (a pose outside the new tunnel or out of range, joints outside the
    /// new robot's ranges): the error naming the field, and nothing changes.
    pub fn place(&mut self, model: SimModel, pose: BodyPose) -> Result<(), SimError> {
        check_placement(&model, &self.state, &pose)?;
        self.model = model;
        self.state.placed(&self.model, pose);
        Ok(())
    }
}

fn check_placement(m: &SimModel, s: &SimState, pose: &BodyPose) -> Result<(), SimError> {
    check_range("pose.x_m", pose.x_m, -1.0e3, 1.0e3)?;
    check_range("pose.y_m", pose.y_m, -1.0e3, 1.0e3)?;
    let pi = std::f64::consts::PI;
    check_range("pose.yaw_rad", pose.yaw_rad, -pi, pi)?;
    if !m.tunnel.contains(pose.position()) {
        return Err(ScenarioError::OutOfRange {
            field: "pose".into(),
            value: pose.y_m,
            allowed: format!("a point inside tunnel {}", m.tunnel.name()),
        }
        .into());
    }
    let (lmin, lmax) = m.spec.leg_length_range();
    for (i, l) in s.actuator_len.iter().enumerate() {
        check_range(&format!("leg_length_m[{i}]"), *l, lmin, lmax)?;
    }
    let j = &m.spec.side_joints;
    for (i, a) in s.side_angle.iter().enumerate() {
        check_range(
            &format!("side_angle_rad[{i}]"),
            *a,
            j.min_angle_rad,
            j.max_angle_rad,
        )?;
    }
    Ok(())
}

impl SimState {
    /// The body set down at `pose` under `m`, in the holder's full grip; the old section's
    /// contacts, hole and scheduled faults forgotten; the truth and the frame there.
    pub(super) fn placed(&mut self, m: &SimModel, pose: BodyPose) {
        let at = pose.position();
        self.pos = at;
        self.yaw = pose.yaw_rad;
        self.vel = Vec2::zeros();
        self.omega = 0.0;
        for tip in &mut self.tips {
            let slip_total_m = tip.slip_total_m;
            *tip = TipContact::new();
            tip.slip_total_m = slip_total_m;
        }
        self.prev_axial = [0.0; 3];
        self.hole = None;
        self.bit_in_hole = false;
        self.bit_clearance_m = 0.0;
        self.bit_probe_at = Vec2::zeros();
        self.drill_path = Default::default();
        self.depth_m = 0.0;
        self.engage_holder();
        self.pending.clear();
        self.settle(m);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::{FaultKind, ForceSensor};
    use crate::{InitialJoints, Scenario};
    use stinger_proto::Setpoints;

    const DT: f64 = 1.0e-3;

    /// The paper's robot after a while in its drift: side joints part open, the bit spun (fluid,
    /// energy, wear of nothing), a sensor fault, an encoder glitch under way.
    fn used_robot() -> Simulator {
        let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
        let sp = Setpoints {
            side_angle_target_rad: [Some(0.4), Some(0.5)],
            drill_spin: true,
            ..Setpoints::STOP
        };
        for _ in 0..1500 {
            sim.step(&sp, DT);
        }
        sim.inject(FaultKind::ForceSensorDropout {
            sensor: ForceSensor::Bit,
        });
        sim.inject(FaultKind::ActuatorStall {
            leg: stinger_proto::Leg::Left,
        });
        sim.step(&Setpoints::STOP, DT);
        sim
    }

    /// The scenario a fresh simulator would need to stand where `sim` was placed.
    fn equivalent(sim: &Simulator, section: &Scenario, gravity: [f64; 2], mu: f64) -> Scenario {
        let mut s = Scenario::builtin("paper").unwrap();
        s.tunnel = section.tunnel.clone();
        s.tunnel_source = section.tunnel_source.clone();
        s.placement = section.placement;
        s.gravity_mps2 = gravity;
        s.rock.friction_mu = mu;
        s.faults.clear();
        s.initial = InitialJoints {
            leg_length_m: Some(sim.truth().actuator_length_m),
            side_angle_rad: Some(sim.truth().side_angle_rad),
        };
        s
    }

    #[test]
    fn placing_in_another_section_swaps_the_model_and_keeps_the_robots_state() {
        let mut sim = used_robot();
        let before = sim.state().clone();
        let circle = Scenario::builtin("circle").unwrap();
        let (gravity, mu) = ([0.4, -9.5], 0.45);
        let model = sim
            .model()
            .in_section(circle.tunnel.clone(), gravity, mu)
            .unwrap();
        sim.place(model, circle.placement).unwrap();
        let s = sim.state();
        // The robot's state carries, bit for bit.
        assert_eq!(s.time_s.to_bits(), before.time_s.to_bits());
        assert_eq!(s.actuator_len, before.actuator_len);
        assert_eq!(s.side_angle, before.side_angle);
        assert_eq!(
            (s.drill_align, s.drill_ext),
            (before.drill_align, before.drill_ext)
        );
        assert_eq!(
            (s.energy_j, s.battery_swapped_at_j, s.fluid_l, s.wear),
            (
                before.energy_j,
                before.battery_swapped_at_j,
                before.fluid_l,
                before.wear
            )
        );
        assert!(before.fluid_l < sim.model().power.drilling_fluid_l && before.energy_j > 0.0);
        assert_eq!(s.stall_fault, before.stall_fault);
        assert_eq!(s.fault_log, before.fault_log);
        assert_eq!(
            s.truth.supply_voltage_v.to_bits(),
            before.truth.supply_voltage_v.to_bits()
        );
        // The sensors carry: their noise stream goes on (the frame at placement is the next
        // draw of the old stream) and the bit's dropout stays.
        let mut sensors = before.sensors.clone();
        let j = &sim.model().spec.side_joints;
        let expected = sensors.read(
            &sim.model().sensors,
            &s.truth,
            (j.min_angle_rad, j.max_angle_rad),
        );
        assert_eq!(s.frame, expected);
        assert_eq!(s.frame.drill.bit_force_n, 0.0);
        // The old section's part is gone: at rest at the new pose, gripped, no hole.
        assert_eq!(sim.truth().pose, circle.placement);
        assert_eq!((s.vel, s.omega), (Vec2::zeros(), 0.0));
        assert_eq!(sim.holder_load_fraction(), 1.0);
        assert_eq!(sim.holder_moved_m(), 0.0);
        assert!(s.hole.is_none() && s.depth_m == 0.0);

        // The new model is the one in use: the same model as a fresh simulator of the
        // equivalent scenario, and the same mechanics step by step (legs out onto the new wall).
        let scenario = equivalent(&sim, &circle, gravity, mu);
        let mut fresh = Simulator::new(&scenario).unwrap();
        assert_eq!(sim.model(), fresh.model());
        fresh.inject(FaultKind::ActuatorStall {
            leg: stinger_proto::Leg::Left,
        });
        let out = Setpoints {
            side_angle_target_rad: [Some(1.2); 2],
            leg_velocity_mps: [0.02; 3],
            ..Setpoints::STOP
        };
        let mut touched = false;
        for k in 0..20_000 {
            sim.step(&out, DT);
            fresh.step(&out, DT);
            let (a, b) = (sim.truth(), fresh.truth());
            assert_eq!(a.pose, b.pose, "step {k}");
            assert_eq!(a.leg_axial_force_n, b.leg_axial_force_n, "step {k}");
            assert_eq!(a.holder_force_n, b.holder_force_n, "step {k}");
            touched |= a.legs.iter().any(|l| l.in_contact);
        }
        assert!(touched, "the legs reached the new wall");
    }

    #[test]
    fn a_refused_placement_changes_nothing() {
        let mut sim = used_robot();
        let (model_before, state_before) = (sim.model().clone(), sim.state().clone());
        let circle = Scenario::builtin("circle").unwrap();
        let model = sim
            .model()
            .in_section(circle.tunnel.clone(), [0.0, -9.81], 0.6)
            .unwrap();
        let mut outside = circle.placement;
        outside.y_m += 5.0;
        let e = sim.place(model.clone(), outside).unwrap_err();
        assert!(e.to_string().contains("pose"), "{e}");
        let mut bad_yaw = circle.placement;
        bad_yaw.yaw_rad = f64::NAN;
        let e = sim.place(model, bad_yaw).unwrap_err();
        assert!(e.to_string().contains("pose.yaw_rad"), "{e}");
        assert_eq!(sim.model(), &model_before);
        assert_eq!(sim.state().frame, state_before.frame);
        assert_eq!(sim.truth(), state_before.truth());
        let e = sim
            .model()
            .in_section(circle.tunnel.clone(), [0.0, -200.0], 0.6)
            .unwrap_err();
        assert!(e.to_string().contains("gravity_mps2[1]"), "{e}");
        let e = sim
            .model()
            .in_section(circle.tunnel.clone(), [0.0, -9.81], 4.0)
            .unwrap_err();
        assert!(e.to_string().contains("friction_mu"), "{e}");
    }
}
