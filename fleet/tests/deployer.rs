//! The deployment robot's model: a whole placement and hand-over, the lift check, a refused
//! site, refusals that change nothing, and that it never lets go before the brace is verified.

use proptest::prelude::*;
use stinger_fleet::deployer::{
    Action, ActionResult, Deployer, DeployerCommand, DeployerConfig, GotoArgs, GripArgs, PlaceArgs,
    StingerSaid, StingerView,
};
use stinger_fleet::mine::{koutzi_sample, Mine};
use stinger_fleet::robot::{RobotEvent, RobotOutcome};
use stinger_proto::fleet::{SimGrip, SimGripReport};
use stinger_proto::mission::{CancelArgs, GoalId, Phase};
use stinger_proto::wire::{GoalState, RejectCode};

const DT: f64 = 0.1;

fn view(phase: Phase, force: f64, spinning: bool) -> StingerView {
    StingerView {
        stinger: "s1".into(),
        phase,
        max_leg_force_n: force,
        drill_spinning: spinning,
        station_m: None,
        held_by: None,
    }
}

/// The Stinger's world and interface as the robot's actions reach them: the grip carries what
/// it is asked, places and holder reports succeed. Records what it was asked.
#[derive(Default)]
struct World {
    grips: Vec<SimGrip>,
    holder: Vec<f64>,
    placed: Vec<f64>,
}

impl World {
    /// Answers until the robot asks nothing more (an answer may lead to the next action).
    fn answer(&mut self, d: &mut Deployer) {
        loop {
            let actions = d.take_actions();
            if actions.is_empty() {
                return;
            }
            self.answer_each(d, actions);
        }
    }

    fn answer_each(&mut self, d: &mut Deployer, actions: Vec<Action>) {
        for a in actions {
            match a {
                Action::Follow { .. } => {}
                Action::SimPlace { token, place, .. } => {
                    self.placed.push(place.station_m);
                    d.done(token, ActionResult::Done);
                }
                Action::SimGrip { token, grip, .. } => {
                    self.grips.push(grip);
                    let load_fraction = match grip {
                        SimGrip::Grip => 1.0,
                        SimGrip::Ease { load_fraction } => load_fraction,
                        SimGrip::Release => 0.0,
                        SimGrip::Report => 1.0,
                    };
                    d.done(
                        token,
                        ActionResult::Grip(SimGripReport {
                            load_fraction,
                            moved_m: 0.0005,
                        }),
                    );
                }
                Action::Holder { token, args, .. } => {
                    self.holder.push(args.load_fraction);
                    d.done(token, ActionResult::Done);
                }
            }
        }
    }
}

/// Steps until goal `g` ends (at most `max_s` of model time), answering actions.
fn run_goal(d: &mut Deployer, w: &mut World, g: GoalId, max_s: f64) -> RobotOutcome {
    let mut t = 0.0;
    loop {
        w.answer(d);
        let s = d.status();
        if let Some(goal) = s
            .goal
            .clone()
            .filter(|x| x.goal_id == g && x.state != GoalState::Active)
        {
            return goal.outcome.expect("a final goal has an outcome");
        }
        assert!(t < max_s, "goal {g} still running after {max_s} s: {s:?}");
        d.step(DT);
        t += DT;
    }
}

fn kinds(d: &mut Deployer) -> Vec<RobotEvent> {
    d.take_events().into_iter().map(|e| e.event).collect()
}

/// A deployer that gripped and lifted s1 at the depot.
/// The sample mine with a drift 5 m wide at 68 m (site `wide`), which no brace spans.
fn mine_with_a_wide_drift() -> Mine {
    let mut text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/mines/koutzi-sample.toml"
    ))
    .unwrap();
    text.push_str(
        "\n[[sections]]\nstation_m = 68.0\nname = \"wide\"\n\
         points_m = [[-2.5, 0.0], [2.5, 0.0], [2.5, 2.5], [-2.5, 2.5]]\n\
         [[sites]]\nid = \"wide\"\nstation_m = 68.0\n",
    );
    Mine::from_toml_str(&text, &|_| unreachable!()).unwrap()
}

