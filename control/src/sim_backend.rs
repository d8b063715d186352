//! [`SimBackend`]: the internal simulator behind the [`Backend`] trait, stepping in lockstep.
//!
//! `read` advances the simulator by one step of `dt_s` under the last written setpoints, so a
//! read-step-write loop runs as fast as the CPU allows with no clock.
//!
//! # The deployment robot's grip
//!
//! The simulator's holder is the deployment robot's grip: an input of the simulated world
//! ([`Holder`]: grip, ease, release), never guessed here. The driver plays the deployment robot
//! with a [`crate::deployer::Deployer`]; a scenario that schedules its own release
//! (`holder.release_at_s`) keeps the holder to itself ([`Backend::holder`] is then `None`).

use stinger_proto::{SensorFrame, Setpoints};
use stinger_sim::{FaultKind, Scenario, Simulator};

use crate::backend::{Backend, BackendError, LinkHealth, SensorTraits};
use crate::deployer::Holder;

/// The simulator as a backend.
#[derive(Debug, Clone)]
pub struct SimBackend {
    sim: Simulator,
    dt_s: f64,
    setpoints: Setpoints,
    health: LinkHealth,
    /// The scenario schedules the holder's release itself.
    scenario_holds: bool,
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
        let sim = Simulator::new(scenario).map_err(|e| BackendError::Setup(e.to_string()))?;
        Ok(Self {
            scenario_holds: scenario.holder.release_at_s.is_some(),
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

    /// The scenario schedules the holder's release itself (no deployer acts).
    pub fn scenario_holds(&self) -> bool {
        self.scenario_holds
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
        // The simulated load cells are continuous and carry noise.
        Ok(SensorTraits::default())
    }

    fn read(&mut self) -> Result<Option<SensorFrame>, BackendError> {
        self.check_up()?;
        let setpoints = self.setpoints;
        Ok(Some(self.advance(&setpoints, self.dt_s)))
    }

    fn write(&mut self, setpoints: &Setpoints) -> Result<(), BackendError> {
        self.check_up()?;
        self.setpoints = *setpoints;
        Ok(())
    }

    fn link_health(&self) -> LinkHealth {
        self.health
    }

    fn holder(&mut self) -> Option<&mut dyn Holder> {
        if self.scenario_holds {
            None
        } else {
            Some(self)
        }
    }
}

impl Holder for SimBackend {
    fn grip(&mut self) {
        self.sim.grip();
    }
    fn ease(&mut self, load_fraction: f64) -> Result<(), String> {
        self.sim.ease(load_fraction).map_err(|e| e.to_string())
    }
    fn release(&mut self) {
        self.sim.release();
    }
    fn gripping(&self) -> bool {
        self.sim.holder_engaged()
    }
}
