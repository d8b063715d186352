//! The run's time series: CSV, and the paper's Figure 5 as an SVG (stacked force plots, force
//! ratio, phases as coloured bands).

use anyhow::{bail, Result};
use std::io::Write;
use std::path::Path;

use plotters::prelude::*;
use stinger_control::runner::MissionReport;
use stinger_proto::mission::Phase;

pub(super) fn write_csv(path: &Path, r: &MissionReport) -> Result<()> {
    crate::svg::ensure_parent(path)?;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        out,
        "time_s,phase,central_force_n,left_force_n,right_force_n,bit_force_n,central_share,left_share,right_share,central_length_m,left_length_m,right_length_m,left_angle_rad,right_angle_rad,drill_extension_m,drill_depth_m,drill_spin"
    )?;
    for s in &r.samples {
        let shares = shares(s.leg_force_n);
        writeln!(
            out,
            "{:.3},{},{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{}",
            s.time_s,
            s.phase.name(),
            s.leg_force_n[0],
            s.leg_force_n[1],
            s.leg_force_n[2],
            s.bit_force_n,
            shares[0],
            shares[1],
            shares[2],
            s.leg_length_m[0],
            s.leg_length_m[1],
            s.leg_length_m[2],
            s.side_angle_rad[0],
            s.side_angle_rad[1],
            s.drill_extension_m,
            s.drill_depth_m,
            u8::from(s.drill_spin)
        )?;
    }
    out.flush()?;
    Ok(())
}

/// How the load splits among the legs (fractions; zero while no leg pushes).
fn shares(f: [f64; 3]) -> [f64; 3] {
    let pos = f.map(|x| x.max(0.0));
    let total: f64 = pos.iter().sum();
    if total < 5.0 {
        [0.0; 3]
    } else {
        pos.map(|x| x / total)
    }
}

fn phase_colour(p: Phase) -> RGBColor {
    match p {
        Phase::Stowed | Phase::Held | Phase::Open => RGBColor(230, 230, 230),
        Phase::Opening => RGBColor(200, 220, 255),
        Phase::InitialBracing => RGBColor(200, 255, 200),
        Phase::HardBracing => RGBColor(255, 240, 180),
        Phase::HandingOver => RGBColor(235, 250, 215),
        Phase::Braced => RGBColor(220, 245, 245),
        Phase::DrillAligning | Phase::DrillApproaching => RGBColor(240, 210, 255),
        Phase::Drilling => RGBColor(255, 205, 205),
        Phase::DrillRetracting => RGBColor(255, 225, 200),
        Phase::Releasing | Phase::Aborting => RGBColor(215, 215, 240),
        Phase::EStop | Phase::Fault => RGBColor(255, 150, 150),
    }
}

/// Reads one plotted quantity from a sample.
type SampleValue = Box<dyn Fn(&stinger_control::runner::Sample) -> f64>;

/// Draw Figure 5: one panel per leg and the bit, then the force ratio; phases as bands.
pub fn plot(path: &Path, title: &str, r: &MissionReport) -> Result<()> {
    if path.extension().and_then(|e| e.to_str()) != Some("svg") {
        bail!(
            "--plot {}: only SVG output is supported (give a .svg file)",
            path.display()
        );
    }
    let end = r.end_time_s.max(1.0);
    crate::svg::ensure_parent(path)?;
    let root = SVGBackend::new(path, (1000, 1100)).into_drawing_area();
    root.fill(&WHITE)?;
    let (head, body) = root.split_vertically(40);
    head.titled(
        &format!("Stinger sim-mission: {title} (Figure 5)"),
        ("sans-serif", 22),
    )?;
    let panels = body.split_evenly((5, 1));
    let series: [(&str, RGBColor, SampleValue); 4] = [
        (
            "central leg force [N]",
            BLUE,
            Box::new(|s| s.leg_force_n[0]),
        ),
        (
            "left leg force [N]",
            RGBColor(0, 140, 0),
            Box::new(|s| s.leg_force_n[1]),
        ),
        (
            "right leg force [N]",
            RGBColor(200, 120, 0),
            Box::new(|s| s.leg_force_n[2]),
        ),
        ("bit force [N]", RED, Box::new(|s| s.bit_force_n)),
    ];
    for (area, (label, colour, value)) in panels.iter().zip(series.iter()) {
        let top = r.samples.iter().map(value).fold(10.0f64, f64::max) * 1.1;
        let mut chart = ChartBuilder::on(area)
            .margin(6)
            .x_label_area_size(22)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..end, 0.0..top)?;
        chart
            .configure_mesh()
            .y_desc(*label)
            .light_line_style(WHITE)
            .draw()?;
        draw_bands(&mut chart, r, top)?;
        if std::ptr::eq(area, &panels[0]) {
            // Name each band once, on the top panel.
            chart.draw_series(
                r.phases
                    .iter()
                    .filter(|p| p.duration_s > 0.02 * end)
                    .map(|p| {
                        Text::new(
                            p.phase.name().to_string(),
                            (p.start_s + 0.005 * end, top * 0.93),
                            ("sans-serif", 11),
                        )
                    }),
            )?;
        }
        chart.draw_series(LineSeries::new(
            r.samples.iter().map(|s| (s.time_s, value(s))),
            colour,
        ))?;
    }
    let mut chart = ChartBuilder::on(&panels[4])
        .margin(6)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..end, 0.0..100.0)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("force ratio [%]")
        .light_line_style(WHITE)
        .draw()?;
    draw_bands(&mut chart, r, 100.0)?;
    for (i, (name, colour)) in [
        ("central", BLUE),
        ("left", RGBColor(0, 140, 0)),
        ("right", RGBColor(200, 120, 0)),
    ]
    .into_iter()
    .enumerate()
    {
        chart
            .draw_series(LineSeries::new(
                r.samples
                    .iter()
                    .map(|s| (s.time_s, 100.0 * shares(s.leg_force_n)[i])),
                colour,
            ))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_bands(chart: &mut Chart<'_, '_>, r: &MissionReport, top: f64) -> Result<()> {
    chart.draw_series(r.phases.iter().filter(|p| p.duration_s > 0.0).map(|p| {
        Rectangle::new(
            [(p.start_s, 0.0), (p.start_s + p.duration_s, top)],
            phase_colour(p.phase).mix(0.6).filled(),
        )
    }))?;
    Ok(())
}
