//! Figure drawing shared by the `stingerctl` figures: the workspace panels of the paper's
//! Figure 2 and the tunnel-size sweep, as SVG through plotters (SVG needs no font files).

use anyhow::{Context, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

use stinger_proto::sweep::SweepRow;
use stinger_proto::{Leg, RobotSpec, Workspace, WorkspaceKind};

/// A chart in metres of the section's plane.
pub type MetreChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The chart every figure of the section starts from: a caption, metre axes, no grid.
pub fn metre_chart<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, Shift>,
    caption: &str,
    caption_px: u32,
    x_m: Range<f64>,
    y_m: Range<f64>,
) -> Result<MetreChart<'a, 'b>> {
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", caption_px))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(x_m, y_m)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    Ok(chart)
}

/// Colour of each leg in the paper's figures: central blue, left red, right green.
pub fn leg_colour(leg: Leg) -> RGBColor {
    match leg {
        Leg::Central => RGBColor(31, 90, 220),
        Leg::Left => RGBColor(220, 40, 40),
        Leg::Right => RGBColor(30, 160, 60),
    }
}

/// Makes the folder a figure goes into, so `--svg out/fig.svg` works in a fresh checkout.
pub fn ensure_parent(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(())
}

/// A ring `[r_in, r_out]` around `c` as one polygon: the outer circle, a cut, the inner circle
/// backwards, so an ordinary polygon fill paints the annulus.
fn ring(c: [f64; 2], r_in: f64, r_out: f64) -> Vec<(f64, f64)> {
    let n = 180;
    let circle = |r: f64, k: usize| {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        (c[0] + r * a.cos(), c[1] + r * a.sin())
    };
    let mut pts: Vec<(f64, f64)> = (0..=n).map(|k| circle(r_out, k)).collect();
    pts.extend((0..=n).rev().map(|k| circle(r_in, k)));
    pts
}

/// Draws one workspace panel: each leg's ring in its colour, the overlap in black, anchors
/// marked, legs drawn from the body to their anchors, axes in metres.
pub fn draw_workspace(path: &Path, spec: &RobotSpec, ws: &Workspace, caption: &str) -> Result<()> {
    let (lmin, lmax) = spec.leg_length_range();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for a in &ws.anchors {
        x0 = x0.min(a[0] - lmax);
        x1 = x1.max(a[0] + lmax);
        y0 = y0.min(a[1] - lmax);
        y1 = y1.max(a[1] + lmax);
    }
    // Equal scale on both axes, so rings stay round.
    let span = (x1 - x0).max(y1 - y0);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (x0, x1, y0, y1) = (
        cx - span / 2.0,
        cx + span / 2.0,
        cy - span / 2.0,
        cy + span / 2.0,
    );

    ensure_parent(path)?;
    let root = SVGBackend::new(path, (640, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = metre_chart(&root, caption, 15, x0..x1, y0..y1)?;
    for leg in Leg::ALL {
        let a = ws.anchors[leg.index()];
        let colour = leg_colour(leg);
        chart.draw_series(std::iter::once(Polygon::new(
            ring(a, lmin, lmax),
            colour.mix(0.22).filled(),
        )))?;
        for r in [lmin, lmax] {
            chart.draw_series(std::iter::once(PathElement::new(
                ring(a, r, r)[..181].to_vec(),
                colour.stroke_width(1),
            )))?;
        }
    }
    // The legs first, so the workspace in black stays visible on top of them.
    if let Some([bx, by]) = ws.centroid {
        for leg in Leg::ALL {
            let a = ws.anchors[leg.index()];
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(bx, by), (a[0], a[1])],
                leg_colour(leg).stroke_width(3),
            )))?;
        }
    }
    let edge = if ws.kind == WorkspaceKind::Curve {
        5
    } else {
        2
    };
    match ws.kind {
        WorkspaceKind::Area | WorkspaceKind::Curve => {
            for outline in &ws.outlines {
                let pts: Vec<(f64, f64)> = outline.iter().map(|p| (p[0], p[1])).collect();
                chart.draw_series(std::iter::once(Polygon::new(pts.clone(), BLACK.filled())))?;
                let mut closed = pts;
                if let Some(first) = closed.first().copied() {
                    closed.push(first);
                }
                chart.draw_series(std::iter::once(PathElement::new(
                    closed,
                    BLACK.stroke_width(edge),
                )))?;
            }
        }
        WorkspaceKind::Point => {
            if let Some([x, y]) = ws.centroid {
                chart.draw_series(std::iter::once(Circle::new((x, y), 4, BLACK.filled())))?;
            }
        }
        WorkspaceKind::Empty => {}
    }
    for leg in Leg::ALL {
        let a = ws.anchors[leg.index()];
        chart.draw_series(std::iter::once(Cross::new(
            (a[0], a[1]),
            6,
            leg_colour(leg).stroke_width(2),
        )))?;
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Draws the tunnel-size sweep: workspace area against tunnel diameter, points coloured by kind.
pub fn draw_sweep(path: &Path, rows: &[SweepRow]) -> Result<()> {
    let dmin = rows.first().map_or(0.0, |r| r.diameter_m);
    let dmax = rows.last().map_or(1.0, |r| r.diameter_m);
    let amax = rows.iter().map(|r| r.area_m2).fold(0.0, f64::max).max(1e-3) * 1.1;
    ensure_parent(path)?;
    let root = SVGBackend::new(path, (720, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Workspace area against tunnel size (circular section, body at the centre, sides at 30 deg)",
            ("sans-serif", 14),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(dmin..dmax, 0.0..amax)?;
    chart
        .configure_mesh()
        .x_desc("tunnel diameter (m)")
        .y_desc("workspace area (m^2)")
        .draw()?;
    chart.draw_series(LineSeries::new(
        rows.iter().map(|r| (r.diameter_m, r.area_m2)),
        BLACK.stroke_width(1),
    ))?;
    for (kind, colour) in [
        (WorkspaceKind::Empty, RGBColor(150, 150, 150)),
        (WorkspaceKind::Point, RGBColor(220, 40, 40)),
        (WorkspaceKind::Curve, RGBColor(230, 150, 20)),
        (WorkspaceKind::Area, RGBColor(31, 90, 220)),
    ] {
        chart
            .draw_series(
                rows.iter()
                    .filter(|r| r.kind == kind)
                    .map(|r| Circle::new((r.diameter_m, r.area_m2), 4, colour.filled())),
            )?
            .label(kind.name())
            .legend(move |(x, y)| Circle::new((x, y), 4, colour.filled()));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