fn carrying() -> (Deployer, World) {
    let mut d = Deployer::new("d1", DeployerConfig::default(), mine_with_a_wide_drift());
    let mut w = World::default();
    let stowed = view(Phase::Stowed, 0.0, false);
    let g = d
        .command(
            DeployerCommand::Grip(GripArgs {
                stinger: "s1".into(),
            }),
            Some(&stowed),
            None,
        )
        .unwrap()
        .unwrap();
    assert!(matches!(
        run_goal(&mut d, &mut w, g, 30.0),
        RobotOutcome::Succeeded { .. }
    ));
    let g = d
        .command(DeployerCommand::Lift, Some(&stowed), None)
        .unwrap()
        .unwrap();
    assert!(matches!(
        run_goal(&mut d, &mut w, g, 30.0),
        RobotOutcome::Succeeded { .. }
    ));
    assert!(d.holding().unwrap().lifted);
    (d, w)
}

#[test]
fn places_a_stinger_with_the_plan_then_eases_only_when_asked_and_lets_go_on_verified() {
    let (mut d, mut w) = carrying();
    let events = kinds(&mut d);
    assert!(matches!(events[0], RobotEvent::Started { .. }));
    assert!(events
        .iter()
        .any(|e| matches!(e, RobotEvent::Gripped { station_m, .. } if *station_m == 0.0)));
    assert!(events
        .iter()
        .any(|e| matches!(e, RobotEvent::Lifted { .. })));
    assert_eq!(w.holder, vec![1.0], "gripped and said so");
    let battery_before = d.status().battery_wh;

    let g = d
        .command(DeployerCommand::Place(PlaceArgs::at("x061")), None, None)
        .unwrap()
        .unwrap();
    let RobotOutcome::Succeeded { plan: Some(plan) } = run_goal(&mut d, &mut w, g, 400.0) else {
        panic!("x061 is braced by the planner");
    };
    assert_eq!(plan.station_m, 61.0);
    assert_eq!(plan.section, "koutzi-x+061.0");
    assert!(plan.thrust_capacity_n >= 300.0, "{plan:?}");
    assert_eq!(w.placed, vec![61.0]);
    assert_eq!(
        w.holder,
        vec![1.0, 1.0],
        "full load reported with the station after placing"
    );
    let s = d.status();
    assert_eq!(s.station_m, 61.0);
    assert_eq!(s.state, "holding");
    assert_eq!(s.plan.as_ref(), Some(&plan));
    let h = s.holding.unwrap();
    assert!(!h.lifted && h.load_fraction == 1.0 && h.station_m == 61.0);
    // 61 m at 0.5 Wh a metre, and a little for holding.
    let used = battery_before - s.battery_wh;
    assert!((30.5..32.0).contains(&used), "{used} Wh");
    let events = kinds(&mut d);
    let arrived = events
        .iter()
        .position(|e| matches!(e, RobotEvent::Arrived { station_m } if *station_m == 61.0));
    let placed = events
        .iter()
        .position(|e| matches!(e, RobotEvent::Placed { .. }));
    assert!(arrived.is_some() && placed > arrived, "{events:?}");

    // The hand-over: it eases to exactly what the Stinger asks, in order, and reports each.
    for f in [0.75, 0.5, 0.25, 0.0] {
        d.stinger_said(StingerSaid::HolderRequested {
            stinger: "s1".into(),
            load_fraction: f,
        });
        w.answer(&mut d);
        d.step(DT);
    }
    assert_eq!(&w.holder[2..], &[0.75, 0.5, 0.25, 0.0]);
    assert!(
        d.holding().is_some(),
        "at load 0 it still has not let go: no brace_verified yet"
    );
    let eased: Vec<f64> = kinds(&mut d)
        .into_iter()
        .filter_map(|e| match e {
            RobotEvent::Eased { load_fraction, .. } => Some(load_fraction),
            _ => None,
        })
        .collect();
    assert_eq!(eased, vec![0.75, 0.5, 0.25, 0.0]);
    // Another Stinger's words change nothing.
    d.stinger_said(StingerSaid::BraceVerified {
        stinger: "s2".into(),
    });
    assert!(d.holding().is_some());
    d.stinger_said(StingerSaid::BraceVerified {
        stinger: "s1".into(),
    });
    assert!(d.holding().is_none());
    assert_eq!(d.status().state, "idle");
    assert!(kinds(&mut d)
        .iter()
        .any(|e| matches!(e, RobotEvent::LetGo { station_m, .. } if *station_m == 61.0)));
    // Free again: it may drive away while s1 drills.
    let g = d
        .command(
            DeployerCommand::Goto(GotoArgs { station_m: 50.0 }),
            None,
            None,
        )
        .unwrap()
        .unwrap();
    assert!(matches!(
        run_goal(&mut d, &mut w, g, 60.0),
        RobotOutcome::Succeeded { .. }
    ));
}

