//! The requests the control loop serves between ticks: commands, the holder's reports, the
//! support robot's announcements and the simulated world's acts, each answered at once.

use std::sync::mpsc as std_mpsc;
use std::time::Instant;

use stinger_proto::fleet::ResupplyArgs;
use stinger_proto::mission::{Command, Phase, Rejection};
use stinger_proto::wire::{RejectCode, Rejected};

use super::pace::TickClock;
use super::{ControlLoop, Request, WorldAct, WorldAnswer};

impl ControlLoop {
    /// Applies requests as they come until the clock's next wake; `Some(reason)` when asked
    /// to stop. Before each request the ticks already due run, so at rest a command lands at
    /// the mission time it would at full rate; a stop (estop, zone stop) does not wait for
    /// them (in a debug build a rest period's owed steps took tens of milliseconds).
    pub(super) fn serve_requests(
        &mut self,
        clock: &mut TickClock,
        steps_per_tick: f64,
    ) -> Option<String> {
        loop {
            let resting = self.at_rest();
            let wait = clock
                .wake_at(resting)
                .saturating_duration_since(Instant::now());
            let request = if wait.is_zero() {
                match self.requests.try_recv() {
                    Ok(r) => r,
                    Err(std_mpsc::TryRecvError::Empty) => return None,
                    Err(std_mpsc::TryRecvError::Disconnected) => {
                        return Some("service gone".into())
                    }
                }
            } else {
                match self.requests.recv_timeout(wait) {
                    Ok(r) => r,
                    Err(std_mpsc::RecvTimeoutError::Timeout) => return None,
                    Err(std_mpsc::RecvTimeoutError::Disconnected) => {
                        return Some("service gone".into())
                    }
                }
            };
            // A stop first: the owed ticks run at the next wake, with the motors stopped.
            if resting && !request.is_stop() {
                let due = clock.take_due(Instant::now(), resting);
                self.run_ticks(due, steps_per_tick, resting);
            }
            if let Some(reason) = self.serve(request) {
                return Some(reason);
            }
        }
    }

    /// Applies one request; `Some(reason)` when it asks the loop to stop.
    pub(super) fn serve(&mut self, request: Request) -> Option<String> {
        match request {
            Request::Command { command, reply } => {
                let reset = matches!(command, Command::Reset);
                let result = match self.zone_refusal(&command) {
                    Some(refused) => Err(refused),
                    None => self.apply(command),
                };
                if reset && result.is_ok() {
                    self.zone.reset_done();
                }
                // The status answers for the new goal before the command's reply goes out.
                self.publish_status();
                let _ = reply.send(result);
            }
            Request::Holder { args, reply } => {
                let result = self.holder_report(args);
                self.zone_check();
                self.publish_status();
                let _ = reply.send(result);
            }
            Request::HolderGone { holder_id } => {
                self.holder_gone(holder_id);
                self.publish_status();
            }
            Request::Resupply { args, reply } => {
                let result = self.resupply(&args);
                self.publish_status();
                let _ = reply.send(result);
            }
            Request::World { act, reply } => {
                let result = self.world(act);
                self.zone_check();
                self.publish_status();
                let _ = reply.send(result);
            }
            Request::Zone {
                zone,
                action,
                order,
                reply,
            } => {
                let result = self.zone_order(&zone, action, &order);
                self.publish_status();
                let _ = reply.send(result);
            }
            Request::Fences { reply } => {
                let _ = reply.send(self.zone.fences().to_vec());
            }
            Request::Shutdown { reason } => return Some(reason),
        }
        None
    }

    fn resupply(&mut self, args: &ResupplyArgs) -> Result<(), Rejection> {
        let result = self.controller.resupply(self.stepper.time_s(), args);
        self.step_events.extend(self.controller.drain_logged());
        self.forward_events();
        result
    }

    /// An act on the simulated world, between steps (the world is this thread's).
    fn world(&mut self, act: WorldAct) -> Result<WorldAnswer, Rejected> {
        let phase = self.controller.phase();
        let Some(world) = self.backend.sim_world() else {
            return Err(Rejected {
                code: RejectCode::Unavailable,
                reason: "this agent's backend has no simulated world".into(),
            });
        };
        match act {
            WorldAct::Place(place) => {
                if phase != Phase::Stowed {
                    return Err(Rejected {
                        code: RejectCode::WrongPhase,
                        reason: format!(
                            "`place` is not valid in phase {phase}; valid in: stowed (the robot \
                             is moved only with its legs in)"
                        ),
                    });
                }
                let placed = world.place(&place).map(WorldAnswer::World);
                if placed.is_ok() {
                    self.station_m = Some(place.station_m);
                }
                placed
            }
            WorldAct::Grip(grip) => world.grip(grip).map(WorldAnswer::Grip),
            WorldAct::Refill(refill) => world.refill(&refill.supplies).map(WorldAnswer::World),
        }
    }
}
