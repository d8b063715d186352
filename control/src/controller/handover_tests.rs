//! The hand-over on the toy plant: checked easing steps, refusals that ask the holder to grip
//! again, a holder that never answers, and release that grips first.

use stinger_proto::mission::{
    BraceArgs, Command, DrillArgs, EventKind, FaultReason, GoalOutcome, Phase, RejectionCode,
};
use stinger_proto::{Leg, Setpoints};

use super::tests::{controller, held_at, phases_seen, Toy, DT};
use super::{Controller, ControllerConfig, Input};

/// Step controller and toy with a holder that takes `lag_s` to do what it is asked (never, for
/// `None`), until `until` holds or `max_s` passes. `on_step` may change the toy (the rock).
pub(super) fn run_held(
    c: &mut Controller,
    toy: &mut Toy,
    held_at_start: f64,
    lag_s: Option<f64>,
    max_s: f64,
    mut on_step: impl FnMut(&Controller, &mut Toy),
    until: impl Fn(&Controller) -> bool,
) -> bool {
    let mut sp = Setpoints::STOP;
    let mut held = held_at_start;
    c.holder_reported(held_at(held));
    let mut asked_at: Option<(f64, f64)> = None;
    for _ in 0..(max_s / DT) as usize {
        let frame = toy.step(&sp);
        sp = c.step(frame.time_s, Input::Frame(&frame));
        if let Some(asked) = c.holder_request() {
            if asked_at.map(|(a, _)| a) != Some(asked) {
                asked_at = Some((asked, toy.t));
            }
            if let (Some(lag), Some((a, since))) = (lag_s, asked_at) {
                if toy.t - since >= lag {
                    held = a;
                }
            }
        }
        c.holder_reported(held_at(held));
        on_step(c, toy);
        if until(c) {
            return true;
        }
    }
    false
}

#[test]
fn a_held_brace_is_handed_over_in_checked_steps_before_it_counts_as_braced() {
    let mut c = controller();
    let mut toy = Toy::new();
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    assert!(run_held(
        &mut c,
        &mut toy,
        1.0,
        Some(0.05),
        120.0,
        |_, _| {},
        |c| { c.phase() == Phase::Braced }
    ));
    let events = c.pending_events();
    let held: Vec<f64> = events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::LoadStepHeld { load_fraction } => Some(load_fraction),
            _ => None,
        })
        .collect();
    assert_eq!(held, vec![0.75, 0.5, 0.25, 0.0]);
    let verified = events
        .iter()
        .position(|e| e.kind == EventKind::BraceVerified)
        .expect("brace verified");
    let succeeded = events
        .iter()
        .position(|e| {
            matches!(
                e.kind,
                EventKind::GoalFinished {
                    outcome: GoalOutcome::Succeeded,
                    ..
                }
            )
        })
        .expect("brace goal succeeded");
    assert!(
        verified < succeeded,
        "the brace succeeds only once verified"
    );
    assert!(phases_seen(&c).contains(&Phase::HandingOver));
    assert_eq!(c.holder_request(), Some(0.0));
    // Release grips first: nothing retracts until the holder reports a full grip again.
    c.command(toy.t, Command::Release).unwrap();
    let lengths = toy.frame.leg_length_m;
    let never = run_held(&mut c, &mut toy, 0.0, Some(0.5), 0.3, |_, _| {}, |_| false);
    assert!(!never);
    assert_eq!(c.holder_request(), Some(1.0));
    assert_eq!(
        toy.frame.leg_length_m, lengths,
        "a leg moved before the holder gripped"
    );
    assert!(run_held(
        &mut c,
        &mut toy,
        0.0,
        Some(0.1),
        90.0,
        |_, _| {},
        |c| { c.phase() == Phase::Stowed }
    ));
}

/// Braces with a holder and applies `disturb` to the toy at every step once the holder is eased
/// to half its grip; returns the controller once it faults or is braced, and the toy.
fn brace_disturbed_while_easing(mut disturb: impl FnMut(&mut Toy)) -> (Controller, Toy) {
    let mut c = controller();
    let mut toy = Toy::new();
    toy.frame.imu = Some(stinger_proto::ImuReading::default());
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    let ended = run_held(
        &mut c,
        &mut toy,
        1.0,
        Some(0.02),
        120.0,
        |c, toy| {
            if c.holder_request().is_some_and(|f| f <= 0.5) {
                disturb(toy);
            }
        },
        |c| matches!(c.phase(), Phase::Fault | Phase::Braced),
    );
    assert!(ended, "neither braced nor faulted");
    (c, toy)
}

