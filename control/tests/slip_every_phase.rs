//! Contact loss and slip are caught in every bracing phase, not only once hard-braced: the
//! settle dwell of initial bracing, hard bracing, braced and drilling. The simulator's
//! `TipSlip` crumbles the rock under a tip (it recedes, friction falls to a tenth).
//!
//! Stated detection times (paper scenario, 1 kHz, simulated): a tip whose rock crumbles under a
//! stopped leg, in every phase: under 50 ms. A tip whose friction goes while its leg still
//! pushes (it slides along the wall, force does not rise): within `slip_slide_m` of extension,
//! under 2.5 s at the hard-bracing speed.

use stinger_control::runner::Runner;
use stinger_control::sim_backend::SimBackend;
use stinger_proto::mission::{BraceArgs, Command, DrillArgs, FaultReason, Phase};
use stinger_proto::Leg;
use stinger_sim::FaultKind;

mod common;
use common::{detect, runner};

type SimRunner = Runner<SimBackend>;

fn step_until(r: &mut SimRunner, what: &str, until: impl Fn(&SimRunner) -> bool) {
    while !until(r) {
        let ended = r.step().is_some();
        assert!(!ended || until(r), "the run ended before {what}");
        assert!(r.time_s() < 300.0, "never reached {what}");
    }
}

fn crumble(leg: Leg) -> FaultKind {
    FaultKind::TipSlip { leg, depth_m: 0.01 }
}

fn is_loss_of(reason: &FaultReason, leg: Leg, phase: Phase) -> bool {
    match *reason {
        FaultReason::ContactLost {
            leg: l, phase: p, ..
        }
        | FaultReason::LegSlipping {
            leg: l, phase: p, ..
        } => l == leg && p == phase,
        _ => false,
    }
}

#[test]
fn a_crumbling_tip_in_the_settle_dwell_is_caught_within_50_ms() {
    let mut r = runner(vec![Command::Brace(BraceArgs::default())]);
    // The settle dwell: every leg touched, still in initial bracing, every leg above contact.
    step_until(&mut r, "the settle dwell", |r| {
        let s = r.controller().status();
        s.phase == Phase::InitialBracing
            && s.leg_contact.iter().all(|c| *c)
            && s.leg_force_n.iter().all(|f| *f > 10.5)
    });
    // ... and held for the collapse rule's 0.1 s.
    let t0 = r.time_s();
    step_until(&mut r, "0.15 s of the settle dwell", |r| {
        r.time_s() - t0 >= 0.15
    });
    assert_eq!(r.controller().phase(), Phase::InitialBracing);
    let (reason, dt) = detect(&mut r, crumble(Leg::Right), 0.05);
    assert!(
        is_loss_of(&reason, Leg::Right, Phase::InitialBracing),
        "{reason:?} after {dt} s"
    );
}

#[test]
fn a_crumbling_tip_of_a_hard_braced_leg_in_hard_bracing_is_caught_within_50_ms() {
    let mut r = runner(vec![Command::Brace(BraceArgs::default())]);
    step_until(&mut r, "a hard-braced leg in hard bracing", |r| {
        let s = r.controller().status();
        s.phase == Phase::HardBracing && s.leg_hard_braced.iter().any(|h| *h)
    });
    let s = r.controller().status();
    let leg = Leg::ALL
        .into_iter()
        .find(|l| s.leg_hard_braced[l.index()])
        .unwrap();
    let (reason, dt) = detect(&mut r, crumble(leg), 0.05);
    assert!(
        is_loss_of(&reason, leg, Phase::HardBracing),
        "{reason:?} after {dt} s"
    );
}

#[test]
fn a_tip_losing_its_grip_while_its_leg_still_pushes_is_caught_as_a_slide() {
    let mut r = runner(vec![Command::Brace(BraceArgs::default())]);
    // Hard bracing, the left leg still pushing towards its hard threshold.
    step_until(&mut r, "the left leg pushing in hard bracing", |r| {
        let s = r.controller().status();
        s.phase == Phase::HardBracing
            && r.controller().last_setpoints().leg_velocity_mps[1] > 0.0
            && s.leg_force_n[1] > 40.0
    });
    let (reason, dt) = detect(&mut r, crumble(Leg::Left), 2.5);
    assert!(
        is_loss_of(&reason, Leg::Left, Phase::HardBracing),
        "{reason:?} after {dt} s"
    );
}

#[test]
fn a_crumbling_side_tip_while_braced_or_drilling_is_caught_within_50_ms() {
    let mut r = runner(vec![Command::Brace(BraceArgs::default())]);
    step_until(&mut r, "braced", |r| {
        r.controller().phase() == Phase::Braced
    });
    let (reason, _) = detect(&mut r, crumble(Leg::Left), 0.05);
    assert!(is_loss_of(&reason, Leg::Left, Phase::Braced), "{reason:?}");

    let mut r = runner(vec![
        Command::Brace(BraceArgs::default()),
        Command::Drill(DrillArgs {
            depth_m: 0.1,
            thrust_n: 1200.0,
            align_rad: None,
        }),
    ]);
    step_until(&mut r, "the bit cutting", |r| {
        r.controller().phase() == Phase::Drilling && r.controller().drill_depth_m() > 0.01
    });
    let (reason, _) = detect(&mut r, crumble(Leg::Right), 0.05);
    assert!(
        is_loss_of(&reason, Leg::Right, Phase::Drilling),
        "{reason:?}"
    );
}
