//! [`Deployer`]: a stand-in for the deployment robot that carries the Stinger and holds its body
//! until the legs have it. The simulator's holder is an input of the simulated world
//! ([`Holder`]: grip, ease, release); the driver (the runner, the agent's stand-alone simulator,
//! the firmware emulator) plays this stand-in next to the controller. It is deliberately simple
//! and separate, so a load-transfer hand-over (issue 10) or the fleet's deployment robot (issue
//! 11) can take its place.

use stinger_proto::mission::Phase;
use stinger_proto::SensorFrame;

/// The deployment robot's grip on the body, as the simulated world offers it.
pub trait Holder {
    /// Grip the body where it is now, carrying its full load.
    fn grip(&mut self);
    /// Carry at most `load_fraction` (0 to 1) of the grip's full load; bad input changes nothing.
    fn ease(&mut self, load_fraction: f64) -> Result<(), String>;
    /// Let go of the body.
    fn release(&mut self);
    /// Gripping now.
    fn gripping(&self) -> bool;
}

/// When the stand-in lets go and grips again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DeployerRule {
    /// Follows the controller: lets go once it reports `phase`, grips again when `releasing`
    /// starts (the legs are about to let go of the rock).
    OnPhase {
        /// The phase whose start lets the holder go.
        release_in: Phase,
    },
    /// Without a controller to listen to (the firmware emulator): lets go once every leg
    /// presses with `release_force_n`, grips again when every leg retracts.
    OnForces {
        /// Force each leg must read.
        release_force_n: f64,
    },
}

/// The deployment robot stand-in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deployer {
    rule: DeployerRule,
}

impl Default for Deployer {
    /// Lets go when hard bracing starts: every leg already touches rock, so the body settles
    /// onto legs that push on and the controller's hard bracing takes the redistributed load.
    fn default() -> Self {
        Self::new(DeployerRule::OnPhase {
            release_in: Phase::HardBracing,
        })
    }
}

impl Deployer {
    /// A stand-in following `rule`.
    pub fn new(rule: DeployerRule) -> Self {
        Self { rule }
    }

    /// Act on the world after a step: `phase` is the controller's (when the driver has one),
    /// `frame` the newest reading, `leg_velocity_mps` the legs' commanded speeds.
    pub fn act(
        &mut self,
        holder: &mut dyn Holder,
        phase: Option<Phase>,
        frame: &SensorFrame,
        leg_velocity_mps: [f64; 3],
    ) {
        match (self.rule, phase) {
            (DeployerRule::OnPhase { release_in }, Some(phase)) => {
                if phase == release_in && holder.gripping() {
                    tracing::debug!("deployer: lets go in {phase}");
                    holder.release();
                } else if phase == Phase::Releasing && !holder.gripping() {
                    tracing::debug!("deployer: grips the body again");
                    holder.grip();
                }
            }
            (DeployerRule::OnForces { release_force_n }, _) => {
                let pressed = frame.leg_force_n.iter().all(|f| *f >= release_force_n);
                let retracting = leg_velocity_mps.iter().all(|v| *v < 0.0);
                if retracting && !holder.gripping() {
                    holder.grip();
                } else if pressed && holder.gripping() {
                    holder.release();
                }
            }
            (DeployerRule::OnPhase { .. }, None) => {}
        }
    }
}
