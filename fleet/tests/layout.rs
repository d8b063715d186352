//! The drift's layout in the mine file: bays, the depot, dead ends; checked like every other
//! field, a default for files without one, bays in generated mines.

use stinger_fleet::layout::{DriftEnd, Layout};
use stinger_fleet::mine::{koutzi_sample, Mine, MineError};
use stinger_fleet::mine_gen::{generate, GENERATED_BAY_LENGTH_M};

const SQUARE: &str = "points_m = [[-0.8, 0.0], [0.8, 0.0], [0.8, 1.8], [-0.8, 1.8]]";

fn parse(text: &str) -> Result<Mine, MineError> {
    Mine::from_toml_str(text, &|f| {
        Err(MineError::Input(stinger_sim::input::InputFileError::Io {
            path: f.into(),
            reason: "no files in this test".into(),
        }))
    })
}

fn mine_with(layout: &str) -> String {
    format!(
        "name = \"m\"\nlength_m = 100\ndepot_station_m = 0\n[[sections]]\nstation_m = 0\n{SQUARE}\n{layout}"
    )
}

#[test]
fn a_mine_without_a_layout_has_the_depot_as_its_only_bay_and_keeps_its_file_and_digest() {
    let text = format!("name = \"m\"\nlength_m = 50\ndepot_station_m = 20\n[[sections]]\nstation_m = 0\n{SQUARE}\n");
    let m = parse(&text).unwrap();
    assert_eq!(m.layout, Layout::default_for(20.0, 50.0));
    assert!(m.layout.bays.is_empty());
    assert_eq!((m.layout.depot.from_m, m.layout.depot.to_m), (15.0, 25.0));
    assert_eq!(m.layout.depot.capacity, None, "the depot holds every robot");
    assert!(m.layout.is_dead_end(DriftEnd::Portal) && m.layout.is_dead_end(DriftEnd::Face));
    // Written back without a layout table: the same file, so the same digest as before.
    assert!(m.to_file().layout.is_none());
    let same = parse(&format!("{text}[layout]\n")).unwrap();
    assert_eq!(
        same.digest(),
        m.digest(),
        "an empty [layout] is the default"
    );
    // The depot's extent is cut at the drift's ends.
    let at_portal = Layout::default_for(0.0, 50.0);
    assert_eq!((at_portal.depot.from_m, at_portal.depot.to_m), (0.0, 5.0));
}

#[test]
fn the_sample_mine_has_two_bays_and_round_trips_with_them() {
    let m = koutzi_sample().unwrap();
    let bays: Vec<(&str, f64, f64, Option<u32>)> = m
        .layout
        .bays
        .iter()
        .map(|b| (b.name.as_str(), b.from_m, b.to_m, b.capacity))
        .collect();
    assert_eq!(
        bays,
        vec![
            ("bay-15", 12.0, 18.0, Some(1)),
            ("bay-42", 39.0, 45.0, Some(1))
        ]
    );
    let text = toml::to_string(&m.to_file()).unwrap();
    assert_eq!(parse(&text).unwrap(), m);
    // Refuges: the bays and the depot, by station.
    let names: Vec<String> = m
        .layout
        .refuges(m.length_m)
        .into_iter()
        .map(|b| b.name)
        .collect();
    assert_eq!(names, ["depot", "bay-15", "bay-42"]);
}

#[test]
fn bays_are_sorted_named_and_an_open_end_is_a_refuge() {
    let m = parse(&mine_with(
        "[layout]\ndead_ends = [\"portal\"]\ndepot_length_m = 4\n\
         [[layout.bays]]\nstation_m = 60\nlength_m = 8\ncapacity = 2\n\
         [[layout.bays]]\nstation_m = 30\nname = \"mid\"\n",
    ))
    .unwrap();
    let l = &m.layout;
    assert_eq!(l.bays[0].name, "mid");
    assert_eq!(
        (l.bays[0].from_m, l.bays[0].to_m, l.bays[0].capacity),
        (27.0, 33.0, Some(1))
    );
    assert_eq!(l.bays[1].name, "bay-60");
    assert_eq!(
        (l.bays[1].from_m, l.bays[1].to_m, l.bays[1].capacity),
        (56.0, 64.0, Some(2))
    );
    assert!(l.bays[0].contains(27.0) && !l.bays[0].contains(26.9));
    assert!(!l.is_dead_end(DriftEnd::Face));
    let refuges = l.refuges(m.length_m);
    let last = refuges.last().unwrap();
    assert_eq!(
        (last.name.as_str(), last.station_m, last.capacity),
        ("face", 100.0, None)
    );
    assert_eq!(refuges.len(), 4, "depot, mid, bay-60, the open face");
    let text = toml::to_string(&m.to_file()).unwrap();
    assert_eq!(parse(&text).unwrap(), m);
}

