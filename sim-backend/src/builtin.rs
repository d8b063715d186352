//! The built-in scenarios (also shipped as TOML files in `scenarios/`, tested to agree) and
//! [`random_scenario`] for the controller's randomized safety tests.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stinger_proto::{BodyPose, RobotSpec, Vec2};

use crate::error::ScenarioError;
use crate::placement::PlacementMode;
use crate::scenario::{
    HolderSpec, InitialJoints, PowerSpec, RockSpec, Scenario, SensorSpec, TunnelSource,
};

/// The six Koutzi mine sections shipped in `data/koutzi-sections.json`, by name.
pub const KOUTZI_SECTIONS: [&str; 6] = [
    "koutzi-x+005.5",
    "koutzi-x+023.5",
    "koutzi-x+035.5",
    "koutzi-x+050.5",
    "koutzi-x+061.0",
    "koutzi-x+008.5",
];

/// Names of the built-in shape scenarios (the Koutzi ones follow).
const SHAPES: [&str; 5] = ["paper", "rectangle", "circle", "horseshoe", "rough"];

/// Holder of the `paper` scenario: a compliant grip that gives way above 2 N.
///
/// Why: with gravity along the tunnel the body's only in-plane loads are the legs', so a grip
/// that yields lets the legs, not the holder, set the force split. The body is then (almost)
/// free: with all three tips on the rock the forces are concurrent at the body point and
/// equilibrium fixes central = 2 sin(theta) * side. The central leg passes the contact threshold
/// first and stops, the side legs push on to theirs, which leaves the central at about twice
/// theirs: the paper's 20/10/10 N and 280/140/140 N. A rigid grip held until contact would give
/// 10/10/10 N instead (each leg stops at the threshold against the holder).
pub fn paper_holder() -> HolderSpec {
    HolderSpec {
        max_force_n: 2.0,
        max_torque_nm: 1.0,
        ..HolderSpec::default()
    }
}

/// Lateral stiffness of a stuck tip in the `paper` scenario: a compliant contact, as in the
/// paper's simulation, so friction at the roof barely loads while the legs push along their axes
/// (with the default, stiffer lateral contact the hard-bracing split is about 47/26/26).
pub const PAPER_TANGENTIAL_STIFFNESS_N_PER_M: f64 =
    stinger_proto::compliance::SOFTEST_ROCK_TANGENTIAL_STIFFNESS_N_PER_M;

fn base(name: &str, source: TunnelSource, placement: BodyPose) -> Result<Scenario, ScenarioError> {
    let tunnel = source.build(&|f| Err(ScenarioError::NeedsFile(f.to_string())))?;
    let s = Scenario {
        name: name.to_string(),
        tunnel_source: source,
        tunnel,
        robot: RobotSpec::default(),
        placement,
        placement_mode: PlacementMode::Fixed,
        reach: None,
        initial: InitialJoints::default(),
        rock: RockSpec::default(),
        sensors: SensorSpec::default(),
        gravity_mps2: [0.0, -9.81],
        holder: HolderSpec::default(),
        power: PowerSpec::default(),
        seed: 1,
        faults: Vec::new(),
    };
    s.validate()?;
    Ok(s)
}

fn at(x_m: f64, y_m: f64) -> BodyPose {
    BodyPose {
        x_m,
        y_m,
        yaw_rad: 0.0,
    }
}

/// Where the floor is below `x` (ray cast down from mid-height), rounded to the millimetre.
fn floor_below(source: &TunnelSource, x: f64) -> Result<f64, ScenarioError> {
    let t = source.build(&|f| Err(ScenarioError::NeedsFile(f.to_string())))?;
    let (_, h) = t.extent_m();
    let from = Vec2::new(x, h / 2.0);
    let d = t
        .ray_to_wall(from, Vec2::new(0.0, -1.0), h)
        .ok_or_else(|| ScenarioError::BadTunnel {
            field: "points_m".into(),
            reason: format!("no floor below x = {x}"),
        })?;
    Ok(((h / 2.0 - d) * 1000.0).round() / 1000.0)
}

