//! What the fleet tells the controller, and what the controller tells it: a holder required
//! before `release` (the holder reports over the fleet interface), a support robot's
//! resupply, and the needs it serves.

use stinger_proto::fleet::{Need, ResupplyArgs};
use stinger_proto::mission::{FaultReason, Phase, Rejection, RejectionCode, Verb};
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

    /// A second holder reported while the bound one carries the body (the agent refused that
    /// report): during bracing or the hand-over nobody's word can verify the brace any more, so
    /// the brace faults with the bound holder asked to grip fully again (it must not let go).
    /// Elsewhere the refusal is all there is to it.
    pub fn holder_changed(&mut self) {
        let carrying = self.holder.reported.is_some_and(|f| f > 0.0);
        let bracing = matches!(
            self.phase,
            Phase::InitialBracing | Phase::HardBracing | Phase::HandingOver
        );
        if !(carrying && bracing) {
            return;
        }
        let asked = self.holder.requested.map_or(1.0, |(f, _)| f);
        let phase = self.phase;
        self.handover = None;
        super::handover::request(self, 1.0);
        // Not a verified brace: after a reset the robot rests `Open` and may only be released.
        for leg in self.legs.iter_mut() {
            leg.hard_braced = false;
        }
        self.go_fault(FaultReason::HolderChanged { asked, phase });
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