#[test]
fn bad_layouts_are_refused_naming_the_field_and_the_allowed_range() {
    let cases = [
        ("[layout]\ndepot_length_m = 0\n", "layout.depot_length_m", "allowed [1, 500]"),
        ("[[layout.bays]]\nstation_m = 120\n", "layout.bays[0].station_m", "allowed [3, 97]"),
        ("[[layout.bays]]\nstation_m = 1\n", "layout.bays[0].station_m", "allowed [3, 97]"),
        ("[[layout.bays]]\nstation_m = 50\nlength_m = 0.5\n", "layout.bays[0].length_m", "allowed [1, 100]"),
        ("[[layout.bays]]\nstation_m = 50\ncapacity = 0\n", "layout.bays[0].capacity", "allowed [1, 64]"),
        ("[[layout.bays]]\nstation_m = 50\ncapacity = 65\n", "layout.bays[0].capacity", "allowed [1, 64]"),
        ("[[layout.bays]]\nstation_m = 50\n[[layout.bays]]\nstation_m = 54\n", "layout.bays[1]", "overlaps bay-50"),
        ("[[layout.bays]]\nstation_m = 54\n[[layout.bays]]\nstation_m = 50\n", "layout.bays[0]", "overlaps bay-50"),
        ("[[layout.bays]]\nstation_m = 7\n", "layout.bays[0]", "overlaps the depot"),
        ("[[layout.bays]]\nstation_m = 50\nname = \"depot\"\n", "layout.bays[0].name", "used by another"),
        ("[[layout.bays]]\nstation_m = 50\nname = \"a\"\n[[layout.bays]]\nstation_m = 70\nname = \"a\"\n", "layout.bays[1].name", "used by another"),
        ("[[layout.bays]]\nstation_m = 50\nname = \" \"\n", "layout.bays[0].name", "empty"),
        ("[layout]\ndead_ends = [\"face\", \"face\"]\n", "layout.dead_ends", "each at most once"),
        ("[[layout.bays]]\nstation_m = nan\n", "layout.bays[0].station_m", "out of range"),
    ];
    for (layout, want, says) in cases {
        let text = mine_with(layout);
        let e = parse(&text).expect_err(layout);
        match &e {
            MineError::Field { field, reason } => {
                assert_eq!(field, want, "{layout} -> {e}");
                assert!(reason.contains(says), "{layout} -> {e}");
            }
            other => panic!("{layout}: not a field error: {other}"),
        }
    }
    // Unknown fields and ends are the parser's, named.
    for (layout, word) in [
        ("[layout]\nbay = []\n", "bay"),
        ("[layout]\ndead_ends = [\"roof\"]\n", "roof"),
        ("[[layout.bays]]\nstation_m = 50\nwidth_m = 3\n", "width_m"),
    ] {
        let e = parse(&mine_with(layout)).unwrap_err();
        assert!(
            matches!(&e, MineError::Parse(m) if m.contains(word)),
            "{layout} -> {e}"
        );
    }
}

#[test]
fn generated_mines_have_a_bay_every_25_m_and_no_site_in_one() {
    let m = generate(5, 30, 300.0).unwrap();
    let stations: Vec<f64> = m.layout.bays.iter().map(|b| b.station_m).collect();
    assert_eq!(stations.len(), 12);
    assert_eq!(stations[0], 12.5);
    assert!(stations.windows(2).all(|w| w[1] - w[0] == 25.0));
    for b in &m.layout.bays {
        assert_eq!(b.to_m - b.from_m, GENERATED_BAY_LENGTH_M);
        assert!(
            m.sites.iter().all(|s| !b.contains(s.station_m)),
            "{} holds a site",
            b.name
        );
    }
    assert!(
        generate(1, 1, 10.0).unwrap().layout.bays.is_empty(),
        "too short for a bay"
    );
    // The longest generated drift (the section limit allows about 5 km) has a bay every 25 m.
    let long = generate(1, 2, 5000.0).unwrap();
    assert_eq!(long.layout.bays.len(), 200);
}
