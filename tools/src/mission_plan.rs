//! The plan's part of `stingerctl sim-mission`: the `plan` object of `--json` and its text
//! line, and the report of a mission the planner refused (it never started).

use serde_json::{json, Value};
use stinger_control::placement::{Placed, PlacementError};
use stinger_plan::Plan;

/// Where the body is placed, overriding the scenario file's `[placement] mode`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// The pose written in the scenario.
    Fixed,
    /// The bracing planner chooses the pose and the side angles.
    Plan,
}

impl From<Place> for stinger_sim::PlacementMode {
    fn from(p: Place) -> Self {
        match p {
            Place::Fixed => stinger_sim::PlacementMode::Fixed,
            Place::Plan => stinger_sim::PlacementMode::Plan,
        }
    }
}

fn feasible(p: &Plan) -> Value {
    json!({
        "feasible": true,
        "reason": null,
        "pose": p.pose,
        "side_angles_rad": p.side_angles_rad,
        "margins": p.margins,
        "thrust_capacity_n": p.thrust_capacity_n,
        "thrust_limited_by": p.thrust_limited_by,
    })
}

/// The `plan` object of a placed mission (`null` for a fixed placement).
pub fn plan_json(placed: &Placed) -> Value {
    placed.plan.as_ref().map(feasible).unwrap_or(Value::Null)
}

/// The planner's refusal as the `plan` object.
pub fn refusal_json(reason: &str, detail: &Value) -> Value {
    json!({
        "feasible": false,
        "reason": reason,
        "why": detail,
        "pose": null,
        "side_angles_rad": null,
        "margins": null,
        "thrust_capacity_n": null,
    })
}

/// The report of a mission the planner refused: outcome `refused`, nothing moved.
pub fn refused_report(scenario: &str, depth_asked_m: f64, e: &PlacementError) -> Option<Value> {
    let PlacementError::Infeasible { infeasible, .. } = e else {
        return None;
    };
    let reason = infeasible.message.clone();
    let detail = serde_json::to_value(&infeasible.reason).unwrap_or(Value::Null);
    Some(json!({
        "scenario": scenario,
        "outcome": "refused",
        "reason": reason,
        "end_time_s": 0.0,
        "phases": [],
        "drill": {
            "depth_asked_m": depth_asked_m,
            "depth_reached_m": 0.0,
            "halt_reason": format!("no hole: the planner found no brace: {reason}"),
        },
        "plan": refusal_json(&reason, &detail),
    }))
}

/// One line on the plan for the text report.
pub fn plan_line(placed: &Placed) -> Option<String> {
    let p = placed.plan.as_ref()?;
    Some(format!(
        "plan: body x {:.3} m  y {:.3} m  yaw {:.1} deg; sides {:.1} / {:.1} deg; thrust capacity {:.0} N",
        p.pose.x_m,
        p.pose.y_m,
        p.pose.yaw_rad.to_degrees(),
        p.side_angles_rad[0].to_degrees(),
        p.side_angles_rad[1].to_degrees(),
        p.thrust_capacity_n
    ))
}
