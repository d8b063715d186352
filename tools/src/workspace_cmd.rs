//! `stingerctl workspace`: the body's reachable workspace for three anchor points, as a summary,
//! JSON or an SVG drawn like the paper's Figure 2; the paper's six panels; the tunnel-size sweep.

use anyhow::{bail, Context, Result};
use std::path::PathBuf;
use std::process::ExitCode;

use stinger_proto::sweep::{sweep, SweepLayout};
use stinger_proto::workspace::{analyse, paper_cases};
use stinger_proto::{RobotSpec, Vec2, Workspace, WorkspaceKind};

use crate::svg;

/// Writes `text` to standard output; a closed pipe (`| head`) is not worth a panic.
pub fn print_stdout(text: &str) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}

/// Arguments of `stingerctl workspace`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  stingerctl workspace --central 0,0 --left -0.76,1.31 --right 0.76,1.31\n  stingerctl workspace --central 0,0 --left -0.76,1.31 --right 0.76,1.31 --json\n  stingerctl workspace --paper-figure out/fig2\n  stingerctl workspace --sweep --svg out/sweep.svg"
)]
pub struct Args {
    /// Central leg's anchor point "X,Y" in metres (the paper puts it at the origin).
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    pub central: Option<Vec2>,
    /// Left leg's anchor point "X,Y" in metres.
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    pub left: Option<Vec2>,
    /// Right leg's anchor point "X,Y" in metres.
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    pub right: Option<Vec2>,
    /// Print one JSON object (kind, area_m2, outline, ...) instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Also draw the workspace (or, with --sweep, the sweep) to this SVG file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Write the six panels (a)-(f) of the paper's Figure 2 as SVG files into DIR.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["central", "left", "right", "sweep"])]
    pub paper_figure: Option<PathBuf>,
    /// Workspace area against tunnel size for a fixed deployment layout.
    #[arg(long, conflicts_with_all = ["central", "left", "right"])]
    pub sweep: bool,
    /// Robot description (TOML); the paper's robot when absent.
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// Tolerance for telling a point or a curve from an area, in millimetres.
    #[arg(long, default_value_t = 1.0)]
    pub tol_mm: f64,
}

/// Parses "X,Y" (metres) into a point; refuses anything that is not two finite numbers.
pub fn parse_point(s: &str) -> Result<Vec2, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [x, y] = parts.as_slice() else {
        return Err(format!(
            "expected a point \"X,Y\" in metres (e.g. -0.76,1.31), got {s:?}"
        ));
    };
    let num = |t: &str, axis: &str| -> Result<f64, String> {
        let v: f64 = t
            .parse()
            .map_err(|_| format!("{axis} = {t:?} is not a number (point {s:?})"))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!(
                "{axis} = {t} must be a finite number (point {s:?})"
            ))
        }
    };
    Ok(Vec2::new(num(x, "x")?, num(y, "y")?))
}

fn load_spec(path: &Option<PathBuf>) -> Result<RobotSpec> {
    match path {
        None => Ok(RobotSpec::default()),
        Some(p) => {
            let text =
                stinger_sim::input::read_bounded(p, stinger_sim::input::MAX_CONFIG_FILE_BYTES)
                    .with_context(|| format!("reading robot spec {}", p.display()))?;
            Ok(RobotSpec::from_toml_str(&text).with_context(|| format!("in {}", p.display()))?)
        }
    }
}

/// A short human summary of a workspace.
pub fn summary(ws: &Workspace) -> String {
    let mut s = format!("workspace: {}", ws.kind.name());
    match ws.kind {
        WorkspaceKind::Area => {
            s += &format!(
                "\narea: {:.4} m^2 ({:.0} cm^2) in {} piece(s)",
                ws.area_m2,
                ws.area_m2 * 1e4,
                ws.outlines.len()
            );
        }
        WorkspaceKind::Point => s += " (only one body position satisfies every limit)",
        WorkspaceKind::Curve => s += " (the body can only slide along a line or arc)",
        WorkspaceKind::Empty => {
            s += " (no body position satisfies every limit: the robot cannot brace here)"
        }
    }
    if let Some([x, y]) = ws.centroid {
        s += &format!("\nbody position (centroid): ({x:.3}, {y:.3}) m");
    }
    s += &format!("\ntolerance: {} mm", ws.tol_m * 1e3);
    s
}

/// Runs the subcommand.
pub fn run(args: Args) -> Result<ExitCode> {
    let mut out = String::new();
    let result = run_into(args, &mut out);
    print_stdout(&out);
    result
}

fn run_into(args: Args, out: &mut String) -> Result<ExitCode> {
    use std::fmt::Write;
    let spec = load_spec(&args.spec)?;
    if !(args.tol_mm > 0.0 && args.tol_mm <= 100.0) {
        bail!(
            "--tol-mm {} is out of range; allowed (0, 100] mm",
            args.tol_mm
        );
    }
    let tol = args.tol_mm * 1e-3;

    if let Some(dir) = &args.paper_figure {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for case in paper_cases(&spec) {
            let ws = analyse(&spec, case.anchors, tol)?;
            let path = dir.join(format!("fig2{}.svg", case.panel));
            svg::draw_workspace(&path, &spec, &ws, case.caption)?;
            writeln!(
                out,
                "{}  {:<5} area {:.4} m^2  {}",
                path.display(),
                ws.kind.name(),
                ws.area_m2,
                case.caption
            )?;
        }
        return Ok(ExitCode::SUCCESS);
    }

    if args.sweep {
        let layout = SweepLayout::default();
        let rows = sweep(&spec, &layout)?;
        if args.json {
            writeln!(out, "{}", serde_json::to_string_pretty(&rows)?)?;
        } else {
            writeln!(out,
                "tunnel-size sweep: circular section, central anchor at the floor, body at the centre, side legs at {:.0} deg",
                layout.side_angle_rad.to_degrees()
            )?;
            writeln!(
                out,
                "{:>12}  {:<6}  {:>10}",
                "diameter_m", "kind", "area_m2"
            )?;
            for r in &rows {
                writeln!(
                    out,
                    "{:>12.3}  {:<6}  {:>10.4}",
                    r.diameter_m,
                    r.kind.name(),
                    r.area_m2
                )?;
            }
        }
        if let Some(path) = &args.svg {
            svg::draw_sweep(path, &rows)?;
            eprintln!("wrote {}", path.display());
        }
        return Ok(ExitCode::SUCCESS);
    }

    let (Some(c), Some(l), Some(r)) = (args.central, args.left, args.right) else {
        bail!("give all three anchors (--central X,Y --left X,Y --right X,Y), or --paper-figure DIR, or --sweep");
    };
    let ws = analyse(&spec, [c, l, r], tol)?;
    if args.json {
        writeln!(out, "{}", serde_json::to_string(&ws)?)?;
    } else {
        writeln!(out, "{}", summary(&ws))?;
    }
    if let Some(path) = &args.svg {
        svg::draw_workspace(path, &spec, &ws, &format!("Workspace: {}", ws.kind.name()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_parse_and_bad_ones_are_named() {
        assert_eq!(parse_point("-0.5, 1.25").unwrap(), Vec2::new(-0.5, 1.25));
        assert!(parse_point("1").unwrap_err().contains("X,Y"));
        assert!(parse_point("1,2,3").unwrap_err().contains("X,Y"));
        assert!(parse_point("a,2").unwrap_err().contains("x = \"a\""));
        assert!(parse_point("1,NaN").unwrap_err().contains("finite"));
        assert!(parse_point("1,inf").unwrap_err().contains("finite"));
    }
}
