//! Issue 19's release fault, in process: a section planned with the deployer's arm as the
//! campaign plans it (`Mine::plan_site_with`: its gravity, friction, depth and thrust), the
//! Stinger placed there in its world (`SimWorld::place`), braced and handed over to a deployer
//! that acts on each request a little late (as over the network), a 100 mm hole drilled at the
//! campaign's thrust, then gripped and released. The campaign's `koutzi-x+050.5` site ended so
//! ("release: failed (bit force sensor out of range during releasing)", booked to the next site
//! of that Stinger): the drill's line passed 1.7 mm from a rock spike, and as the legs let go
//! the deployer's repeated grip re-anchored where the body hung, so the body sank its sag twice
//! and the spike crossed the line, pressing the retracted bit with 4 kN. Now the planner keeps
//! the drill's line `drill_clearance_m` from other rock and a repeated grip keeps its anchor.

use stinger_control::remote_holder::RemoteHolder;
use stinger_control::runner::{Outcome, RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::sim_world::SimWorld;
use stinger_control::{Backend, Controller, ControllerConfig};
use stinger_plan::sections::{generate, Family};
use stinger_plan::{DeployerArm, PlanOutcome, PlanRequest, Section};
use stinger_proto::fleet::{SimGrip, SimPlace};
use stinger_proto::mission::{BraceArgs, Command, DrillArgs, Phase, Verb};
use stinger_proto::{HolderReport, RobotSpec, Vec2};
use stinger_sim::Scenario;

type Held = RemoteHolder<SimBackend>;

/// The campaign's hole: 100 mm at 300 N (`[drill]` defaults), in a mine's default gravity and
/// friction.
const DEPTH_M: f64 = 0.1;
const THRUST_N: f64 = 300.0;
const GRAVITY_MPS2: [f64; 2] = [0.0, -9.81];
const MU: f64 = 0.6;
/// How late the deployer acts on a request and reports after acting: a few tens of ms of
/// network at the campaigns' time scale 40.
const LAG_S: f64 = 0.5;

/// The deployment robot as the campaign has it (`stinger_fleet::deployer`): each new request
/// of the Stinger is carried out in the world `LAG_S` after it was made (`grip` for a full
/// grip, else `ease`), and what the grip then carries is reported `LAG_S` later.
#[derive(Default)]
struct Deployer {
    seen: Option<f64>,
    grip_at: Option<(f64, f64)>,
    report_at: Option<f64>,
}

impl Deployer {
    fn step(&mut self, runner: &mut Runner<Held>) {
        let t = runner.time_s();
        let asked = runner.controller().holder_request();
        if asked != self.seen {
            self.seen = asked;
            self.grip_at = asked.map(|a| (t + LAG_S, a));
        }
        if let Some((_, a)) = self.grip_at.filter(|(at, _)| t >= *at) {
            self.grip_at = None;
            let grip = if a >= 1.0 {
                SimGrip::Grip
            } else {
                SimGrip::Ease { load_fraction: a }
            };
            world(runner).grip(grip).unwrap();
            self.report_at = Some(t + LAG_S);
        }
        if self.report_at.is_some_and(|at| t >= at) {
            self.report_at = None;
            report(runner);
        }
    }
}

fn world(runner: &mut Runner<Held>) -> &mut dyn SimWorld {
    runner.backend_mut().sim_world().unwrap()
}

/// The grip's report to the Stinger (`cmd/holder`).
fn report(runner: &mut Runner<Held>) {
    let r = world(runner).grip(SimGrip::Report).unwrap();
    runner.backend_mut().take_holder_report(HolderReport {
        load_fraction: r.load_fraction,
        moved_m: r.moved_m,
    });
}

/// What went wrong at a site, if anything, and the largest true bit force while releasing.
#[derive(Debug, Default)]
struct Visit {
    fault: Option<String>,
    release_bit_n: f64,
    release_phase: Option<Phase>,
}

/// Plans `points` with the default arm, places a fresh Stinger there, braces, drills and
/// releases it.
fn drill_and_release(name: &str, points: &[[f64; 2]]) -> Visit {
    let spec = RobotSpec::default();
    let mut req = PlanRequest::new(spec.clone(), Section::from_pairs(points).unwrap());
    req.gravity_mps2 = Vec2::new(GRAVITY_MPS2[0], GRAVITY_MPS2[1]);
    req.mu = MU;
    req.depth_m = DEPTH_M;
    req.thrust_n = THRUST_N;
    req.set_arm(DeployerArm::default());
    let plan = match stinger_plan::plan(&req).unwrap() {
        PlanOutcome::Feasible(f) => f.plan,
        PlanOutcome::Infeasible(i) => panic!("{name}: the campaign braced it: {}", i.message),
    };
    // The agent's world (`--scenario rectangle --holder remote`), placed at the site.
    let scenario = Scenario::builtin("rectangle").unwrap();
    let backend = RemoteHolder::new(SimBackend::new(&scenario, 1e-3).unwrap());
    let mut controller = Controller::new(ControllerConfig::default(), spec).unwrap();
    controller.set_holder_required(true);
    let options = RunOptions {
        max_time_s: 3000.0,
        sample_every: 0,
        ..Default::default()
    };
    let mut runner = Runner::new(backend, controller, vec![], options).unwrap();
    world(&mut runner)
        .place(&SimPlace {
            section_m: points.to_vec(),
            pose: plan.pose,
            gravity_mps2: GRAVITY_MPS2,
            friction_mu: MU,
            station_m: 20.0,
        })
        .unwrap();
    report(&mut runner);
    runner.step();
    let mut deployer = Deployer::default();
    let mut visit = Visit::default();
    let commands = [
        Command::Brace(BraceArgs {
            side_angle_target_rad: Some(plan.side_angles_rad),
            thrust_capacity_n: Some(plan.thrust_capacity_n),
        }),
        Command::Drill(DrillArgs {
            depth_m: DEPTH_M,
            thrust_n: THRUST_N.min(plan.thrust_capacity_n),
            align_rad: None,
        }),
        Command::Release,
    ];
    for command in commands {
        let verb = command.verb();
        if verb == Verb::Release {
            // The deployer's `grip` of the braced Stinger: the world's grip where it stands.
            world(&mut runner).grip(SimGrip::Grip).unwrap();
            report(&mut runner);
            runner.step();
        }
        runner.command(command).unwrap();
        loop {
            let ended = runner.step().cloned();
            deployer.step(&mut runner);
            let phase = runner.controller().phase();
            if verb == Verb::Release {
                let bit_n = runner.backend().inner().simulator().truth().bit_force_n;
                visit.release_bit_n = visit.release_bit_n.max(bit_n);
                visit.release_phase = Some(phase);
            }
            if let Some(Outcome::Fault { text, .. }) = ended {
                visit.fault = Some(format!("{verb} at {:.1} s: {text}", runner.time_s()));
                return visit;
            }
            if phase.is_at_rest() && runner.controller().status().goal.is_none() {
                break;
            }
            assert!(runner.time_s() < 3000.0, "{name}: {verb} never ended");
        }
    }
    visit
}

fn assert_released_clear(name: &str, points: &[[f64; 2]]) {
    let v = drill_and_release(name, points);
    eprintln!("{name}: {v:?}");
    assert_eq!(v.fault, None, "{name}");
    assert_eq!(v.release_phase, Some(Phase::Stowed), "{name}");
    // The retracted bit stays clear of the rock while the legs let go: no load on it at all.
    assert_eq!(
        v.release_bit_n, 0.0,
        "{name}: the bit touched rock while releasing"
    );
}

#[test]
fn koutzi_050_5_is_released_after_a_100_mm_hole_with_the_bit_clear_of_the_rock() {
    let points = stinger_sim::shapes::from_sections_json(
        stinger_sim::shapes::KOUTZI_JSON,
        Some("koutzi-x+050.5"),
    )
    .unwrap()
    .points_m()
    .to_vec();
    assert_released_clear("koutzi-x+050.5", &points);
}

#[test]
fn sloped_201_is_released_after_a_100_mm_hole_with_the_bit_clear_of_the_rock() {
    let points: Vec<[f64; 2]> = generate(Family::Sloped, 201)
        .iter()
        .map(|p| [p.x, p.y])
        .collect();
    assert_released_clear("Sloped-201", &points);
}
