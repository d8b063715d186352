//! [`SimBackend`]: the internal simulator behind the [`Backend`] trait, stepping in lockstep.
//!
//! `read` advances the simulator by one step of `dt_s` under the last written setpoints, so a
//! read-step-write loop runs as fast as the CPU allows with no clock.
//!
//! # When the deployment robot lets go
//!
//! The simulator's holder is the deployment robot's grip. By default ([`HolderRelease::Braced`])
//! the adapter lets go once every leg reads at least `force_n` (default 70 N, half the paper's
//! hard threshold): by then all three legs press on rock, so with gravity in the plane the body
//! settles onto legs that are already pushing, and the controller's hard bracing absorbs the
//! redistribution. A scenario that schedules its own release (`holder.release_at_s`) or a
//! yielding grip (the paper's 2 N holder, which leaves the body free from the first contact)
//! is left to the scenario with [`HolderRelease::Scenario`], chosen automatically when the
//! scenario sets `release_at_s`.
//!
//! The deployment robot grips the body again as soon as the controller retracts all three legs
//! (release): with gravity in the plane a body whose legs let go would otherwise fall.

use stinger_proto::{SensorFrame, Setpoints};
use stinger_sim::{FaultKind, Scenario, Simulator};

use crate::backend::{Backend, BackendError, LinkHealth, SensorTraits};

/// When the adapter releases the simulator's holder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HolderRelease {
    /// Once every leg's force reading is at least `force_n`.
    Braced {
        /// Force each leg must read.
        force_n: f64,
    },
    /// Never by the adapter: the scenario (or the test) decides.
    Scenario,
}

impl Default for HolderRelease {
    fn default() -> Self {
        HolderRelease::Braced { force_n: 70.0 }
    }
}

/// The simulator as a backend.
#[derive(Debug, Clone)]
pub struct SimBackend {
    sim: Simulator,
    dt_s: f64,
    setpoints: Setpoints,
    health: LinkHealth,
    holder: HolderRelease,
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
        let holder = if scenario.holder.release_at_s.is_some() {
            HolderRelease::Scenario
        } else {
            HolderRelease::default()
        };
        Ok(Self {
            sim,
            dt_s,
            setpoints: Setpoints::STOP,
            health: LinkHealth::Disconnected,
            holder,
        })
    }

    /// Choose when the holder lets go.
    pub fn with_holder_release(mut self, holder: HolderRelease) -> Self {
        self.holder = holder;
        self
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
    /// steps it at its own rate); the holder follows its release rule.
    pub fn advance(&mut self, setpoints: &Setpoints, dt_s: f64) -> SensorFrame {
        let releasing = setpoints.leg_velocity_mps.iter().all(|v| *v < 0.0);
        if releasing && !self.sim.holder_engaged() {
            self.sim.engage_holder();
        }
        let frame = self.sim.step(setpoints, dt_s);
        if let HolderRelease::Braced { force_n } = self.holder {
            if self.sim.holder_engaged() && frame.leg_force_n.iter().all(|f| *f >= force_n) {
                self.sim.release_holder();
            }
        }
        frame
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
}