impl Scenario {
    /// A built-in scenario by name (see [`Scenario::builtin_names`]).
    pub fn builtin(name: &str) -> Result<Scenario, ScenarioError> {
        match name {
            "paper" => {
                // A narrow Y in a 1.4 m x 1.55 m drift: central leg on the floor, side legs at
                // about 75 deg on the roof; gravity along the tunnel. Wide enough (0.7 m half
                // width > 0.625 m shortest leg) for the side legs to swing open.
                let mut s = base(
                    "paper",
                    TunnelSource::Rectangle {
                        width_m: 1.4,
                        height_m: 1.55,
                    },
                    at(0.0, 0.75),
                )?;
                s.gravity_mps2 = [0.0, 0.0];
                s.holder = paper_holder();
                s.rock.tangential_stiffness_n_per_m = PAPER_TANGENTIAL_STIFFNESS_N_PER_M;
                Ok(s)
            }
            "rectangle" => base(
                "rectangle",
                TunnelSource::Rectangle {
                    width_m: 1.6,
                    height_m: 1.7,
                },
                at(0.0, 0.85),
            ),
            "circle" => base(
                "circle",
                TunnelSource::Circle {
                    diameter_m: 1.8,
                    segments: None,
                },
                at(0.0, 0.9),
            ),
            "horseshoe" => base(
                "horseshoe",
                TunnelSource::Horseshoe {
                    width_m: 1.6,
                    height_m: 1.8,
                },
                at(0.0, 0.9),
            ),
            "rough" => {
                let source = TunnelSource::Rough {
                    width_m: 1.7,
                    height_m: 1.8,
                    roughness_m: 0.04,
                    wall_seed: 7,
                };
                let y = floor_below(&source, 0.0)? + 0.9;
                base("rough", source, at(0.0, y))
            }
            _ if KOUTZI_SECTIONS.contains(&name) => {
                let source = TunnelSource::Koutzi {
                    section: name.to_string(),
                };
                let y = floor_below(&source, 0.0)? + 1.05;
                base(name, source, at(0.0, y))
            }
            _ => Err(ScenarioError::UnknownName {
                field: "scenario".into(),
                value: name.to_string(),
                known: Scenario::builtin_names().join(", "),
            }),
        }
    }

    /// Names of every built-in scenario.
    pub fn builtin_names() -> Vec<&'static str> {
        SHAPES
            .iter()
            .chain(KOUTZI_SECTIONS.iter())
            .copied()
            .collect()
    }
}

/// A random but sensible scenario for randomized tests: a rectangle, circle, horseshoe or rough
/// drift 1.4 to 2.0 m across and 1.5 to 2.1 m high, the body 0.8 to 1.05 m above the floor,
/// within 0.1 m of the centre line and 0.1 rad of upright, friction 0.3 to 0.9, rock stiffness
/// 0.5 to 2 MN/m, gravity real or along the tunnel. The same seed gives the same scenario.
pub fn random_scenario(seed: u64) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5717_6e72);
    loop {
        let w = rng.gen_range(1.4..2.0);
        let h = rng.gen_range(1.5..2.1);
        let source = match rng.gen_range(0..4) {
            0 => TunnelSource::Rectangle {
                width_m: w,
                height_m: h,
            },
            1 => TunnelSource::Circle {
                diameter_m: w,
                segments: None,
            },
            2 => TunnelSource::Horseshoe {
                width_m: w,
                height_m: h.max(w / 2.0 + 0.3),
            },
            _ => TunnelSource::Rough {
                width_m: w,
                height_m: h,
                roughness_m: rng.gen_range(0.0..0.05),
                wall_seed: rng.gen(),
            },
        };
        let x = rng.gen_range(-0.1..0.1);
        let Ok(floor) = floor_below(&source, x) else {
            continue;
        };
        let placement = BodyPose {
            x_m: x,
            y_m: floor + rng.gen_range(0.8..1.05),
            yaw_rad: rng.gen_range(-0.1..0.1),
        };
        let Ok(mut s) = base(&format!("random-{seed}"), source, placement) else {
            continue;
        };
        s.rock.friction_mu = rng.gen_range(0.3..0.9);
        s.rock.stiffness_n_per_m = rng.gen_range(5.0e5..2.0e6);
        if rng.gen_bool(0.5) {
            s.gravity_mps2 = [0.0, 0.0];
        }
        s.seed = seed;
        if s.validate().is_ok() {
            return s;
        }
    }
}
