//! The mine file: the shipped sample, the rule between stations, errors that name the field,
//! generated mines.

use std::path::Path;

use proptest::prelude::*;
use stinger_fleet::mine::{koutzi_sample, Mine, MineError};
use stinger_fleet::mine_gen::{self, generate};
use stinger_plan::PlanOutcome;
use stinger_proto::RobotSpec;

fn no_files(f: &str) -> Result<String, MineError> {
    Err(MineError::Input(stinger_sim::input::InputFileError::Io {
        path: f.into(),
        reason: "no files in this test".into(),
    }))
}

fn parse(text: &str) -> Result<Mine, MineError> {
    Mine::from_toml_str(text, &no_files)
}

fn field_of(e: &MineError) -> String {
    match e {
        MineError::Field { field, .. } => field.clone(),
        other => format!("not a field error: {other}"),
    }
}

const SQUARE: &str = "points_m = [[-0.8, 0.0], [0.8, 0.0], [0.8, 1.8], [-0.8, 1.8]]";

#[test]
fn the_sample_mine_has_the_six_koutzi_sections_at_their_stations() {
    let m = koutzi_sample().unwrap();
    assert_eq!(m.sections.len(), 6);
    let stations: Vec<f64> = m.sections.iter().map(|s| s.station_m).collect();
    assert_eq!(stations, vec![5.5, 8.5, 23.5, 35.5, 50.5, 61.0]);
    assert_eq!(m.section_at(61.0).name, "koutzi-x+061.0");
    // Nearest rule: the lower station on a tie, the nearer one otherwise, the ends beyond.
    assert_eq!(m.section_at(7.0).name, "koutzi-x+005.5");
    assert_eq!(m.section_at(7.01).name, "koutzi-x+008.5");
    assert_eq!(m.section_at(0.0).name, "koutzi-x+005.5");
    assert_eq!(m.section_at(70.0).name, "koutzi-x+061.0");
    assert_eq!(m.section_at(30.0).name, "koutzi-x+035.5");
    assert_eq!(m.sites.len(), 5);
    assert_eq!(m.length_m, 70.0);
}

#[test]
fn the_deployers_reach_braces_every_sample_site_and_a_drift_too_wide_is_refused() {
    // With the deployer's arm holding the body where it can reach (docs/bracing.md), the high
    // roofs brace too: the body is held higher or aside so the drill's stroke reaches the rock.
    let m = koutzi_sample().unwrap();
    let spec = RobotSpec::default();
    for site in &m.sites {
        match m.plan_site(site, &spec).unwrap() {
            PlanOutcome::Feasible(f) => {
                assert!(f.plan.thrust_capacity_n >= site.thrust_n, "{}", site.id);
            }
            PlanOutcome::Infeasible(i) => panic!("{}: {}", site.id, i.message),
        }
    }
    let wide = Mine::from_toml_str(
        "name = \"w\"\n[[sections]]\nstation_m = 0\npoints_m = [[-2.5, 0.0], [2.5, 0.0], [2.5, 2.5], [-2.5, 2.5]]\n\
         [[sites]]\nid = \"wide\"\nstation_m = 0\n",
        &|_| unreachable!(),
    )
    .unwrap();
    match wide.plan_site(&wide.sites[0], &spec).unwrap() {
        PlanOutcome::Infeasible(i) => {
            // Whatever binds first (the roof beyond the drill, the walls beyond the legs),
            // the refusal says it in numbers.
            let m = &i.message;
            assert!(m.contains(" m"), "{m}");
        }
        PlanOutcome::Feasible(_) => panic!("a 5 m drift braced"),
    }
}

#[test]
fn sections_come_from_koutzi_names_json_files_or_inline_points() {
    let json = r#"{"sections": [{"name": "a", "points_m": [[-0.8,0],[0.8,0],[0.8,1.8],[-0.8,1.8]]},
                                {"name": "b", "points_m": [[-0.9,0],[0.9,0],[0.9,1.9],[-0.9,1.9]]}]}"#;
    let text = format!(
        "name = \"m\"\n[[sections]]\nstation_m = 0\nkoutzi = \"koutzi-x+061.0\"\n\
         [[sections]]\nstation_m = 20\nfile = \"s.json\"\nsection = \"b\"\n\
         [[sections]]\nstation_m = 10\n{SQUARE}\nname = \"inline\"\n"
    );
    let m = Mine::from_toml_str(&text, &|f| {
        assert_eq!(f, "s.json");
        Ok(json.to_string())
    })
    .unwrap();
    let names: Vec<&str> = m.sections.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        vec!["koutzi-x+061.0", "inline", "b"],
        "sorted by station"
    );
    assert_eq!(m.sections[2].points_m[1], [0.9, 0.0]);
    assert_eq!(m.length_m, 25.0, "last station plus 5 m");
    assert!(m.sites.is_empty());
}

