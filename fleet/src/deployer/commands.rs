//! The deployment robot's commands: each checked against its state and arguments (a refusal
//! changes nothing), then started as a goal; and a placement planned at the site with the
//! bracing planner for the hole asked.

use stinger_plan::{PlanOutcome, Section};
use stinger_proto::fleet::SimPlace;
use stinger_proto::mission::GoalId;
use stinger_proto::wire::{RejectCode, Rejected};
use stinger_proto::RobotSpec;

use super::*;
use crate::robot::{
    check_range, refuse, wrong_state, HolePlan, PlacedPlan, RobotEvent, RobotOutcome,
};

impl Deployer {
    /// Takes a command: `Ok(Some(goal))` for a goal, `Ok(None)` for a verb that acts at once,
    /// or a refusal after which nothing changed. `view` is the fresh status of the Stinger the
    /// command concerns (`grip`: the one named; `lift`: the one held), `spec` the carried
    /// Stinger's robot description (`place`).
    pub fn command(
        &mut self,
        command: DeployerCommand,
        view: Option<&StingerView>,
        spec: Option<&RobotSpec>,
    ) -> Result<Option<GoalId>, Rejected> {
        let verb = command.verb().name();
        let result = match command {
            DeployerCommand::Estop => {
                if self.goal.is_some() {
                    self.finish(RobotOutcome::Cancelled {
                        reason: "estop".into(),
                    });
                }
                self.drive.halt();
                self.e_stopped = true;
                Ok(None)
            }
            DeployerCommand::Reset => {
                if !self.e_stopped {
                    return Err(wrong_state(verb, self.state, "e_stop", ""));
                }
                self.e_stopped = false;
                Ok(None)
            }
            DeployerCommand::Abort => {
                if self.goal.is_some() {
                    self.finish(RobotOutcome::Cancelled {
                        reason: "abort".into(),
                    });
                }
                Ok(None)
            }
            DeployerCommand::Cancel(args) => match &self.goal {
                Some(g) if g.running.goal_id == args.goal_id => {
                    self.finish(RobotOutcome::Cancelled {
                        reason: "cancel".into(),
                    });
                    Ok(None)
                }
                _ => Err(refuse(
                    RejectCode::UnknownGoal,
                    format!("{} is not running", args.goal_id),
                )),
            },
            other => self.start_goal(other, view, spec).map(Some),
        };
        self.update_state();
        result
    }

    pub(super) fn start_goal(
        &mut self,
        command: DeployerCommand,
        view: Option<&StingerView>,
        spec: Option<&RobotSpec>,
    ) -> Result<GoalId, Rejected> {
        let verb = command.verb().name();
        // Arguments first: a bad value is refused by name whatever the state.
        if let DeployerCommand::Place(a) = &command {
            a.check()?;
        }
        if self.e_stopped {
            return Err(wrong_state(verb, self.state, GOAL_STATES, "reset first"));
        }
        if let Some(g) = &self.goal {
            let why = format!(
                "{} ({}) is running; cancel or abort it first",
                g.running.goal_id, g.running.verb
            );
            return Err(wrong_state(verb, self.state, GOAL_STATES, &why));
        }
        let task = match command {
            DeployerCommand::Goto(a) => self.start_goto(verb, a)?,
            DeployerCommand::Grip(a) => self.start_grip(verb, a, view)?,
            DeployerCommand::Lift => self.start_lift(verb, view)?,
            DeployerCommand::Place(a) => self.start_place(verb, a, spec)?,
            DeployerCommand::Abort
            | DeployerCommand::Estop
            | DeployerCommand::Reset
            | DeployerCommand::Cancel(_) => {
                return Err(refuse(
                    RejectCode::UnknownVerb,
                    format!("{verb} starts no goal"),
                ))
            }
        };
        let verb = match &task {
            Task::Goto => "goto",
            Task::Grip { .. } => "grip",
            Task::Lift { .. } => "lift",
            Task::Place { .. } => "place",
        };
        let running = self.journal.accept(self.time_s, self.state, verb);
        let goal_id = running.goal_id;
        self.goal = Some(Goal { running, task });
        Ok(goal_id)
    }

