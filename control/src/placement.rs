//! Where the body is placed, resolved in one place: a scenario with `[placement] mode = "plan"`
//! gets its pose from the bracing planner (`stinger-plan`), within its reach region; a fixed
//! placement passes through. Pure: no I/O. An infeasible plan is an error carrying the
//! planner's reason, so no mission can start from it.

use stinger_plan::{plan, Infeasible, Plan, PlanOutcome, PlanRequest, Section};
use stinger_proto::mission::BraceArgs;
use stinger_proto::Vec2;
use stinger_sim::{PlacementMode, Scenario};

/// Why a scenario could not be placed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlacementError {
    /// The planner refused the request (bad section, out-of-range field).
    #[error("placement of scenario {scenario}: {source}")]
    Request {
        /// Scenario name.
        scenario: String,
        /// The planner's error.
        #[source]
        source: stinger_plan::PlanError,
    },
    /// No brace exists in the reach region: the planner's reason.
    #[error("placement of scenario {scenario}: no brace: {}", .infeasible.message)]
    Infeasible {
        /// Scenario name.
        scenario: String,
        /// The planner's answer, with its reason (boxed: it carries the refusal's detail, and
        /// every `Result` of this module would be as large).
        infeasible: Box<Infeasible>,
    },
    /// The plan's pose is not a valid placement (should not happen: the planner keeps to the
    /// reach region inside the section).
    #[error("placement of scenario {scenario}: the plan's pose is refused: {source}")]
    Pose {
        /// Scenario name.
        scenario: String,
        /// Why.
        #[source]
        source: stinger_sim::ScenarioError,
    },
}

/// A scenario ready to run: placed, with the plan that placed it (plan mode only).
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    /// The scenario, its placement set (in plan mode, to the plan's pose).
    pub scenario: Scenario,
    /// The plan, in plan mode.
    pub plan: Option<Plan>,
}

impl Placed {
    /// The brace command: the plan's side angles and thrust capacity, or the controller
    /// configuration's.
    pub fn brace_args(&self) -> BraceArgs {
        BraceArgs {
            side_angle_target_rad: self.plan.as_ref().map(|p| p.side_angles_rad),
            thrust_capacity_n: self.thrust_capacity_n(),
        }
    }

    /// The drill thrust the brace can take, from the plan (`None`: the controller estimates).
    pub fn thrust_capacity_n(&self) -> Option<f64> {
        self.plan.as_ref().map(|p| p.thrust_capacity_n)
    }
}

/// The planner's request for a scenario: its tunnel polygon, gravity, rock friction, robot and
/// mass, its rock's and grip's stiffness, its reach region (else the planner's default for the
/// section), the drill on the up axis, the planner's default hole.
pub fn request_for(scenario: &Scenario) -> Result<PlanRequest, PlacementError> {
    let request_error = |source| PlacementError::Request {
        scenario: scenario.name.clone(),
        source,
    };
    let section = Section::from_pairs(scenario.tunnel.points_m()).map_err(request_error)?;
    let mut req = PlanRequest::new(scenario.robot.clone(), section);
    let [gx, gy] = scenario.gravity_mps2;
    req.gravity_mps2 = Vec2::new(gx, gy);
    req.mass_kg = scenario.robot.body.mass_kg;
    req.mu = scenario.rock.friction_mu;
    // The compliant brace's check judges the rock and the grip this scenario simulates.
    req.compliance = stinger_proto::compliance::BraceCompliance {
        rock_normal_stiffness_n_per_m: scenario.rock.stiffness_n_per_m,
        rock_tangential_stiffness_n_per_m: scenario.rock.tangential_stiffness_n_per_m,
        holder_stiffness_n_per_m: scenario.holder.stiffness_n_per_m,
        holder_stiffness_nm_per_rad: scenario.holder.stiffness_nm_per_rad,
        ..Default::default()
    };
    if let Some(r) = &scenario.reach {
        // A given region replaces the default deployer arm's.
        req.set_region(stinger_plan::HoldRegion {
            x_m: r.x_m,
            y_m: r.y_m,
            yaw_rad: r.yaw_rad,
        });
    }
    Ok(req)
}

/// Places a scenario for a hole of `depth_m` (plan mode: the planner chooses the pose).
pub fn resolve_for_depth(scenario: &Scenario, depth_m: f64) -> Result<Placed, PlacementError> {
    if scenario.placement_mode == PlacementMode::Fixed {
        return Ok(Placed {
            scenario: scenario.clone(),
            plan: None,
        });
    }
    let mut req = request_for(scenario)?;
    req.depth_m = depth_m;
    let outcome = plan(&req).map_err(|source| PlacementError::Request {
        scenario: scenario.name.clone(),
        source,
    })?;
    match outcome {
        PlanOutcome::Infeasible(infeasible) => {
            tracing::info!(scenario = %scenario.name, reason = %infeasible.message, "no brace");
            Err(PlacementError::Infeasible {
                scenario: scenario.name.clone(),
                infeasible: Box::new(infeasible),
            })
        }
        PlanOutcome::Feasible(f) => {
            let placed =
                scenario
                    .placed_at(f.plan.pose)
                    .map_err(|source| PlacementError::Pose {
                        scenario: scenario.name.clone(),
                        source,
                    })?;
            Ok(Placed {
                scenario: placed,
                plan: Some(f.plan),
            })
        }
    }
}

/// Places a scenario for the planner's default hole.
pub fn resolve(scenario: &Scenario) -> Result<Placed, PlacementError> {
    resolve_for_depth(scenario, stinger_plan::request::DEFAULT_DEPTH_M)
}

/// Why a hole of a pattern cannot be drilled from a placed brace.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HoleError {
    /// The placement has no plan (a fixed placement): nothing to check the hole against.
    #[error("hole at {align_rad:.3} rad: the placement has no plan to check it against")]
    NoPlan {
        /// The hole's alignment.
        align_rad: f64,
    },
    /// The planner's request for the section could not be built.
    #[error("hole at {align_rad:.3} rad: {source}")]
    Request {
        /// The hole's alignment.
        align_rad: f64,
        /// Why.
        #[source]
        source: Box<PlacementError>,
    },
    /// The planner refuses the hole from this brace.
    #[error(transparent)]
    Refused(#[from] stinger_plan::HoleRefused),
}

/// The placed brace checked for one more hole, at `align_rad` from the up axis and `depth_m`
/// deep ([`stinger_plan::check_hole`]): the plan it returns carries the hole's own thrust
/// capacity (a hole off the up axis loads the brace sideways, so the up axis's capacity is not
/// this hole's).
pub fn plan_hole(placed: &Placed, depth_m: f64, align_rad: f64) -> Result<Plan, HoleError> {
    let plan = placed
        .plan
        .as_ref()
        .ok_or(HoleError::NoPlan { align_rad })?;
    let mut req = request_for(&placed.scenario).map_err(|e| HoleError::Request {
        align_rad,
        source: Box::new(e),
    })?;
    req.depth_m = depth_m;
    Ok(stinger_plan::check_hole(&req, plan, align_rad)?)
}