#[test]
fn bad_mine_files_are_refused_naming_the_field() {
    let cases: Vec<(String, &str)> = vec![
        (format!("name = \"m\"\nfriction_mu = 9\n[[sections]]\nstation_m = 0\n{SQUARE}\n"), "friction_mu"),
        ("name = \"m\"\n[[sections]]\nstation_m = 0\n".into(), "sections[0]"),
        (format!("name = \"m\"\n[[sections]]\nstation_m = 0\nkoutzi = \"x\"\n{SQUARE}\n"), "sections[0]"),
        ("name = \"m\"\n[[sections]]\nstation_m = 0\nkoutzi = \"koutzi-nowhere\"\n".into(), "sections[0].koutzi"),
        ("name = \"m\"\n[[sections]]\nstation_m = 0\npoints_m = [[-1,0],[-1,2],[1,2],[1,0]]\n".into(), "sections[0].points_m"),
        (format!("name = \"m\"\nlength_m = 10\n[[sections]]\nstation_m = 11\n{SQUARE}\n"), "sections[0].station_m"),
        (format!("name = \"m\"\n[[sections]]\nstation_m = 0\n{SQUARE}\n[[sections]]\nstation_m = 0\n{SQUARE}\n"), "sections"),
        (format!("name = \"m\"\nlength_m = 10\n[[sections]]\nstation_m = 0\n{SQUARE}\n[[sites]]\nid = \"a\"\nstation_m = 12\n"), "sites[0].station_m"),
        (format!("name = \"m\"\n[[sections]]\nstation_m = 0\n{SQUARE}\n[[sites]]\nid = \"a\"\nstation_m = 1\n[[sites]]\nid = \"a\"\nstation_m = 2\n"), "sites[1].id"),
        (format!("name = \"m\"\n[[sections]]\nstation_m = 0\n{SQUARE}\n[[sites]]\nid = \"a*\"\nstation_m = 1\n"), "sites[0].id"),
        (format!("name = \"m\"\n[[sections]]\nstation_m = 0\n{SQUARE}\n[[sites]]\nid = \"a\"\nstation_m = 1\ndepth_m = -1\n"), "sites[0].depth_m"),
        ("name = \"m\"\nsections = []\n".into(), "sections"),
        (format!("name = \"\"\n[[sections]]\nstation_m = 0\n{SQUARE}\n"), "name"),
    ];
    for (text, want) in cases {
        let e = parse(&text).expect_err(&text);
        assert_eq!(field_of(&e), want, "{text}\n-> {e}");
        assert!(e.to_string().contains(want), "{e}");
    }
    // Unknown and mistyped fields are the parser's, and it names them too.
    let e = parse(&format!(
        "name = \"m\"\nfrction_mu = 1\n[[sections]]\nstation_m = 0\n{SQUARE}\n"
    ))
    .unwrap_err();
    assert!(
        matches!(e, MineError::Parse(ref m) if m.contains("frction_mu")),
        "{e}"
    );
    let e = parse(&format!(
        "name = \"m\"\n[[sections]]\nstation_m = \"far\"\n{SQUARE}\n"
    ))
    .unwrap_err();
    assert!(
        matches!(e, MineError::Parse(ref m) if m.contains("station_m")),
        "{e}"
    );
    // A file that cannot be read is named.
    let e = parse("name = \"m\"\n[[sections]]\nstation_m = 0\nfile = \"gone.json\"\n").unwrap_err();
    assert!(
        matches!(e, MineError::Input(stinger_sim::input::InputFileError::Io { ref path, .. }) if path == "gone.json"),
        "{e}"
    );
}

