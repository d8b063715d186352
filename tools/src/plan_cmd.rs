//! `stingerctl plan`: the bracing planner on a scenario's section: the plan (pose, side angles,
//! contacts, margins, thrust capacity, workspace, alternatives) or the reason there is none, as
//! text or JSON, and an SVG of the section, the robot, the contacts with their friction cones
//! and the workspace outline.

use anyhow::{Context, Result};
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use stinger_control::placement::request_for;
use stinger_plan::{plan, Plan, PlanOutcome, PlanRequest};
use stinger_proto::kinematics::forward;
use stinger_proto::{Leg, Vec2};
use stinger_sim::resolve_scenario;

use crate::svg::{ensure_parent, leg_colour, metre_chart};

/// Arguments of `stingerctl plan`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  stingerctl plan --scenario koutzi-x+008.5\n  stingerctl plan --scenario paper --json\n  stingerctl plan --scenario my-tunnel.toml --svg plan.svg"
)]
pub struct Args {
    /// A built-in scenario name (paper, rectangle, koutzi-...) or a scenario TOML file.
    #[arg(long, default_value = "paper", value_name = "NAME_OR_FILE")]
    pub scenario: String,
    /// Hole depth, millimetres.
    #[arg(long, default_value_t = 100.0)]
    pub depth_mm: f64,
    /// Drill thrust the brace must hold, newtons.
    #[arg(long, default_value_t = stinger_plan::request::DEFAULT_THRUST_N)]
    pub thrust_n: f64,
    /// Print one JSON object instead of the text.
    #[arg(long)]
    pub json: bool,
    /// Draw the section, the planned robot, contacts, friction cones and workspace to this SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
}

/// Runs the subcommand: exit 0 with a plan, 1 without.
pub fn run(args: Args) -> Result<ExitCode> {
    let scenario = resolve_scenario(&args.scenario)?;
    let mut req = request_for(&scenario)?;
    req.depth_m = args.depth_mm / 1000.0;
    req.thrust_n = args.thrust_n;
    let outcome = plan(&req)?;
    let text = if args.json {
        let mut v = serde_json::to_value(&outcome)?;
        if let Some(o) = v.as_object_mut() {
            o.insert("scenario".into(), scenario.name.clone().into());
        }
        serde_json::to_string_pretty(&v)? + "\n"
    } else {
        human(&scenario.name, &req, &outcome)
    };
    crate::workspace_cmd::print_stdout(&text);
    if let Some(path) = &args.svg {
        draw(path, &scenario.name, &req, &outcome)
            .with_context(|| format!("drawing {}", path.display()))?;
    }
    Ok(match outcome {
        PlanOutcome::Feasible(_) => ExitCode::SUCCESS,
        PlanOutcome::Infeasible(_) => ExitCode::from(1),
    })
}

fn plan_lines(p: &Plan, req: &PlanRequest, out: &mut String) {
    use std::fmt::Write;
    let _ = writeln!(
        out,
        "body       x {:.3} m  y {:.3} m  yaw {:.1} deg",
        p.pose.x_m,
        p.pose.y_m,
        p.pose.yaw_rad.to_degrees()
    );
    let _ = writeln!(
        out,
        "sides      left {:.1} deg  right {:.1} deg  (joint left {:.1} / {:.1} deg)",
        p.side_angles_rad[0].to_degrees(),
        p.side_angles_rad[1].to_degrees(),
        p.margins.joint_left_rad[0].to_degrees(),
        p.margins.joint_left_rad[1].to_degrees()
    );
    let _ = writeln!(
        out,
        "leg        length  stroke left  contact (x, y)     off normal  cone margin  preload  at capacity"
    );
    for leg in Leg::ALL {
        let i = leg.index();
        let c = &p.contacts[i];
        let _ = writeln!(
            out,
            "{:<9}  {:.3} m  {:.3} m      ({:+.3}, {:.3}){}  {:>5.1} deg   {:>5.1} deg   {:>5.0} N  {:>5.0} N",
            leg.name(),
            p.leg_lengths_m[i],
            p.margins.stroke_left_m[i],
            c.point_m[0],
            c.point_m[1],
            if c.vertex.is_some() { "v" } else { " " },
            c.off_normal_rad.to_degrees(),
            c.cone_margin_rad.to_degrees(),
            p.preload_n[i],
            p.capacity_forces_n[i]
        );
    }
    let _ = writeln!(
        out,
        "drill      rock {:.3} m from the bit, {:.3} m stroke left after a {:.3} m hole",
        p.drill.gap_m, p.margins.drill_reach_left_m, req.depth_m
    );
    let _ = writeln!(
        out,
        "thrust     capacity {:.0} N ({}), {:.0} N asked",
        p.thrust_capacity_n, p.thrust_limited_by, req.thrust_n
    );
    match p.workspace_area_m2 {
        Some(a) => {
            let _ = writeln!(out, "workspace  {a:.4} m^2");
        }
        None => {
            let _ = writeln!(out, "workspace  not analysed for this robot spec");
        }
    }
}

