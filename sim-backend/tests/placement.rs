//! `[placement]`: a fixed pose (as before) or `mode = "plan"` with an optional reach region;
//! bad input is refused naming the field.

use std::path::Path;

use stinger_sim::{load_scenario, PlacementMode, ReachRegion, Scenario, ScenarioError};

const HEAD: &str = "name = \"t\"\n[tunnel]\nshape = \"rectangle\"\nwidth_m = 1.8\nheight_m = 2.0\n";

#[test]
fn a_fixed_placement_needs_its_pose_and_a_plan_placement_does_not() {
    let fixed =
        Scenario::from_toml_str(&format!("{HEAD}[placement]\nx_m = 0.0\ny_m = 1.0\n")).unwrap();
    assert_eq!(fixed.placement_mode, PlacementMode::Fixed);
    assert_eq!(fixed.reach, None);
    let e = Scenario::from_toml_str(&format!("{HEAD}[placement]\ny_m = 1.0\n")).unwrap_err();
    assert!(e.to_string().contains("placement.x_m"), "{e}");
    let plan = Scenario::from_toml_str(&format!("{HEAD}[placement]\nmode = \"plan\"\n")).unwrap();
    assert_eq!(plan.placement_mode, PlacementMode::Plan);
    assert!(
        plan.tunnel.contains(plan.placement.position()),
        "provisional pose inside"
    );
    let e = Scenario::from_toml_str(&format!("{HEAD}[placement]\nmode = \"guess\"\n")).unwrap_err();
    assert!(e.to_string().contains("guess"), "{e}");
}

#[test]
fn a_reach_region_is_read_checked_and_written_back() {
    let text = format!(
        "{HEAD}[placement]\nmode = \"plan\"\n[placement.reach]\nx_m = [-0.1, 0.1]\ny_m = [0.8, 1.1]\nyaw_rad = [-0.05, 0.05]\n"
    );
    let s = Scenario::from_toml_str(&text).unwrap();
    let r = ReachRegion {
        x_m: [-0.1, 0.1],
        y_m: [0.8, 1.1],
        yaw_rad: [-0.05, 0.05],
    };
    assert_eq!(s.reach, Some(r));
    let middle_m = 0.5 * (0.8 + 1.1);
    assert!(
        (s.placement.y_m - middle_m).abs() < 1e-12,
        "provisional pose: the region's middle"
    );
    let again = Scenario::from_toml_str(&s.to_toml_string().unwrap()).unwrap();
    assert_eq!(again, s);
    let bad = text.replace("y_m = [0.8, 1.1]", "y_m = [1.1, 0.8]");
    match Scenario::from_toml_str(&bad).unwrap_err() {
        ScenarioError::OutOfRange { field, .. } => assert_eq!(field, "placement.reach.y_m[1]"),
        other => panic!("{other}"),
    }
    let bad = text.replace("yaw_rad = [-0.05, 0.05]", "yaw_rad = [-0.05, 9.0]");
    assert!(Scenario::from_toml_str(&bad)
        .unwrap_err()
        .to_string()
        .contains("yaw_rad"));
}

#[test]
fn placing_at_a_pose_fixes_it_and_refuses_a_pose_outside_the_tunnel() {
    let s = Scenario::from_toml_str(&format!("{HEAD}[placement]\nmode = \"plan\"\n")).unwrap();
    let mut pose = s.placement;
    pose.y_m = 1.05;
    let placed = s.placed_at(pose).unwrap();
    assert_eq!(placed.placement_mode, PlacementMode::Fixed);
    assert_eq!(placed.placement, pose);
    pose.y_m = 5.0;
    assert!(s.placed_at(pose).is_err());
}

#[test]
fn the_shipped_plan_example_loads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/koutzi-plan.toml");
    let s = load_scenario(&path).unwrap();
    assert_eq!(s.placement_mode, PlacementMode::Plan);
    assert!(s.reach.is_some());
}