#[test]
fn lift_is_refused_while_a_leg_is_out_or_loaded_or_the_bit_turns() {
    let (mut d, mut w) = carrying();
    let g = d
        .command(DeployerCommand::Place(PlaceArgs::at("x061")), None, None)
        .unwrap()
        .unwrap();
    run_goal(&mut d, &mut w, g, 400.0);
    let before = d.status();
    kinds(&mut d);
    for (v, why) in [
        (view(Phase::Braced, 280.0, false), "braced"),
        (view(Phase::Drilling, 400.0, true), "drilling"),
        (view(Phase::Stowed, 35.0, false), "leg loaded"),
        (view(Phase::Stowed, 0.0, true), "spinning"),
    ] {
        let e = d
            .command(DeployerCommand::Lift, Some(&v), None)
            .unwrap_err();
        assert_eq!(e.code, RejectCode::StingerLoaded, "{e}");
        assert!(e.reason.contains(why), "{e}");
        assert_eq!(d.status(), before, "a refusal changes nothing");
    }
    // Without a fresh status it cannot tell: refused too.
    let e = d.command(DeployerCommand::Lift, None, None).unwrap_err();
    assert_eq!(e.code, RejectCode::Unavailable);
    assert!(kinds(&mut d).is_empty(), "no event for a refused command");
    // Holding s1 in place it may not drive off with it.
    let e = d
        .command(
            DeployerCommand::Goto(GotoArgs { station_m: 1.0 }),
            None,
            None,
        )
        .unwrap_err();
    assert_eq!(e.code, RejectCode::WrongPhase);
    assert!(
        e.reason.contains("holding") && e.reason.contains("lift it first"),
        "{e}"
    );
    // Stowed and still: lifted.
    let g = d
        .command(
            DeployerCommand::Lift,
            Some(&view(Phase::Stowed, 0.0, false)),
            None,
        )
        .unwrap()
        .unwrap();
    assert!(matches!(
        run_goal(&mut d, &mut w, g, 30.0),
        RobotOutcome::Succeeded { .. }
    ));
}

#[test]
fn a_site_the_planner_refuses_fails_with_its_reason_and_the_stinger_stays_on_board() {
    let (mut d, mut w) = carrying();
    kinds(&mut d);
    let g = d
        .command(DeployerCommand::Place(PlaceArgs::at("wide")), None, None)
        .unwrap()
        .unwrap();
    let out = run_goal(&mut d, &mut w, g, 400.0);
    let RobotOutcome::Failed {
        reason,
        plan_refused: Some(why),
    } = out
    else {
        panic!("refused: {out:?}");
    };
    assert!(
        reason.contains("wide") && reason.contains(&why.to_string()),
        "{reason}"
    );
    assert!(w.placed.is_empty(), "nothing placed in the world");
    assert!(d.holding().unwrap().lifted, "still carried");
    assert!(kinds(&mut d)
        .iter()
        .any(|e| matches!(e, RobotEvent::PlanRefused { site, .. } if site == "wide")));
}