/// The text report.
pub fn human(name: &str, req: &PlanRequest, outcome: &PlanOutcome) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    match outcome {
        PlanOutcome::Feasible(f) => {
            let _ = writeln!(
                out,
                "plan for {name}: feasible (score {:.3}, {} candidates)",
                f.plan.score, f.candidates
            );
            plan_lines(&f.plan, req, &mut out);
            for (k, a) in f.alternatives.iter().enumerate() {
                let _ = writeln!(
                    out,
                    "alternative {}: x {:.3} y {:.3} yaw {:.1} deg, sides {:.1}/{:.1} deg, capacity {:.0} N, score {:.3}",
                    k + 1,
                    a.pose.x_m,
                    a.pose.y_m,
                    a.pose.yaw_rad.to_degrees(),
                    a.side_angles_rad[0].to_degrees(),
                    a.side_angles_rad[1].to_degrees(),
                    a.thrust_capacity_n,
                    a.score
                );
            }
        }
        PlanOutcome::Infeasible(i) => {
            let _ = writeln!(
                out,
                "plan for {name}: infeasible ({} candidates): {}",
                i.candidates, i.message
            );
        }
    }
    out
}

/// Draws the section, the planned robot, contacts with friction cones, the drill's line and the
/// workspace outline.
pub fn draw(path: &Path, name: &str, req: &PlanRequest, outcome: &PlanOutcome) -> Result<()> {
    let (x0, x1) = req.section.x_range();
    let (y0, y1) = req.section.y_range();
    let span = (x1 - x0).max(y1 - y0) + 0.4;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (bx0, bx1, by0, by1) = (
        cx - span / 2.0,
        cx + span / 2.0,
        cy - span / 2.0,
        cy + span / 2.0,
    );
    ensure_parent(path)?;
    let root = SVGBackend::new(path, (640, 680)).into_drawing_area();
    root.fill(&WHITE)?;
    let caption = match outcome {
        PlanOutcome::Feasible(f) => {
            format!("{name}: braced, capacity {:.0} N", f.plan.thrust_capacity_n)
        }
        PlanOutcome::Infeasible(i) => format!("{name}: {}", i.message),
    };
    let mut chart = metre_chart(&root, &caption, 14, bx0..bx1, by0..by1)?;
    let mut rock: Vec<(f64, f64)> = req.section.points().iter().map(|p| (p.x, p.y)).collect();
    if let Some(first) = rock.first().copied() {
        rock.push(first);
    }
    chart.draw_series(std::iter::once(PathElement::new(
        rock,
        RGBColor(90, 80, 70).stroke_width(2),
    )))?;
    let h = &req.hold;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(h.x_m[0], h.y_m[0]), (h.x_m[1], h.y_m[1])],
        RGBColor(200, 160, 40).stroke_width(1),
    )))?;
    let PlanOutcome::Feasible(f) = outcome else {
        root.present()?;
        return Ok(());
    };
    let p = &f.plan;
    if let Some(ws) = &p.workspace {
        for outline in &ws.outlines {
            let pts: Vec<(f64, f64)> = outline.iter().map(|q| (q[0], q[1])).collect();
            chart.draw_series(std::iter::once(Polygon::new(pts, BLACK.mix(0.35).filled())))?;
        }
    }
    let fw = forward(&req.spec, &p.pose, p.side_angles_rad, p.leg_lengths_m);
    let cone = req.mu.atan();
    for leg in Leg::ALL {
        let i = leg.index();
        let (hip, tip) = (fw.hips[i], fw.tips[i]);
        let colour = leg_colour(leg);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(hip.x, hip.y), (tip.x, tip.y)],
            colour.stroke_width(3),
        )))?;
        let n = Vec2::new(p.contacts[i].normal[0], p.contacts[i].normal[1]);
        for a in [cone, -cone] {
            let (s, c) = a.sin_cos();
            let edge = Vec2::new(c * n.x - s * n.y, s * n.x + c * n.y) * 0.25;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(tip.x, tip.y), (tip.x + edge.x, tip.y + edge.y)],
                colour.mix(0.6).stroke_width(1),
            )))?;
        }
        chart.draw_series(std::iter::once(Cross::new(
            (tip.x, tip.y),
            5,
            colour.stroke_width(2),
        )))?;
    }
    let b = p.pose.position();
    let r = p.drill.rock_point_m;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(b.x, b.y), (r[0], r[1])],
        RGBColor(120, 120, 120).stroke_width(1),
    )))?;
    chart.draw_series(std::iter::once(Circle::new((b.x, b.y), 4, BLACK.filled())))?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
