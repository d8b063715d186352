//! The schedule's rules, one case each.
use super::*;
use crate::campaign::file::{DrillSpec, RobotIds};
use std::path::PathBuf;

fn campaign(stations: &[(&str, f64)], assignment: Assignment) -> Campaign {
    Campaign {
        name: "t".into(),
        mine: PathBuf::from("m.toml"),
        namespace: "fleet".into(),
        sites: stations
            .iter()
            .map(|(id, st)| SiteRef {
                id: id.to_string(),
                station_m: *st,
                depth_m: 0.05,
                thrust_n: 300.0,
                holes_rad: Vec::new(),
            })
            .collect(),
        robots: RobotIds {
            stingers: vec!["s1".into(), "s2".into()],
            deployers: vec!["d1".into()],
            support: vec![],
            arms: Default::default(),
        },
        assignment,
        drill: DrillSpec::default(),
        time_scale: 10.0,
        site_timeout_s: 100.0,
        mine_digest: None,
        drift: None,
        reserve_zones: false,
    }
}

fn id(t: Take) -> String {
    match t {
        Take::Site(s) => s.id,
        other => panic!("no site: {other:?}"),
    }
}

#[test]
fn auto_takes_the_farthest_site_and_a_stinger_behind_a_braced_one_waits() {
    let c = campaign(
        &[
            ("near", 10.0),
            ("far", 90.0),
            ("mid", 40.0),
            ("near2", 12.0),
        ],
        Assignment::Auto,
    );
    let mut s = Schedule::new(&c, 0.0);
    assert_eq!(id(s.take("s1")), "far");
    // Busy until its site ends; the other takes the next farthest, never the same.
    assert!(matches!(s.take("s1"), Take::Wait(_)));
    assert_eq!(id(s.take("s2")), "mid");
    s.finish("far", true);
    // s1 at 90 m is behind s2 (bound for 40 m): it waits.
    let Take::Wait(why) = s.take("s1") else {
        panic!("s1 took a site behind s2")
    };
    assert_eq!(why, "s1 at 90.0 m is behind s2 braced at 40.0 m");
    s.finish("mid", true);
    assert!(matches!(s.take("s1"), Take::Wait(_)), "still behind s2");
    assert_eq!(id(s.take("s2")), "near2");
    s.finish("near2", true);
    assert_eq!(id(s.take("s2")), "near");
    s.finish("near", true);
    assert!(s.is_finished());
    assert!(matches!(s.take("s1"), Take::Done(_)));
}

#[test]
fn no_site_is_taken_past_or_beside_a_braced_stinger() {
    let c = campaign(&[("a", 20.0), ("b", 21.0), ("c", 50.0)], Assignment::Auto);
    let mut s = Schedule::new(&c, 0.0);
    // s2 already braced at 30 m (its status said so), c beyond it.
    s.set_station("s2", 30.0);
    // The farthest site, c, is past s2: s1 waits rather than shut c in.
    let Take::Wait(why) = s.take("s1") else {
        panic!("s1 took a site that shuts c in")
    };
    assert_eq!(why, "site c is past s2 at 30.0 m");
    assert_eq!(id(s.take("s2")), "c");
    s.finish("c", true);
    assert_eq!(id(s.take("s1")), "b");
    s.finish("b", true);
    // a is 1 m from s1 braced at 21 m: only s1 itself may drill it.
    let Take::Wait(why) = s.take("s2") else {
        panic!("s2 behind s1 took a site")
    };
    assert!(why.contains("behind s1"), "{why}");
    assert_eq!(id(s.take("s1")), "a");
}

#[test]
fn a_site_beside_a_braced_stinger_waits_for_it_and_nothing_nearer_is_taken() {
    let c = campaign(&[("a", 59.0), ("b", 60.0), ("c", 20.0)], Assignment::Auto);
    let mut s = Schedule::new(&c, 0.0);
    assert_eq!(id(s.take("s1")), "b");
    // a is beside s1's site: s2 waits for it rather than take c and shut a in.
    assert!(matches!(s.take("s2"), Take::Wait(_)));
    s.finish("b", true);
    assert_eq!(id(s.take("s1")), "a", "s1 drills the site beside it itself");
    assert_eq!(id(s.take("s2")), "c");
}