    /// At the site: plan, then set the Stinger down, or fail with the planner's reason.
    pub(super) fn plan_placement(&mut self, set_down_s: f64) {
        let Some(Goal {
            task:
                Task::Place {
                    site,
                    hole,
                    spec,
                    holes_rad,
                    ..
                },
            ..
        }) = self.goal.as_ref()
        else {
            return;
        };
        let (site_id, spec, hole, holes_rad) =
            (site.clone(), spec.clone(), *hole, holes_rad.clone());
        let Some(mut site) = self.mine.site(&site_id).cloned() else {
            return self.fail(format!("site {site_id} is gone from the mine"));
        };
        // The hole the campaign will drill is the hole the planner judges.
        site.depth_m = hole.0.unwrap_or(site.depth_m);
        site.thrust_n = hole.1.unwrap_or(site.thrust_n);
        let section = self.mine.section_at(site.station_m).clone();
        let outcome = match self.mine.plan_site_with(&site, &spec, &self.config.arm) {
            Ok(o) => o,
            Err(e) => return self.fail(format!("site {site_id}: plan request refused: {e}")),
        };
        match outcome {
            PlanOutcome::Infeasible(i) => {
                self.log(RobotEvent::PlanRefused {
                    site: site_id.clone(),
                    station_m: site.station_m,
                    reason: i.reason.clone(),
                    message: i.message.clone(),
                });
                self.finish(RobotOutcome::Failed {
                    reason: format!("no brace at site {site_id}: {}", i.message),
                    plan_refused: Some(i.reason),
                });
            }
            PlanOutcome::Feasible(f) => {
                // Each hole of the pattern judged from this brace along its own line.
                let holes = match self.mine.plan_request(&site, &spec) {
                    Ok(req) => holes_rad
                        .iter()
                        .map(|&a| HolePlan::judged(a, stinger_plan::check_hole(&req, &f.plan, a)))
                        .collect(),
                    Err(e) => {
                        return self.fail(format!("site {site_id}: plan request refused: {e}"))
                    }
                };
                let placed = PlacedPlan {
                    site: site_id,
                    station_m: site.station_m,
                    section: section.name.clone(),
                    pose: f.plan.pose,
                    side_angles_rad: f.plan.side_angles_rad,
                    thrust_capacity_n: f.plan.thrust_capacity_n,
                    depth_m: site.depth_m,
                    thrust_n: site.thrust_n,
                    holes,
                    arm: Some(self.config.arm),
                    arm_reach_used_m: Section::from_pairs(&section.points_m)
                        .ok()
                        .map(|s| self.config.arm.reach_to_m(&s, f.plan.pose.position())),
                };
                let place = SimPlace {
                    section_m: section.points_m.clone(),
                    pose: f.plan.pose,
                    gravity_mps2: self.mine.gravity_mps2,
                    friction_mu: self.mine.friction_mu,
                    station_m: site.station_m,
                };
                let until_s = self.time_s + set_down_s;
                if let Some(Goal {
                    task:
                        Task::Place {
                            plan,
                            place: p,
                            step,
                            ..
                        },
                    ..
                }) = self.goal.as_mut()
                {
                    *plan = Some(Box::new(placed));
                    *p = Some(place);
                    *step = PlaceStep::SettingDown { until_s };
                }
            }
        }
    }

    /// `goto`: drive to a station in the mine, unless a Stinger is held in place (lift it
    /// first).
    fn start_goto(&mut self, verb: &str, a: GotoArgs) -> Result<Task, Rejected> {
        check_range("station_m", a.station_m, 0.0, self.mine.length_m)?;
        if let Some(h) = self.holding.as_ref().filter(|h| !h.lifted) {
            let why = format!("holding {} in place; lift it first", h.stinger);
            return Err(wrong_state(
                verb,
                self.state,
                "idle with the arm empty or a Stinger lifted",
                &why,
            ));
        }
        self.drive.go_to(a.station_m);
        Ok(Task::Goto)
    }