#[test]
fn a_leg_that_lets_go_while_the_holder_eases_refuses_the_hand_over_and_the_holder_grips_again() {
    // The left tip's rock gives way once the holder is at half its grip.
    let (mut c, toy) = brace_disturbed_while_easing(|toy| toy.wall_m[1] += 2e-5);
    assert_eq!(c.phase(), Phase::Fault);
    assert!(
        matches!(
            c.fault(),
            Some(FaultReason::HandOverRefused {
                cause: stinger_proto::mission::HandOverCause::ForceFell { leg: Leg::Left, .. },
                ..
            })
        ),
        "{:?}",
        c.fault()
    );
    assert_eq!(
        c.holder_request(),
        Some(1.0),
        "the holder is asked to grip again"
    );
    assert!(c.last_setpoints().is_stopped());
    // Never verified: after a reset it may be released, not drilled.
    c.command(toy.t, Command::Reset).unwrap();
    assert_eq!(c.phase(), Phase::Open);
    let drill = Command::Drill(DrillArgs {
        depth_m: 0.01,
        thrust_n: 150.0,
        align_rad: None,
    });
    assert_eq!(
        c.command(toy.t, drill).unwrap_err().code,
        RejectionCode::WrongPhase
    );
    c.command(toy.t, Command::Release).unwrap();
}

#[test]
fn a_holder_that_never_answers_faults_with_the_holder_asked_to_grip() {
    let mut c = controller();
    let mut toy = Toy::new();
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    assert!(run_held(
        &mut c,
        &mut toy,
        1.0,
        None,
        120.0,
        |_, _| {},
        |c| { c.phase() == Phase::Fault }
    ));
    assert!(
        matches!(c.fault(), Some(FaultReason::HolderSilent { .. })),
        "{:?}",
        c.fault()
    );
    assert_eq!(c.holder_request(), Some(1.0));
}

#[test]
fn a_body_that_turns_while_the_holder_eases_refuses_the_hand_over() {
    let (c, _) = brace_disturbed_while_easing(|toy| {
        if let Some(imu) = toy.frame.imu.as_mut() {
            imu.attitude_rad += 1e-4;
        }
    });
    assert!(
        matches!(
            c.fault(),
            Some(FaultReason::HandOverRefused {
                cause: stinger_proto::mission::HandOverCause::BodyTilted { .. },
                ..
            })
        ),
        "{:?}",
        c.fault()
    );
    assert_eq!(c.holder_request(), Some(1.0));
}

#[test]
fn a_tip_that_keeps_sliding_is_caught_by_the_compliance_limit_and_a_still_one_passes() {
    // A stiff rock (the tangential compliance of a hard face, 1e-6 m/N) and a slow holder (2 s
    // a step): the allowance is the model's figure times the margin, a few millimetres.
    let cfg = ControllerConfig {
        handover: super::HandOverConfig {
            rock_tangential_compliance_m_per_n: 1e-6,
            ..Default::default()
        },
        ..Default::default()
    };
    let spec = stinger_proto::RobotSpec::default();
    let open = cfg.open_angle_rad;
    let allowed = super::compliance::allowed_rebrace_m(&cfg.handover, &spec, open);
    let brace = |slide_mps: f64| {
        let mut c = Controller::new(cfg.clone(), spec.clone()).unwrap();
        let mut toy = Toy::new();
        c.command(0.0, Command::Brace(BraceArgs::default()))
            .unwrap();
        let ended = run_held(
            &mut c,
            &mut toy,
            1.0,
            Some(2.0),
            200.0,
            |c, toy| {
                // The left tip slides away along its axis slower than the leg re-extends, so its
                // force never falls far nor fast: only the re-extension tells.
                if c.phase() == Phase::HandingOver {
                    toy.wall_m[1] += slide_mps * DT;
                }
            },
            |c| matches!(c.phase(), Phase::Fault | Phase::Braced),
        );
        assert!(ended);
        (c, toy)
    };
    let (still, _) = brace(0.0);
    assert_eq!(still.phase(), Phase::Braced, "{:?}", still.fault());
    let (sliding, _) = brace(1.0e-3);
    match sliding.fault() {
        Some(FaultReason::HandOverRefused {
            cause:
                stinger_proto::mission::HandOverCause::LegChased {
                    leg: Leg::Left,
                    extended_m,
                    limit_m,
                },
            ..
        }) => {
            // The limit is the model's at the angles the legs stand at (within the controller's
            // angle tolerance of the targets).
            assert!(
                (limit_m / allowed[1] - 1.0).abs() < 0.1,
                "{limit_m} {allowed:?}"
            );
            assert!(extended_m > limit_m);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        sliding.holder_request(),
        Some(1.0),
        "the holder grips again"
    );
}