#[test]
fn a_stinger_behind_one_out_of_the_campaign_is_done_and_the_sites_left_orphaned() {
    let c = campaign(&[("a", 20.0), ("b", 60.0), ("c", 10.0)], Assignment::Auto);
    let mut s = Schedule::new(&c, 0.0);
    assert_eq!(id(s.take("s1")), "b");
    assert_eq!(id(s.take("s2")), "a");
    s.finish("b", true);
    s.finish("a", true);
    // s2 is lost braced at 20 m: s1 at 60 m can never come out, so c is nobody's.
    let orphans = s.retire("s2", "agent gone");
    assert_eq!(
        orphans.iter().map(|o| o.id.as_str()).collect::<Vec<_>>(),
        ["c"]
    );
    let Take::Done(why) = s.take("s1") else {
        panic!("s1 is shut in for good")
    };
    assert!(why.contains("no site left"), "{why}");
}

#[test]
fn with_two_deployers_no_stinger_is_set_down_before_one_still_placed_beyond() {
    let mut c = campaign(&[("a", 20.0), ("b", 60.0)], Assignment::Auto);
    c.robots.deployers.push("d2".into());
    let mut s = Schedule::new(&c, 0.0);
    assert_eq!(id(s.take("s1")), "b");
    let Take::Wait(why) = s.take("s2") else {
        panic!("s2 set down before s1 is placed")
    };
    assert!(why.contains("waits for s1"), "{why}");
    s.finish("b", true);
    assert_eq!(id(s.take("s2")), "a");
}

#[test]
fn explicit_keeps_each_stingers_own_order() {
    let mut table = BTreeMap::new();
    table.insert("s1".to_string(), vec!["c".to_string(), "a".to_string()]);
    table.insert("s2".to_string(), vec!["b".to_string()]);
    let c = campaign(
        &[("a", 0.0), ("b", 5.0), ("c", 9.0)],
        Assignment::Explicit(table),
    );
    let mut s = Schedule::new(&c, 0.0);
    assert_eq!(id(s.take("s1")), "c");
    assert_eq!(id(s.take("s2")), "b");
    s.finish("b", true);
    assert!(matches!(s.take("s2"), Take::Done(_)), "s2 has nothing else");
    s.finish("c", true);
    assert_eq!(id(s.take("s1")), "a");
}

#[test]
fn a_retired_stinger_leaves_its_explicit_sites_orphaned_and_auto_sites_to_others() {
    let mut table = BTreeMap::new();
    table.insert("s1".to_string(), vec!["a".to_string(), "c".to_string()]);
    table.insert("s2".to_string(), vec!["b".to_string()]);
    let c = campaign(
        &[("a", 0.0), ("b", 5.0), ("c", 9.0)],
        Assignment::Explicit(table),
    );
    let mut s = Schedule::new(&c, 0.0);
    assert_eq!(id(s.take("s1")), "a");
    s.finish("a", false);
    let orphans = s.retire("s1", "agent gone");
    assert_eq!(orphans.len(), 1);
    assert_eq!(orphans[0].id, "c");
    assert_eq!(s.out_reason("s1"), Some("agent gone"));
    assert!(matches!(s.take("s1"), Take::Done(_)));

    let c = campaign(&[("a", 0.0), ("b", 5.0), ("c", 9.0)], Assignment::Auto);
    let mut s = Schedule::new(&c, 0.0);
    assert_eq!(id(s.take("s1")), "c");
    s.finish("c", false);
    assert!(s.retire("s1", "fault").is_empty());
    assert_eq!(id(s.take("s2")), "b");
    // The last Stinger out: nobody can drill what is left.
    let orphans = s.retire("s2", "fault");
    assert_eq!(
        orphans.iter().map(|o| o.id.as_str()).collect::<Vec<_>>(),
        ["a"]
    );
}