    /// `grip`: drive to the named Stinger (where its status says it stands) and grip it, with
    /// the arm empty, the Stinger's status fresh and no other robot holding it.
    fn start_grip(
        &mut self,
        verb: &str,
        a: GripArgs,
        view: Option<&StingerView>,
    ) -> Result<Task, Rejected> {
        stinger_proto::keys::validate_id(&a.stinger)
            .map_err(|e| refuse(RejectCode::OutOfRange, format!("stinger: {e}")))?;
        if let Some(h) = &self.holding {
            let why = format!("already holding {}", h.stinger);
            return Err(wrong_state(
                verb,
                self.state,
                "idle with the arm empty",
                &why,
            ));
        }
        let view = view.filter(|v| v.stinger == a.stinger).ok_or_else(|| {
            refuse(
                RejectCode::Unavailable,
                format!("no status from Stinger {}: is it up?", a.stinger),
            )
        })?;
        // A Stinger has one holder: never grip one another robot holds (the Stinger itself
        // refuses a second holder's report too).
        if let Some(other) = view.held_by.as_ref().filter(|h| **h != self.id) {
            return Err(refuse(
                RejectCode::HeldByOther,
                format!(
                    "grip refused: {} is held by {other}; a Stinger has one holder",
                    a.stinger
                ),
            ));
        }
        let station_m = view.station_m.unwrap_or(self.mine.depot_station_m);
        check_range("stinger station_m", station_m, 0.0, self.mine.length_m)?;
        self.drive.go_to(station_m);
        self.actions.push(Action::Follow {
            stinger: a.stinger.clone(),
        });
        Ok(Task::Grip {
            stinger: a.stinger,
            station_m,
            step: GripStep::Drive,
        })
    }

    /// `lift`: lift the Stinger held in place, once its fresh status says it is stowed and
    /// carries no load.
    fn start_lift(&mut self, verb: &str, view: Option<&StingerView>) -> Result<Task, Rejected> {
        let Some(h) = self.holding.as_ref().filter(|h| !h.lifted) else {
            let why = match &self.holding {
                Some(h) => format!("{} is already lifted", h.stinger),
                None => "the arm is empty; grip a Stinger first".into(),
            };
            return Err(wrong_state(verb, self.state, "holding", &why));
        };
        let view = view.filter(|v| v.stinger == h.stinger).ok_or_else(|| {
            refuse(
                RejectCode::Unavailable,
                format!("no status from {}: cannot tell it is stowed", h.stinger),
            )
        })?;
        if let Some(why) = view.loaded() {
            return Err(refuse(
                RejectCode::StingerLoaded,
                format!("lift refused: {why}"),
            ));
        }
        Ok(Task::Lift {
            until_s: self.time_s + self.config.lift_s,
        })
    }

    /// Checks a `place` (the hole, the site, a lifted Stinger on board) and drives to the site.
    fn start_place(
        &mut self,
        verb: &str,
        a: PlaceArgs,
        spec: Option<&RobotSpec>,
    ) -> Result<Task, Rejected> {
        a.check()?;
        let Some(site) = self.mine.site(&a.site) else {
            return Err(refuse(
                RejectCode::OutOfRange,
                format!(
                    "site {:?} is not in mine {}; allowed {}",
                    a.site,
                    self.mine.name,
                    self.mine.site_ids().join(", ")
                ),
            ));
        };
        let station_m = site.station_m;
        match &self.holding {
            Some(h) if h.lifted => {}
            Some(h) => {
                let why = format!("{} is held in place; lift it first", h.stinger);
                return Err(wrong_state(
                    verb,
                    self.state,
                    "idle carrying a lifted Stinger",
                    &why,
                ));
            }
            None => {
                return Err(wrong_state(
                    verb,
                    self.state,
                    "idle carrying a lifted Stinger",
                    "it carries no Stinger",
                ))
            }
        }
        self.drive.go_to(station_m);
        Ok(Task::Place {
            site: a.site,
            hole: (a.depth_m, a.thrust_n),
            holes_rad: a.holes_rad.clone(),
            spec: Box::new(spec.cloned().unwrap_or_default()),
            plan: None,
            place: None,
            step: PlaceStep::Drive,
        })
    }
}
