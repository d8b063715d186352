//! Scenario files: the shipped TOML files agree with the built-ins, files load, bad input is
//! refused with the field named, and the drill reaches the rock where it should.

use std::path::{Path, PathBuf};
use stinger_proto::Vec2;
use stinger_sim::{load_scenario, Scenario, ScenarioError, Simulator};

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

#[test]
fn every_builtin_has_a_toml_file_with_the_same_content() {
    for name in Scenario::builtin_names() {
        let path = scenarios_dir().join(format!("{name}.toml"));
        let from_file = load_scenario(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let builtin = Scenario::builtin(name).unwrap();
        assert_eq!(from_file, builtin, "{name}");
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(Scenario::from_toml_str(&text).unwrap(), builtin, "{name}");
    }
}

#[test]
fn a_scenario_round_trips_through_toml() {
    for name in ["paper", "rough", "koutzi-x+035.5"] {
        let s = Scenario::builtin(name).unwrap();
        let back = Scenario::from_toml_str(&s.to_toml_string().unwrap()).unwrap();
        assert_eq!(back, s, "{name}");
    }
}

#[test]
fn a_tunnel_file_is_read_relative_to_the_scenario() {
    let s = load_scenario(&scenarios_dir().join("koutzi-from-file.toml")).unwrap();
    assert_eq!(
        s.tunnel,
        Scenario::builtin("koutzi-x+023.5").unwrap().tunnel
    );
    let text = std::fs::read_to_string(scenarios_dir().join("koutzi-from-file.toml")).unwrap();
    let e = Scenario::from_toml_str(&text).unwrap_err();
    assert!(matches!(e, ScenarioError::NeedsFile(_)), "{e}");
    let e = load_scenario(Path::new("/nonexistent/scenario.toml")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/scenario.toml"), "{e}");
}

#[test]
fn bad_scenarios_are_refused_naming_the_field() {
    let paper = std::fs::read_to_string(scenarios_dir().join("paper.toml")).unwrap();
    let cases = [
        ("[rock]\nfriction_mu = -1.0\n", "rock.friction_mu"),
        ("[sensors]\nforce_noise_n = nan\n", "sensors.force_noise_n"),
        ("[robot.legs]\nmax_length_m = 0.1\n", "legs.max_length_m"),
        ("[holder]\nrelease_at_s = -3.0\n", "holder.release_at_s"),
    ];
    for (extra, field) in cases {
        let text = paper.replace("[holder]\nmax_force_n = 2.0\nmax_torque_nm = 1.0\n", "");
        let text = text.replace("[rock]\ntangential_stiffness_n_per_m = 2.0e4\n", "");
        let e = Scenario::from_toml_str(&format!("{text}\n{extra}")).unwrap_err();
        assert!(e.to_string().contains(field), "{field}: {e}");
    }
    let e = Scenario::from_toml_str(&format!("{paper}\nbogus = 1\n")).unwrap_err();
    assert!(e.to_string().contains("bogus"), "{e}");
    let outside = paper.replace("y_m = 0.75", "y_m = 5.0");
    let e = Scenario::from_toml_str(&outside).unwrap_err();
    assert!(e.to_string().contains("placement"), "{e}");
    let no_trigger =
        format!("{paper}\n[[faults]]\nfault = {{ kind = \"actuator_stall\", leg = \"left\" }}\n");
    let e = Scenario::from_toml_str(&no_trigger).unwrap_err();
    assert!(e.to_string().contains("faults[0]"), "{e}");
    let e = Scenario::builtin("nowhere").unwrap_err();
    assert!(e.to_string().contains("koutzi-x+061.0"), "{e}");
}

#[test]
fn bad_step_input_changes_nothing() {
    let mut sim = Simulator::new(&Scenario::builtin("paper").unwrap()).unwrap();
    let before = *sim.truth();
    let sp = stinger_proto::Setpoints {
        leg_velocity_mps: [f64::NAN, 0.0, 0.0],
        ..stinger_proto::Setpoints::STOP
    };
    assert!(sim.try_step(&sp, 1e-3).is_err());
    let e = sim
        .try_step(&stinger_proto::Setpoints::STOP, 0.5)
        .unwrap_err();
    assert!(e.to_string().contains("dt_s"), "{e}");
    let f = sim.step(&stinger_proto::Setpoints::STOP, -1.0);
    assert_eq!(f.time_s, 0.0);
    assert_eq!(*sim.truth(), before);
}

/// Straight up from the placement, the roof is within the drill's reach in the paper and shape
/// scenarios (and at least beyond the retracted bit).
#[test]
fn the_drill_reaches_the_roof_in_the_paper_and_shape_scenarios() {
    for name in ["paper", "rectangle", "circle", "horseshoe", "rough"] {
        let s = Scenario::builtin(name).unwrap();
        let d = &s.robot.drill;
        let roof = s
            .tunnel
            .ray_to_wall(s.placement.position(), Vec2::new(0.0, 1.0), 10.0)
            .unwrap();
        assert!(
            roof > d.base_reach_m + 0.05 && roof < d.base_reach_m + d.stroke_m - 0.05,
            "{name}: roof {roof} m"
        );
    }
}
