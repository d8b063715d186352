//! What the fleet tells the controller, and what the controller tells it: a holder required
//! before `release` (the holder reports over the fleet interface), a support robot's
//! resupply, and the needs it serves.

use stinger_proto::fleet::{Need, ResupplyArgs};
use stinger_proto::mission::{Rejection, RejectionCode, Verb};
use stinger_proto::wire::AgentEvent;

use super::{commands, Controller};

impl Controller {
    /// Whether `release` needs a holder's full grip while a leg is out or loaded (refused
    /// `NotHeld` otherwise): set where the holder reports over the fleet interface.
    pub fn set_holder_required(&mut self, required: bool) {
        self.holder_required = required;
    }

    /// Whether `release` needs a holder's full grip.
    pub fn holder_required(&self) -> bool {
        self.holder_required
    }

    /// Consumables below their thresholds now.
    pub fn needs(&self) -> &[Need] {
        &self.needs
    }

    /// A support robot announces a refill or swap (`cmd/resupply`): refused `WrongPhase` while
    /// the robot moves (hands over, drills); accepted, it is an event (`resupplied`). The needs
    /// are met by the levels the next frames report, not by the announcement.
    pub fn resupply(&mut self, time_s: f64, args: &ResupplyArgs) -> Result<(), Rejection> {
        commands::check_phase(self, Verb::Resupply)?;
        if let Some(s) = args.supplies.iter().find(|s| !s.is_consumable()) {
            return Err(Rejection {
                code: RejectionCode::InvalidArgument,
                phase: self.phase,
                reason: format!(
                    "supplies: {} is not a consumable (a deployment robot's grip meets it); \
                     allowed: battery, fluid, bit",
                    s.name()
                ),
            });
        }
        self.time_s = self.time_s.max(time_s);
        self.note(AgentEvent::Resupplied {
            by: args.by.clone(),
            supplies: args.supplies.clone(),
        });
        Ok(())
    }
}
