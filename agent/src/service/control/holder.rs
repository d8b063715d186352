//! The control loop's holder: the robot's one holder ([`HolderBinding`]) between the fleet's
//! reports (`cmd/holder/{holder_id}`, already checked against the key and the holder's live
//! session by the queryable) and the controller. A report from a second id is refused naming
//! the bound holder (and faults a brace the bound holder carries); a grip report older than
//! [`stinger_proto::fleet::HOLDER_STALE_AFTER_S`] of wall time counts as no grip; the holder
//! is unbound when it lets go outside a hand-over or leaves the network.

use stinger_control::holder_bind::{Lapse, Taken};
use stinger_proto::fleet::HolderArgs;
use stinger_proto::mission::Phase;
use stinger_proto::wire::{AgentEvent, HolderStatus, RejectCode, Rejected, WORLD_HOLDER_ID};
use stinger_proto::HolderReport;

use super::ControlLoop;

impl ControlLoop {
    /// Wall-clock seconds since the loop began: the holder reports' clock.
    fn wall_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// The holder as status reports it: the bound holder (`--holder remote`), else the
    /// backend's own holder (the simulated world's grip) as the controller last heard it.
    pub(super) fn holder_status(&self) -> Option<HolderStatus> {
        if self.params.holder_remote {
            let now = self.wall_s();
            return self.holders.bound().map(|b| HolderStatus {
                holder_id: b.holder_id.clone(),
                load_fraction: b.report.load_fraction,
                moved_m: b.report.moved_m,
                received_s: self.holder_heard_s,
                age_s: (now - b.received_s).max(0.0),
                stale: b.stale,
            });
        }
        let link = self.controller.holder();
        link.reported.map(|load_fraction| HolderStatus {
            holder_id: WORLD_HOLDER_ID.to_string(),
            load_fraction,
            moved_m: link.moved_m,
            received_s: self.stepper.time_s(),
            age_s: 0.0,
            stale: false,
        })
    }

    /// A holder's report: the controller's holder report from now on if it comes from the
    /// bound holder, or binds a first holder that grips (an event when the holder or its load
    /// fraction changes). Refused where the backend's own holder reports (`--holder world`),
    /// and, naming the holder, while another is bound.
    pub(super) fn holder_report(&mut self, args: HolderArgs) -> Result<(), Rejected> {
        if !self.params.holder_remote {
            return Err(Rejected {
                code: RejectCode::Unavailable,
                reason: "this agent's holder is its backend's own (--holder world: the simulated \
                         world's grip follows the controller); start it with --holder remote to \
                         take cmd/holder"
                    .into(),
            });
        }
        let report = HolderReport {
            load_fraction: args.load_fraction,
            moved_m: args.moved_m,
        };
        let changed = match self.holders.report(&args.holder_id, report, self.wall_s()) {
            Err(refused) => return Err(self.second_holder(&args, refused.bound_id)),
            Ok(Taken::NotHolding) => return Ok(()),
            Ok(Taken::Bound) => true,
            Ok(Taken::Updated { changed }) => changed,
        };
        self.backend.take_holder_report(report);
        // At once, so a `release` right after this report sees it.
        self.controller.holder_reported(report);
        self.holder_heard_s = self.stepper.time_s();
        if args.station_m.is_some() {
            self.station_m = args.station_m;
        }
        if changed {
            self.note(AgentEvent::HolderReported {
                holder_id: args.holder_id,
                load_fraction: args.load_fraction,
                moved_m: args.moved_m,
            });
        }
        Ok(())
    }

    /// A report from another id than the bound holder's: an event naming both, the brace
    /// faulted if the bound holder carries it through bracing or the hand-over, and the
    /// refusal.
    fn second_holder(&mut self, args: &HolderArgs, bound_id: String) -> Rejected {
        tracing::warn!(
            "holder report from {} refused: {bound_id} holds this robot",
            args.holder_id
        );
        // One event per intruder and holder: a peer that repeats its report (or floods) must
        // not flood the events, which are never dropped.
        let pair = (args.holder_id.clone(), bound_id.clone());
        if self.holder_refused.as_ref() != Some(&pair) {
            self.holder_refused = Some(pair);
            self.note(AgentEvent::HolderRefused {
                holder_id: args.holder_id.clone(),
                bound_id: bound_id.clone(),
                load_fraction: args.load_fraction,
            });
        }
        self.controller.holder_changed();
        self.step_events.extend(self.controller.drain_logged());
        self.forward_events();
        Rejected {
            code: RejectCode::HeldByOther,
            reason: format!(
                "{} is held by {bound_id}: a Stinger has one holder, and only {bound_id} may \
                 report its grip until it lets go (load 0 outside a hand-over) or leaves the \
                 network",
                self.params.robot_id
            ),
        }
    }

    /// Once a tick: a bound grip report that went stale counts as no grip from now on; a
    /// holder that let go outside a hand-over is unbound.
    pub(super) fn holder_tick(&mut self) {
        let handing_over = self.controller.phase() == Phase::HandingOver;
        match self.holders.tick(self.wall_s(), handing_over) {
            None => {}
            Some(Lapse::Stale { holder_id, age_s }) => {
                tracing::warn!("holder {holder_id} silent for {age_s:.1} s: no grip");
                self.forget_holder_report();
                self.note(AgentEvent::HolderStale { holder_id, age_s });
            }
            Some(Lapse::LetGo { holder_id }) => {
                tracing::info!("holder {holder_id} let go: unbound");
                self.forget_holder_report();
            }
        }
    }

    /// The holder's last report no longer counts (the controller faults a brace it carried).
    fn forget_holder_report(&mut self) {
        if self.backend.forget_holder() {
            self.controller.holder_lost();
        }
        self.step_events.extend(self.controller.drain_logged());
        self.forward_events();
    }

    /// The holder left the network (its token stayed away): unbound, its report forgotten.
    pub(super) fn holder_gone(&mut self, holder_id: String) {
        if !self.holders.gone(&holder_id) {
            return;
        }
        self.forget_holder_report();
        tracing::warn!("holder {holder_id} is gone: its last report no longer counts");
        self.note(AgentEvent::HolderLost { holder_id });
    }
}
