//! The campaign file's checks, each refusal naming its field.

use super::*;

fn mine() -> Vec<SiteRef> {
    ["A", "B", "C"]
        .iter()
        .enumerate()
        .map(|(i, id)| SiteRef {
            id: id.to_string(),
            station_m: 10.0 * i as f64,
            depth_m: 0.1,
            thrust_n: 300.0,
            holes_rad: Vec::new(),
        })
        .collect()
}

const BASE: &str = r#"
mine = "mine.toml"
[robots]
stingers = ["s1", "s2"]
deployers = ["d1"]
support = ["u1"]
"#;

pub(crate) fn resolve(extra: &str) -> Result<Campaign, CampaignError> {
    // Top-level keys before the tables, tables after them.
    let text = if extra.starts_with('[') {
        format!("{BASE}\n{extra}")
    } else {
        format!("{extra}\n{BASE}")
    };
    CampaignFile::from_toml_str(&text, "c.toml")?.resolve(Path::new("dir/c.toml"), &mine())
}

#[test]
fn defaults_are_every_site_auto_assigned() {
    let c = resolve("").unwrap();
    assert_eq!(c.sites.len(), 3);
    assert_eq!(c.assignment, Assignment::Auto);
    assert_eq!(c.mine, Path::new("dir/mine.toml"));
    assert_eq!(c.drill, DrillSpec::default());
    assert_eq!(c.sites[0].depth_m, 0.1, "the mine's own hole");
    let c = resolve("[drill]\ndepth_mm = 20\nthrust_n = 500").unwrap();
    assert!(c
        .sites
        .iter()
        .all(|s| s.depth_m == 0.02 && s.thrust_n == 500.0));
}

#[test]
fn a_site_list_keeps_its_order_and_refuses_unknown_sites() {
    let c = resolve(r#"sites = ["C", "A"]"#).unwrap();
    let ids: Vec<_> = c.sites.iter().map(|s| s.id.as_str()).collect();
    assert_eq!(ids, ["C", "A"]);
    let e = resolve(r#"sites = ["A", "Z"]"#).unwrap_err().to_string();
    assert!(e.contains("sites = Z") && e.contains("A, B, C"), "{e}");
    let e = resolve(r#"sites = ["A", "A"]"#).unwrap_err().to_string();
    assert!(e.contains("each site once"), "{e}");
    let e = resolve(r#"sites = "some""#).unwrap_err().to_string();
    assert!(e.contains("\"all\""), "{e}");
}

#[test]
fn explicit_assignment_gives_every_site_to_one_known_stinger() {
    let ok = resolve("[rules]\nassign = { s1 = [\"A\", \"C\"], s2 = [\"B\"] }").unwrap();
    let Assignment::Explicit(t) = ok.assignment else {
        panic!("explicit")
    };
    assert_eq!(t["s1"], ["A", "C"]);
    for (rule, words) in [
        (
            "{ s1 = [\"A\", \"B\"], s2 = [\"B\", \"C\"] }",
            "already s1's",
        ),
        ("{ s1 = [\"A\", \"B\"] }", "every site"),
        ("{ s9 = [\"A\", \"B\", \"C\"] }", "rules.assign.s9"),
        ("{ s1 = [\"A\", \"B\", \"Q\"] }", "rules.assign.s1 = Q"),
        ("\"random\"", "\"auto\""),
    ] {
        let e = resolve(&format!("[rules]\nassign = {rule}"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(words), "{rule}: {e}");
    }
}

#[test]
fn a_device_a_huge_site_list_or_too_many_robots_are_refused_naming_the_limit() {
    let e = CampaignFile::from_file(Path::new("/dev/zero")).unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
    let ids: Vec<String> = (0..=MAX_SITES).map(|i| format!("\"s{i}\"")).collect();
    let e = resolve(&format!("sites = [{}]", ids.join(","))).unwrap_err();
    assert!(
        matches!(&e, CampaignError::Invalid { field, .. } if field == "sites"),
        "{e}"
    );
    assert!(e.to_string().contains(&MAX_SITES.to_string()), "{e}");
    let ids: Vec<String> = (0..=MAX_ROBOTS_PER_ROLE)
        .map(|i| format!("\"s{i}\""))
        .collect();
    let text = format!(
        "mine = \"m.toml\"\n[robots]\nstingers = [{}]\ndeployers = [\"d1\"]",
        ids.join(",")
    );
    let e = CampaignFile::from_toml_str(&text, "c.toml")
        .unwrap()
        .resolve(Path::new("c.toml"), &mine())
        .unwrap_err();
    assert!(e.to_string().contains("robots.stingers"), "{e}");
}

#[test]
fn bad_values_name_the_field_and_range() {
    for (line, field) in [
        ("time_scale = 0", "time_scale"),
        ("time_scale = 5000", "time_scale"),
        ("site_timeout_s = -1", "site_timeout_s"),
        ("namespace = \"a/*\"", "namespace"),
    ] {
        let e = resolve(line).unwrap_err().to_string();
        assert!(e.contains(field), "{line}: {e}");
    }
    let e = resolve("[drill]\ndepth_mm = 900").unwrap_err().to_string();
    assert!(e.contains("drill.depth_mm") && e.contains("300"), "{e}");
    let c = resolve("[drill]\nholes_deg = [0, 4, -4]").unwrap();
    let rad: Vec<f64> = [0.0f64, 4.0, -4.0].iter().map(|d| d.to_radians()).collect();
    assert!(c.sites.iter().all(|s| s.holes_rad == rad), "{:?}", c.sites);
    for (bad, field) in [
        ("holes_deg = []", "drill.holes_deg"),
        ("holes_deg = [0, 0, 0, 0, 0, 0, 0, 0, 0]", "drill.holes_deg"),
        ("holes_deg = [0, 45]", "drill.holes_deg[1]"),
        ("holes_deg = [nan]", "drill.holes_deg[0]"),
    ] {
        let e = resolve(&format!("[drill]\n{bad}")).unwrap_err().to_string();
        assert!(e.contains(field), "{bad}: {e}");
    }
    let e = CampaignFile::from_toml_str("mine = \"m\"\ntypo = 1\n[robots]\n", "c.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("typo"), "{e}");
    let e = CampaignFile::from_toml_str(
        "mine = \"m\"\n[robots]\nstingers = [\"s*\"]\ndeployers = [\"d1\"]",
        "c.toml",
    )
    .unwrap()
    .resolve(Path::new("c.toml"), &mine())
    .unwrap_err()
    .to_string();
    assert!(e.contains("robots.stingers = s*"), "{e}");
    let e = CampaignFile::from_toml_str("mine = \"m\"\n[robots]\nstingers = [\"s1\"]", "c.toml")
        .unwrap()
        .resolve(Path::new("c.toml"), &mine())
        .unwrap_err()
        .to_string();
    assert!(e.contains("robots.deployers"), "{e}");
}