#[test]
fn the_planner_judges_the_hole_place_asks_for() {
    // Before, `place` carried only the site, and the deployer planned the mine's own hole
    // (0.10 m) whatever the campaign drilled. Now the plan is for the hole asked: its gap to the
    // rock plus that hole fits the drill's stroke, and a hole beyond it is refused naming it.
    let spec = stinger_proto::RobotSpec::default();
    for depth_m in [0.03, 0.3] {
        let (mut d, mut w) = carrying();
        // A pattern: the up axis, and a hole past the drill's 30 deg alignment range.
        let asked = PlaceArgs {
            depth_m: Some(depth_m),
            thrust_n: Some(300.0),
            holes_rad: vec![0.0, 0.6],
            ..PlaceArgs::at("x005-high-roof")
        };
        let g = d
            .command(DeployerCommand::Place(asked), None, None)
            .unwrap()
            .unwrap();
        match run_goal(&mut d, &mut w, g, 400.0) {
            RobotOutcome::Succeeded { plan: Some(p) } => {
                assert_eq!(
                    (p.depth_m, p.thrust_n),
                    (depth_m, 300.0),
                    "the plan is for the hole asked"
                );
                let mine = mine_with_a_wide_drift();
                let mut site = mine.site("x005-high-roof").unwrap().clone();
                site.depth_m = depth_m;
                let plan = mine.plan_site(&site, &spec).unwrap();
                let stinger_plan::PlanOutcome::Feasible(f) = plan else {
                    panic!("placed where the planner refuses {depth_m} m");
                };
                assert!(f.plan.drill.gap_m + depth_m <= spec.drill.stroke_m, "{f:?}");
                // Each hole judged from the brace: the up axis has the plan's own capacity.
                let [up, far] = &p.holes[..] else {
                    panic!("{:?}", p.holes)
                };
                let cap = up
                    .thrust_capacity_n
                    .expect("the up axis is the plan's hole");
                assert!((cap / p.thrust_capacity_n - 1.0).abs() < 0.02, "{up:?}");
                let why = far.refused.as_deref().unwrap_or_default();
                assert!(
                    far.thrust_capacity_n.is_none() && why.contains("align_rad"),
                    "{far:?}"
                );
            }
            RobotOutcome::Failed {
                reason,
                plan_refused: Some(_),
            } => {
                assert!(reason.contains(&format!("{depth_m:.2} m hole")), "{reason}");
            }
            other => panic!("{depth_m} m: {other:?}"),
        }
    }
}

#[test]
fn a_deployer_says_which_mine_it_plans_in() {
    let mine = koutzi_sample().unwrap();
    let d = Deployer::new("d1", DeployerConfig::default(), mine.clone());
    assert_eq!(d.status().mine_digest, mine.digest());
    assert_eq!(mine.digest(), koutzi_sample().unwrap().digest(), "stable");
    let mut other = mine.clone();
    other.sites[0].depth_m += 0.01;
    assert_ne!(
        other.digest(),
        mine.digest(),
        "another hole is another mine"
    );
}

#[test]
fn bad_commands_are_refused_by_name_and_change_nothing() {
    let mut d = Deployer::new("d1", DeployerConfig::default(), koutzi_sample().unwrap());
    kinds(&mut d);
    let before = d.status();
    let stowed = view(Phase::Stowed, 0.0, false);
    let held_by_d2 = StingerView {
        held_by: Some("d2".into()),
        ..view(Phase::Braced, 200.0, false)
    };
    let cases: Vec<(DeployerCommand, Option<&StingerView>, RejectCode, &str)> = vec![
        (
            DeployerCommand::Grip(GripArgs {
                stinger: "s1".into(),
            }),
            Some(&held_by_d2),
            RejectCode::HeldByOther,
            "s1 is held by d2",
        ),
        (
            DeployerCommand::Goto(GotoArgs { station_m: -1.0 }),
            None,
            RejectCode::OutOfRange,
            "station_m = -1",
        ),
        (
            DeployerCommand::Goto(GotoArgs {
                station_m: f64::NAN,
            }),
            None,
            RejectCode::OutOfRange,
            "[0, 70]",
        ),
        (
            DeployerCommand::Place(PlaceArgs::at("nowhere")),
            None,
            RejectCode::OutOfRange,
            "x061",
        ),
        (
            DeployerCommand::Place(PlaceArgs::at("x061")),
            None,
            RejectCode::WrongPhase,
            "carries no Stinger",
        ),
        (
            DeployerCommand::Lift,
            Some(&stowed),
            RejectCode::WrongPhase,
            "arm is empty",
        ),
        (
            DeployerCommand::Grip(GripArgs {
                stinger: "s1".into(),
            }),
            None,
            RejectCode::Unavailable,
            "s1",
        ),
        (
            DeployerCommand::Grip(GripArgs {
                stinger: "s*".into(),
            }),
            None,
            RejectCode::OutOfRange,
            "stinger",
        ),
        (
            DeployerCommand::Reset,
            None,
            RejectCode::WrongPhase,
            "valid in e_stop",
        ),
        (
            DeployerCommand::Cancel(CancelArgs { goal_id: GoalId(9) }),
            None,
            RejectCode::UnknownGoal,
            "goal-9",
        ),
    ];
    for (c, v, code, text) in cases {
        let e = d.command(c.clone(), v, None).unwrap_err();
        assert_eq!(e.code, code, "{c:?}: {e}");
        assert!(e.reason.contains(text), "{c:?}: {e}");
        assert_eq!(d.status(), before, "{c:?} changed the state");
    }
    assert!(kinds(&mut d).is_empty());
    // A goal while another runs: wrong_phase naming the running one.
    let g = d
        .command(
            DeployerCommand::Goto(GotoArgs { station_m: 30.0 }),
            None,
            None,
        )
        .unwrap()
        .unwrap();
    d.step(1.0);
    let e = d
        .command(
            DeployerCommand::Goto(GotoArgs { station_m: 10.0 }),
            None,
            None,
        )
        .unwrap_err();
    assert_eq!(e.code, RejectCode::WrongPhase);
    assert!(
        e.reason.contains("driving") && e.reason.contains(&g.to_string()),
        "{e}"
    );
}

