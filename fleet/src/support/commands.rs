//! The support robot's commands: each checked against its state and arguments (a refusal
//! changes nothing), `serve` queued as a goal, `cancel` of one job or all.

use super::*;

impl Support {
    /// Takes a command; `Ok(Some(goal))` for `serve`, `Ok(None)` for the others, or a refusal
    /// after which nothing changed.
    pub fn command(&mut self, command: SupportCommand) -> Result<Option<GoalId>, Rejected> {
        let verb = command.verb().name();
        let result = match command {
            SupportCommand::Serve(a) => {
                if self.e_stopped {
                    return Err(wrong_state(
                        verb,
                        self.state,
                        "every state but e_stop",
                        "reset first",
                    ));
                }
                stinger_proto::keys::validate_id(&a.stinger)
                    .map_err(|e| refuse(RejectCode::OutOfRange, format!("stinger: {e}")))?;
                if a.supplies.is_empty() {
                    return Err(refuse(
                        RejectCode::OutOfRange,
                        "supplies is empty; allowed one or more of battery, fluid, bit",
                    ));
                }
                let mut supplies = Vec::new();
                for s in a.supplies {
                    if !supplies.contains(&s) {
                        supplies.push(s);
                    }
                }
                let id = self.enqueue(a.stinger, supplies, false);
                self.start_next();
                Ok(Some(id))
            }
            SupportCommand::Abort => {
                self.cancel_all("abort");
                Ok(None)
            }
            SupportCommand::Estop => {
                self.cancel_all("estop");
                self.e_stopped = true;
                Ok(None)
            }
            SupportCommand::Reset => {
                if !self.e_stopped {
                    return Err(wrong_state(verb, self.state, "e_stop", ""));
                }
                self.e_stopped = false;
                Ok(None)
            }
            SupportCommand::Cancel(a) => self.cancel_one(a.goal_id).map(|()| None),
        };
        self.update_state();
        result
    }

    fn cancel_all(&mut self, why: &str) {
        self.drive.halt();
        if let Some(a) = self.active.take() {
            self.end(a.running, RobotOutcome::Cancelled { reason: why.into() });
        }
        while let Some((_, running)) = self.queue.pop_front() {
            self.end(running, RobotOutcome::Cancelled { reason: why.into() });
        }
    }

    fn cancel_one(&mut self, goal_id: GoalId) -> Result<(), Rejected> {
        if self
            .active
            .as_ref()
            .is_some_and(|a| a.job.goal_id == goal_id)
        {
            self.drive.halt();
            if let Some(a) = self.active.take() {
                self.end(
                    a.running,
                    RobotOutcome::Cancelled {
                        reason: "cancel".into(),
                    },
                );
            }
            self.start_next();
            return Ok(());
        }
        match self.queue.iter().position(|(j, _)| j.goal_id == goal_id) {
            Some(i) => {
                if let Some((_, running)) = self.queue.remove(i) {
                    self.end(
                        running,
                        RobotOutcome::Cancelled {
                            reason: "cancel".into(),
                        },
                    );
                }
                Ok(())
            }
            None => Err(refuse(
                RejectCode::UnknownGoal,
                format!("{goal_id} is neither running nor queued"),
            )),
        }
    }
}
