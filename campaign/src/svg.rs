//! The campaign's timeline as SVG: one row per robot, campaign time across, each activity a bar
//! coloured by its kind (hatched darker when it did not end well), site names on the bars.

use std::path::Path;

use anyhow::{Context, Result};

/// Makes `path`'s folder, so a drawing can go to a folder that does not exist yet.
fn ensure_parent(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(())
}
use plotters::prelude::*;
use stinger_fleet::campaign::timeline::robots;
use stinger_fleet::campaign::{Activity, ActivityKind};

/// The colour of an activity kind.
pub fn kind_colour(kind: ActivityKind) -> RGBColor {
    match kind {
        ActivityKind::Travel => RGBColor(150, 150, 150),
        ActivityKind::Grip => RGBColor(230, 150, 20),
        ActivityKind::Place => RGBColor(140, 90, 200),
        ActivityKind::Brace => RGBColor(31, 90, 220),
        ActivityKind::Drill => RGBColor(30, 160, 60),
        ActivityKind::Release => RGBColor(240, 200, 40),
        ActivityKind::Resupply => RGBColor(20, 180, 190),
        ActivityKind::Recover => RGBColor(220, 40, 40),
        ActivityKind::ZoneStop => RGBColor(90, 90, 90),
        ActivityKind::Wait => RGBColor(235, 200, 200),
    }
}

/// Draws `activities` (robots against campaign time) into `path`.
pub fn draw_timeline(path: &Path, title: &str, activities: &[Activity]) -> Result<()> {
    let rows = robots(activities);
    let end = activities.iter().map(|a| a.end_s).fold(1.0_f64, f64::max) * 1.02;
    let n = rows.len().max(1) as f64;
    ensure_parent(path)?;
    let height = 120 + 46 * rows.len().max(1) as u32;
    let root = SVGBackend::new(path, (1000, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let row_names = rows.clone();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..end, 0.0..n)?;
    chart
        .configure_mesh()
        .x_desc("campaign time (s)")
        .y_labels(rows.len().max(1) * 2 + 1)
        .y_label_formatter(&move |y: &f64| {
            // Row i spans [n-1-i, n-i]; label its middle only.
            let k = n - y - 0.5;
            let i = k.round();
            if (k - i).abs() < 1e-6 && i >= 0.0 {
                row_names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    let row_of = |robot: &str| rows.iter().position(|r| r == robot).unwrap_or(0) as f64;
    for kind in ActivityKind::ALL {
        let colour = kind_colour(kind);
        let mine: Vec<&Activity> = activities.iter().filter(|a| a.kind == kind).collect();
        chart
            .draw_series(mine.iter().map(|a| {
                let top = n - row_of(&a.robot) - 0.15;
                let style = if a.ok {
                    colour.filled()
                } else {
                    colour.mix(0.45).filled()
                };
                Rectangle::new([(a.start_s, top - 0.7), (a.end_s, top)], style)
            }))?
            .label(kind.name())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled()));
        // A failed activity gets a red outline, so it reads without colour too.
        chart.draw_series(mine.iter().filter(|a| !a.ok).map(|a| {
            let top = n - row_of(&a.robot) - 0.15;
            Rectangle::new(
                [(a.start_s, top - 0.7), (a.end_s, top)],
                RED.stroke_width(2),
            )
        }))?;
    }
    // Site names on drilling bars, where the sites are told apart.
    chart.draw_series(
        activities
            .iter()
            .filter(|a| a.kind == ActivityKind::Drill)
            .filter_map(|a| {
                let site = a.site.as_ref()?;
                let top = n - row_of(&a.robot) - 0.15;
                Some(Text::new(
                    site.clone(),
                    (a.start_s, top - 0.75),
                    ("sans-serif", 11).into_font().color(&BLACK),
                ))
            }),
    )?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .border_style(BLACK)
        .background_style(WHITE.mix(0.85))
        .draw()?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use stinger_fleet::campaign::Timeline;

    #[test]
    fn the_timeline_draws_a_row_per_robot_and_a_bar_per_activity() {
        let mut t = Timeline::new();
        t.record("d1", ActivityKind::Place, Some("A"), 0.0, 20.0, true);
        t.record("s1", ActivityKind::Brace, Some("A"), 20.0, 60.0, true);
        t.record("s1", ActivityKind::Drill, Some("A"), 60.0, 200.0, true);
        t.record("s2", ActivityKind::Recover, Some("B"), 90.0, 120.0, false);
        let a = t.into_activities();
        let dir = std::env::temp_dir().join(format!("timeline-{}", std::process::id()));
        let path = dir.join("t.svg");
        draw_timeline(&path, "test", &a).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        // plotters writes each text on its own line.
        for word in ["d1", "s1", "s2", "drill", "recover", "A"] {
            assert!(svg.lines().any(|l| l.trim() == word), "{word} missing");
        }
        // Four bars, one red outline, eight legend swatches at least.
        assert!(svg.matches("<rect").count() >= 4 + 1 + 8, "{svg}");
    }
}