#[test]
fn estop_stops_and_freezes_the_grip_until_reset() {
    let (mut d, mut w) = carrying();
    let g = d
        .command(DeployerCommand::Place(PlaceArgs::at("x061")), None, None)
        .unwrap()
        .unwrap();
    for _ in 0..50 {
        w.answer(&mut d);
        d.step(DT);
    }
    let at = d.status().station_m;
    assert!(at > 0.5 && at < 61.0, "{at}");
    d.command(DeployerCommand::Estop, None, None).unwrap();
    let s = d.status();
    assert_eq!(s.state, "e_stop");
    let goal = s.goal.unwrap();
    assert_eq!((goal.goal_id, goal.state), (g, GoalState::Cancelled));
    for _ in 0..20 {
        d.step(DT);
    }
    assert_eq!(d.status().station_m, at, "nothing moves while e-stopped");
    let e = d
        .command(
            DeployerCommand::Goto(GotoArgs { station_m: 5.0 }),
            None,
            None,
        )
        .unwrap_err();
    assert!(e.reason.contains("reset first"), "{e}");
    d.command(DeployerCommand::Reset, None, None).unwrap();
    assert_eq!(d.status().state, "idle");
}

#[test]
fn a_refused_hand_over_grips_again_and_keeps_holding() {
    let (mut d, mut w) = carrying();
    let g = d
        .command(DeployerCommand::Place(PlaceArgs::at("x061")), None, None)
        .unwrap()
        .unwrap();
    run_goal(&mut d, &mut w, g, 400.0);
    for f in [0.75, 1.0] {
        d.stinger_said(StingerSaid::HolderRequested {
            stinger: "s1".into(),
            load_fraction: f,
        });
        w.answer(&mut d);
    }
    assert_eq!(w.grips.last(), Some(&SimGrip::Grip));
    assert_eq!(w.holder.last(), Some(&1.0));
    let h = d.holding().unwrap();
    assert_eq!(h.load_fraction, 1.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Whatever a Stinger asks, in whatever order, the deployer holds it until
    /// `brace_verified`, never reports a share it was not asked for, and lift stays refused
    /// while the Stinger is not stowed.
    #[test]
    fn never_lets_go_before_the_brace_is_verified(
        asks in proptest::collection::vec(0.0f64..=1.0, 0..12),
        steps in proptest::collection::vec(0.0f64..2.0, 0..12),
        verify_at in proptest::option::of(0usize..12),
    ) {
        let (mut d, mut w) = carrying();
        let g = d
            .command(DeployerCommand::Place(PlaceArgs::at("x061")), None, None)
            .unwrap()
            .unwrap();
        run_goal(&mut d, &mut w, g, 400.0);
        let reported_before = w.holder.len();
        let mut verified = false;
        for (i, f) in asks.iter().enumerate() {
            if verify_at == Some(i) {
                d.stinger_said(StingerSaid::BraceVerified { stinger: "s1".into() });
                verified = true;
            }
            d.stinger_said(StingerSaid::HolderRequested { stinger: "s1".into(), load_fraction: *f });
            w.answer(&mut d);
            d.step(steps.get(i).copied().unwrap_or(0.1));
            prop_assert_eq!(d.holding().is_some(), !verified);
            if !verified {
                let e = d.command(DeployerCommand::Lift, Some(&view(Phase::Braced, 280.0, false)), None);
                prop_assert_eq!(e.unwrap_err().code, RejectCode::StingerLoaded);
            }
        }
        // Every report after placing was one of the shares asked (or 0 on verification).
        for r in &w.holder[reported_before..] {
            prop_assert!(asks.iter().any(|a| (a - r).abs() < 1e-12) || *r == 0.0, "{}", r);
        }
    }
}