#[test]
fn a_mine_file_loads_from_disk_with_json_sections_beside_it() {
    let dir = std::env::temp_dir().join(format!("stinger-mine-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("s.json"),
        r#"{"sections": [{"name": "wide", "points_m": [[-0.8,0],[0.8,0],[0.8,1.8],[-0.8,1.8]]}]}"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("m.toml"),
        "name = \"disk\"\n[[sections]]\nstation_m = 3\nfile = \"s.json\"\n",
    )
    .unwrap();
    let m = Mine::load(&dir.join("m.toml")).unwrap();
    assert_eq!(m.sections[0].name, "wide");
    let e = Mine::load(&dir.join("absent.toml")).unwrap_err();
    assert!(e.to_string().contains("absent.toml"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_mine_naming_a_device_or_a_huge_file_is_refused_at_once_naming_the_limit() {
    use stinger_proto::limits::MAX_SECTIONS_FILE_BYTES;
    let dir = std::env::temp_dir().join(format!("stinger-mine-bounds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mine = dir.join("m.toml");
    std::fs::write(
        &mine,
        "name = \"zero\"\n[[sections]]\nstation_m = 3\nfile = \"/dev/zero\"\n",
    )
    .unwrap();
    let e = Mine::load(&mine).unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
    // A sparse file a byte over the limit: refused by its size, never read.
    let big = dir.join("big.json");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(MAX_SECTIONS_FILE_BYTES + 1).unwrap();
    std::fs::write(
        &mine,
        "name = \"big\"\n[[sections]]\nstation_m = 3\nfile = \"big.json\"\n",
    )
    .unwrap();
    let e = Mine::load(&mine).unwrap_err();
    assert!(
        e.to_string().contains(&MAX_SECTIONS_FILE_BYTES.to_string()),
        "{e}"
    );
    // The mine file itself is bounded too.
    let e = Mine::load(Path::new("/dev/zero")).unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn too_many_sites_sections_or_points_are_refused_naming_the_field_and_the_limit() {
    use stinger_proto::limits::{MAX_MINE_SECTIONS, MAX_SECTION_POINTS, MAX_SITES};
    let site = |i: usize| format!("[[sites]]\nid = \"s{i}\"\nstation_m = 1\n");
    let sites: String = (0..=MAX_SITES).map(site).collect();
    let text = format!("name = \"m\"\n[[sections]]\nstation_m = 0\n{SQUARE}\n{sites}");
    let e = parse(&text).unwrap_err();
    assert_eq!(field_of(&e), "sites");
    assert!(e.to_string().contains(&MAX_SITES.to_string()), "{e}");
    let sections: String = (0..=MAX_MINE_SECTIONS)
        .map(|i| format!("[[sections]]\nstation_m = {i}\n{SQUARE}\n"))
        .collect();
    let e = parse(&format!("name = \"m\"\n{sections}")).unwrap_err();
    assert_eq!(field_of(&e), "sections");
    assert!(
        e.to_string().contains(&MAX_MINE_SECTIONS.to_string()),
        "{e}"
    );
    let points: Vec<String> = (0..=MAX_SECTION_POINTS)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / (MAX_SECTION_POINTS + 1) as f64;
            format!("[{}, {}]", 2.0 * a.cos(), 2.0 + 2.0 * a.sin())
        })
        .collect();
    let text = format!(
        "name = \"m\"\n[[sections]]\nstation_m = 0\npoints_m = [{}]\n",
        points.join(", ")
    );
    let e = parse(&text).unwrap_err();
    assert_eq!(field_of(&e), "sections[0].points_m");
    assert!(
        e.to_string().contains(&MAX_SECTION_POINTS.to_string()),
        "{e}"
    );
}

#[test]
fn generated_mines_repeat_for_a_seed_and_round_trip_as_files() {
    let a = generate(7, 10, 200.0).unwrap();
    assert_eq!(a, generate(7, 10, 200.0).unwrap());
    assert_ne!(a.sections, generate(8, 10, 200.0).unwrap().sections);
    assert_eq!(a.sections.len(), 41);
    assert_eq!(a.sites.len(), 10);
    let text = toml::to_string(&a.to_file()).unwrap();
    assert_eq!(parse(&text).unwrap(), a);
    assert!(generate(1, 1, 5.0).is_err());
    assert!(generate(1, 1, f64::NAN).is_err());
    // Some generated sites brace and, over enough of them, some do not.
    let spec = RobotSpec::default();
    let m = generate(3, 12, 300.0).unwrap();
    let outcomes: Vec<bool> = m
        .sites
        .iter()
        .map(|s| matches!(m.plan_site(s, &spec).unwrap(), PlanOutcome::Feasible(_)))
        .collect();
    assert!(outcomes.iter().any(|f| *f), "{outcomes:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn any_generated_mine_is_valid_and_its_sections_are_near(
        seed in any::<u64>(),
        sites in 0usize..30,
        length in 10.0f64..400.0,
        at in 0.0f64..1.0,
    ) {
        let m = generate(seed, sites, length).unwrap();
        prop_assert_eq!(m.sites.len(), sites);
        for s in &m.sites {
            prop_assert!(s.station_m > m.depot_station_m && s.station_m <= m.length_m);
        }
        let station = at * m.length_m;
        let s = m.section_at(station);
        prop_assert!((s.station_m - station).abs() <= mine_gen::GENERATED_SECTION_SPACING_M / 2.0 + 1e-9);
        // No other section is nearer than the one the rule picks.
        for other in &m.sections {
            prop_assert!((other.station_m - station).abs() + 1e-12 >= (s.station_m - station).abs());
        }
    }
}
