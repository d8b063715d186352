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
        let stopped = self.is_stopped();
        let change = self
            .zone
            .order(&label, zone, action, order, self.station_m, stopped)?;
        self.zone_event(ZoneEvent::of(&change, &order.by, now_unix_ms()));
        Ok(change.answer)
    }

    /// After the station changed: a Stinger placed in a stopped zone is stopped there.
    pub(super) fn zone_check(&mut self) {
        let label = self.zone_label();
        let stopped = self.is_stopped();
        if let Some((change, by)) = self.zone.moved(&label, self.station_m, stopped) {
            self.zone_event(ZoneEvent::of(&change, &by, now_unix_ms()));
        }
    }

    /// Stopped already: a person's estop or a fault, a stop that stays its own.
    fn is_stopped(&self) -> bool {
        matches!(self.controller.phase(), Phase::EStop | Phase::Fault)
    }

    fn zone_event(&mut self, event: ZoneEvent) {
        let stop = event.stopped_now;
        self.note(AgentEvent::Zone(event));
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
        self.zone.reset_refusal(self.station_m).map(|r| Rejection {
            code: RejectionCode::ZoneStopped,
            phase: self.controller.phase(),
            reason: r.reason,
        })
    }
}
