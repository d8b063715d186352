//! [`SimBackend`]: the internal simulator behind the [`Backend`] trait, stepping in lockstep.
//!
//! `read` advances the simulator by one step of `dt_s` under the last written setpoints, so a
//! read-step-write loop runs as fast as the CPU allows with no clock.
//!
//! # The deployment robot's grip
//!
//! The simulated world's holder is an explicit input: the controller asks for a share of the
//! full grip (its hand-over eases it in steps, its release grips again) and the driver passes
//! the request through [`Backend::holder`]; nothing here guesses a release from leg forces or
//! velocities. A scenario may still schedule its own release (`holder.release_at_s`).

use stinger_proto::{HolderReport, SensorFrame, Setpoints};
use stinger_sim::{FaultKind, Scenario, Simulator};

use crate::backend::{Backend, BackendError, LinkHealth, SensorTraits};

/// The simulator as a backend.
#[derive(Debug, Clone)]
pub struct SimBackend {
    /// The world: its model (a `place` swaps it) and its state.
    sim: Simulator,
    dt_s: f64,
    setpoints: Setpoints,
    health: LinkHealth,
}

impl SimBackend {
    /// A backend over a new simulator of `scenario`, stepping `dt_s` per read.
    pub fn new(scenario: &Scenario, dt_s: f64) -> Result<Self, BackendError> {
        if !(dt_s > 0.0 && dt_s <= stinger_sim::sim::MAX_DT_S) {
            return Err(BackendError::Setup(format!(
                "dt_s = {dt_s} is out of range: allowed > 0 and <= {} s",
                stinger_sim::sim::MAX_DT_S
            )));
        }
        if scenario.placement_mode == stinger_sim::PlacementMode::Plan {
            return Err(BackendError::Setup(format!(
                "scenario {}: placement mode \"plan\" is not resolved yet: place it with stinger_control::placement::resolve",
                scenario.name
            )));
        }
        let sim = Simulator::new(scenario).map_err(|e| BackendError::Setup(e.to_string()))?;
        Ok(Self {
            sim,
            dt_s,
            setpoints: Setpoints::STOP,
            health: LinkHealth::Disconnected,
        })
    }

    /// The simulator, for ground truth.
    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// The simulator, to act on the world (the fleet's simulated robots, tests).
    pub fn simulator_mut(&mut self) -> &mut Simulator {
        &mut self.sim
    }

    /// Inject a simulator fault now.
    pub fn inject(&mut self, fault: FaultKind) {
        self.sim.inject(fault);
    }

    /// Make the link fail (reads and writes return `LinkLost`) or come back, for tests.
    pub fn set_link_up(&mut self, up: bool) {
        self.health = if up { LinkHealth::Up } else { LinkHealth::Lost };
    }

    /// The step each read advances.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Advance the simulated world by `dt_s` under `setpoints` (the firmware emulator's plant
    /// steps it at its own rate).
    pub fn advance(&mut self, setpoints: &Setpoints, dt_s: f64) -> SensorFrame {
        self.sim.step(setpoints, dt_s)
    }

    fn check_up(&self) -> Result<(), BackendError> {
        match self.health {
            LinkHealth::Up => Ok(()),
            LinkHealth::Disconnected => Err(BackendError::NotConnected),
            LinkHealth::Lost => Err(BackendError::LinkLost("simulated link cut".into())),
        }
    }
}

impl Backend for SimBackend {
    fn configure(&mut self) -> Result<SensorTraits, BackendError> {
        if self.health == LinkHealth::Disconnected {
            self.health = LinkHealth::Up;
        }
        // The simulated load cells are continuous and carry noise; the world knows its full
        // battery and tank.
        Ok(SensorTraits {
            full_consumables: Some(self.sim.full_consumables()),
            ..SensorTraits::default()
        })
    }

    fn read(&mut self) -> Result<Option<SensorFrame>, BackendError> {
        self.check_up()?;
        let setpoints = self.setpoints;
        Ok(Some(self.advance(&setpoints, self.dt_s)))
    }

    fn read_into(&mut self, slot: &mut SensorFrame) -> Result<bool, BackendError> {
        self.check_up()?;
        // As `read`: refused setpoints (`write` takes any) leave the state and its last frame.
        let _ = self.sim.advance(&self.setpoints, self.dt_s);
        *slot = *self.sim.frame();
        Ok(true)
    }

    fn write(&mut self, setpoints: &Setpoints) -> Result<(), BackendError> {
        self.check_up()?;
        self.setpoints = *setpoints;
        Ok(())
    }

    fn link_health(&self) -> LinkHealth {
        self.health
    }

    fn holder(&mut self, request: Option<f64>) -> Option<HolderReport> {
        if let Some(fraction) = request {
            if (fraction - self.sim.holder_load_fraction()).abs() > 1e-9 {
                // The controller only asks for fractions in 0..=1.
                let _ = self.sim.ease(fraction.clamp(0.0, 1.0));
            }
        }
        Some(HolderReport {
            load_fraction: self.sim.holder_load_fraction(),
            moved_m: self.sim.holder_moved_m(),
        })
    }

    fn sim_world(&mut self) -> Option<&mut dyn crate::sim_world::SimWorld> {
        Some(&mut self.sim)
    }
}
