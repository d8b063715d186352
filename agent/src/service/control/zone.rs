//! Zone stops in the control loop (`stinger_proto::zone`): the Stinger keeps every stopped
//! zone's fence, stops as `estop` does (its brace kept: motors stopped, worm gears hold) when
//! one holds it, and refuses `reset` until each zone holding it is cleared.

use stinger_proto::mission::{Command, Phase, Rejection, RejectionCode};
use stinger_proto::wire::{AgentEvent, Rejected};
use stinger_proto::zone::{ZoneAction, ZoneAnswer, ZoneEvent, ZoneOrder};

use stinger_node::zone::now_unix_ms;

use super::ControlLoop;

impl ControlLoop {
    fn zone_label(&self) -> String {
        format!("stinger/{}", self.params.robot_id)
    }

    /// An order on `zone`: the fences changed, the event logged, the robot stopped if a
    /// fence holds it now.
    pub(super) fn zone_order(
        &mut self,
        zone: &str,
        action: ZoneAction,
        order: &ZoneOrder,
    ) -> Result<ZoneAnswer, Rejected> {
        let label = self.zone_label();
        let change = self
            .fences
            .apply(&label, zone, action, order, self.station_m)?;
        self.zone_event(ZoneEvent::of(&change, &order.by, now_unix_ms()));
        Ok(change.answer)
    }

    /// After the station changed: a Stinger placed in a stopped zone is stopped there.
    pub(super) fn zone_check(&mut self) {
        let label = self.zone_label();
        if let Some((change, by)) = self.fences.entered(&label, self.zone_held, self.station_m) {
            self.zone_event(ZoneEvent::of(&change, &by, now_unix_ms()));
        }
        self.zone_held = self.fences.holding(self.station_m).is_some();
    }

    fn zone_event(&mut self, event: ZoneEvent) {
        let stop = event.stopped_now;
        self.zone_held = event.stopped;
        self.note(AgentEvent::Zone(event));
        // A stop already there (a person's estop, a fault) stays its own: only a stop the
        // zone made is the zone's, for whoever resets it after the clear.
        if stop && !matches!(self.controller.phase(), Phase::EStop | Phase::Fault) {
            self.zone_stopped = self.fences.holding(self.station_m).cloned();
        }
        if stop {
            // Estop is never refused; its events go out with it.
            let _ = self.apply(Command::Estop);
        }
    }

    /// The refusal of `command` while a zone stop holds the robot (`reset` only: every other
    /// motion waits on the estop's reset anyway).
    pub(super) fn zone_refusal(&self, command: &Command) -> Option<Rejection> {
        if !matches!(command, Command::Reset) {
            return None;
        }
        self.fences
            .refusal("reset", self.station_m)
            .map(|r| Rejection {
                code: RejectionCode::ZoneStopped,
                phase: self.controller.phase(),
                reason: r.reason,
            })
    }
}
