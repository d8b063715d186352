//! `stingerctl workspace` as a user runs it: outputs, files, and errors for bad input.

use std::process::{Command, Output};

fn stingerctl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stingerctl"))
        .args(args)
        .output()
        .expect("stingerctl runs")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

const ANCHORS: [&str; 6] = [
    "--central",
    "0,0",
    "--left",
    "-0.758,1.3125",
    "--right",
    "0.758,1.3125",
];

#[test]
fn summary_and_json_describe_the_same_area() {
    let o = stingerctl(&[&["workspace"], &ANCHORS[..]].concat());
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("workspace: area"), "{out}");
    let o = stingerctl(&[&["workspace", "--json"], &ANCHORS[..]].concat());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["kind"], "area");
    let area = v["area_m2"].as_f64().unwrap();
    assert!(area > 0.1 && area < 0.3, "{area}");
    let outline = v["outline"].as_array().unwrap();
    assert!(outline.len() > 10 && outline.iter().all(|p| p.as_array().unwrap().len() == 2));
}

#[test]
fn svg_and_paper_figure_files_are_written() {
    let dir = std::env::temp_dir().join(format!("stinger-fig-{}", std::process::id()));
    let svg = dir.join("one.svg");
    let o = stingerctl(&[&["workspace", "--svg", svg.to_str().unwrap()], &ANCHORS[..]].concat());
    assert!(o.status.success(), "{:?}", text(&o));
    let body = std::fs::read_to_string(&svg).unwrap();
    assert!(body.starts_with("<svg") && body.contains("x (m)"));
    let o = stingerctl(&["workspace", "--paper-figure", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{:?}", text(&o));
    for (panel, kind) in [
        ('a', "point"),
        ('b', "point"),
        ('c', "area"),
        ('d', "area"),
        ('e', "area"),
        ('f', "curve"),
    ] {
        let body = std::fs::read_to_string(dir.join(format!("fig2{panel}.svg"))).unwrap();
        assert!(
            body.contains(&format!("({panel})")),
            "panel {panel} has its caption"
        );
        assert!(
            text(&o).0.contains(&format!("fig2{panel}.svg  {kind}")),
            "{}",
            text(&o).0
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sweep_goes_from_empty_through_area_to_a_point() {
    let o = stingerctl(&["workspace", "--sweep", "--json"]);
    assert!(o.status.success());
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&o.stdout).unwrap();
    let kinds: Vec<&str> = rows.iter().map(|r| r["kind"].as_str().unwrap()).collect();
    let first_area = kinds.iter().position(|k| *k == "area").unwrap();
    let last_area = kinds.iter().rposition(|k| *k == "area").unwrap();
    assert!(kinds[..first_area].contains(&"empty"), "{kinds:?}");
    assert_eq!(kinds[last_area + 1], "point", "{kinds:?}");
}

#[test]
fn bad_input_gets_a_clear_error_and_non_zero_exit() {
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "workspace",
                "--central",
                "0",
                "--left",
                "-1,1",
                "--right",
                "1,1",
            ],
            "X,Y",
        ),
        (
            &[
                "workspace",
                "--central",
                "0,0",
                "--left",
                "NaN,1",
                "--right",
                "1,1",
            ],
            "finite",
        ),
        (
            &[
                "workspace",
                "--central",
                "0,0",
                "--left",
                "0,0",
                "--right",
                "1,1",
            ],
            "coincides with the central anchor",
        ),
        (
            &["workspace", "--central", "0,0", "--left", "-1,1"],
            "give all three anchors",
        ),
        (&["workspace", "--tol-mm", "0", "--sweep"], "--tol-mm"),
        (
            &["workspace", "--spec", "/nonexistent/spec.toml", "--sweep"],
            "reading robot spec",
        ),
    ];
    for (args, needle) in cases {
        let o = stingerctl(args);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn an_invalid_spec_file_names_the_field() {
    let path = std::env::temp_dir().join(format!("stinger-spec-{}.toml", std::process::id()));
    std::fs::write(&path, "[legs]\nmin_length_m = -1.0\n").unwrap();
    let o = stingerctl(&["workspace", "--sweep", "--spec", path.to_str().unwrap()]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("legs.min_length_m") && err.contains("-1"),
        "{err}"
    );
    std::fs::remove_file(&path).ok();
}

#[test]
fn two_side_anchors_may_coincide() {
    let o = stingerctl(&[
        "workspace",
        "--central",
        "0,0",
        "--left",
        "0,1.75",
        "--right",
        "0,1.75",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("workspace: curve"), "{out}");
}

#[test]
fn a_closed_pipe_is_not_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_stingerctl"))
        .args(["workspace", "--sweep", "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("stingerctl runs");
    // Close the reading end at once, as `| head -c 0` would.
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("exits");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
}
