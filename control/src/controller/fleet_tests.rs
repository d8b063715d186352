//! The controller's side of the fleet on the toy plant: `release` refused `NotHeld` while a
//! required holder does not grip, a brace's own thrust capacity, `resupply` only at rest, and
//! needs raised once and met on a refill.

use stinger_proto::fleet::{ResupplyArgs, Supply};
use stinger_proto::mission::{BraceArgs, Command, EventKind, Phase, RejectionCode};
use stinger_proto::wire::AgentEvent;
use stinger_proto::Consumables;

use super::events::Logged;
use super::handover_tests::run_held;
use super::tests::{controller, held_at, run, Toy};
use super::Controller;
use crate::backend::SensorTraits;

/// A controller bracing on the toy, its holder required and gripping, run until `phase`.
fn brace_held_until(phase: Phase) -> (Controller, Toy) {
    let mut c = controller();
    c.set_holder_required(true);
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
        |c| c.phase() == phase
    ));
    (c, toy)
}

/// A controller braced and handed over on the toy, its holder required and let go.
fn braced_and_let_go() -> (Controller, Toy) {
    brace_held_until(Phase::Braced)
}

#[test]
fn release_is_refused_not_held_until_the_required_holder_grips_fully() {
    let (mut c, toy) = braced_and_let_go();
    assert_eq!(c.holder().reported, Some(0.0));
    c.drain_logged();
    let refused = c.command(toy.t, Command::Release).unwrap_err();
    assert_eq!(refused.code, RejectionCode::NotHeld);
    assert!(refused.reason.contains("no holder") || refused.reason.contains("0.00"));
    assert_eq!(c.phase(), Phase::Braced, "a refusal changed the phase");
    assert!(c.drain_logged().is_empty(), "a refusal emitted events");
    // A partial grip is not enough.
    c.holder_reported(held_at(0.5));
    let refused = c.command(toy.t, Command::Release).unwrap_err();
    assert_eq!(refused.code, RejectionCode::NotHeld);
    assert!(refused.reason.contains("0.50"), "{}", refused.reason);
    c.holder_reported(held_at(1.0));
    c.command(toy.t, Command::Release).unwrap();
    assert_eq!(c.phase(), Phase::Releasing);
}

#[test]
fn a_full_grip_from_a_holder_that_is_gone_no_longer_lets_it_release() {
    let (mut c, toy) = braced_and_let_go();
    c.holder_reported(held_at(1.0));
    c.holder_lost();
    assert_eq!(c.holder().reported, None);
    let refused = c.command(toy.t, Command::Release).unwrap_err();
    assert_eq!(refused.code, RejectionCode::NotHeld);
    assert!(refused.reason.contains("no holder"), "{}", refused.reason);
    assert_eq!(c.phase(), Phase::Braced, "a refusal changed the phase");
    // A holder that grips again (a new report) is heard again.
    c.holder_reported(held_at(1.0));
    c.command(toy.t, Command::Release).unwrap();
    assert_eq!(c.phase(), Phase::Releasing);
}

#[test]
fn a_holder_that_goes_while_it_carries_a_brace_under_way_faults_it_where_it_is() {
    let (mut c, toy) = brace_held_until(Phase::HardBracing);
    c.holder_lost();
    assert_eq!(
        c.phase(),
        Phase::Fault,
        "bracing went on without its holder"
    );
    assert_eq!(
        c.fault().map(|f| f.name()),
        Some("holder_lost"),
        "{:?}",
        c.fault()
    );
    // Nothing to drill on: the brace was never verified.
    assert!(c
        .command(
            toy.t,
            Command::Drill(stinger_proto::mission::DrillArgs {
                depth_m: 0.01,
                thrust_n: 200.0,
                align_rad: None,
            })
        )
        .is_err());
}

#[test]
fn a_second_holder_during_the_hand_over_faults_it_with_the_bound_holder_asked_to_grip() {
    let (mut c, toy) = brace_held_until(Phase::HandingOver);
    let asked = c.holder_request().expect("the hand-over asks the holder");
    assert!(asked < 1.0, "the grip eases during the hand-over: {asked}");
    c.drain_logged();
    c.holder_changed();
    assert_eq!(c.phase(), Phase::Fault);
    assert_eq!(c.fault().map(|f| f.name()), Some("holder_changed"));
    // The bound holder must not let go: it is asked for its full grip again.
    assert_eq!(c.holder_request(), Some(1.0));
    let logged = c.drain_logged();
    assert!(
        logged.iter().any(|l| matches!(l, Logged::Controller(e)
            if matches!(e.kind, EventKind::HolderRequested { load_fraction } if load_fraction == 1.0))),
        "{logged:?}"
    );
    // No brace verified: nothing to drill on.
    assert!(c
        .command(
            toy.t,
            Command::Drill(stinger_proto::mission::DrillArgs {
                depth_m: 0.01,
                thrust_n: 200.0,
                align_rad: None,
            })
        )
        .is_err());
}

#[test]
fn a_second_holder_outside_bracing_changes_nothing() {
    let (mut c, _) = braced_and_let_go();
    c.holder_changed();
    assert_eq!((c.phase(), c.fault()), (Phase::Braced, None));
}

#[test]
fn a_required_holder_that_falls_silent_mid_release_stops_the_legs_until_it_faults() {
    let (mut c, mut toy) = braced_and_let_go();
    c.holder_reported(held_at(1.0));
    c.command(toy.t, Command::Release).unwrap();
    // The holder's report goes stale (or its token goes): no grip any more.
    c.holder_lost();
    let before = toy.frame.leg_length_m;
    assert!(run(&mut c, &mut toy, 10.0, |c| c.phase() == Phase::Fault));
    assert_eq!(c.fault().map(|f| f.name()), Some("holder_silent"));
    let after = toy.frame.leg_length_m;
    for i in 0..3 {
        assert!(
            after[i] >= before[i] - 1e-3,
            "leg {i} retracted without a grip: {} -> {}",
            before[i],
            after[i]
        );
    }
}

#[test]
fn release_without_a_required_holder_keeps_todays_behaviour() {
    let (mut c, toy) = braced_and_let_go();
    c.set_holder_required(false);
    c.command(toy.t, Command::Release).unwrap();
    assert_eq!(c.phase(), Phase::Releasing);
}

#[test]
fn a_brace_takes_its_own_thrust_capacity_and_refuses_a_bad_one() {
    let mut c = controller();
    let mut toy = Toy::new();
    assert!(!run(&mut c, &mut toy, 0.01, |_| false));
    c.set_thrust_capacity_n(Some(800.0)).unwrap();
    for bad in [0.0, -5.0, f64::NAN, f64::INFINITY] {
        let args = BraceArgs {
            thrust_capacity_n: Some(bad),
            ..Default::default()
        };
        let e = c.command(toy.t, Command::Brace(args)).unwrap_err();
        assert_eq!(e.code, RejectionCode::InvalidArgument);
        assert!(e.reason.contains("thrust_capacity_n"), "{}", e.reason);
        assert_eq!(c.phase(), Phase::Stowed);
        assert_eq!(c.thrust_capacity_n(), Some(800.0));
    }
    let args = BraceArgs {
        thrust_capacity_n: Some(450.0),
        ..Default::default()
    };
    c.command(toy.t, Command::Brace(args)).unwrap();
    assert_eq!(c.thrust_capacity_n(), Some(450.0));
    // The next brace without a capacity falls back to the run's.
    c.command(toy.t, Command::Abort).unwrap();
    assert!(run(&mut c, &mut toy, 5.0, |c| c.phase().is_at_rest()));
    c.command(toy.t, Command::Brace(BraceArgs::default()))
        .unwrap();
    assert_eq!(c.thrust_capacity_n(), Some(800.0));
}

#[test]
fn resupply_is_refused_while_moving_and_noted_at_rest() {
    let mut c = controller();
    let args = ResupplyArgs {
        by: "p1".into(),
        supplies: vec![Supply::Battery, Supply::Bit],
    };
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    c.drain_logged();
    let e = c.resupply(0.0, &args).unwrap_err();
    assert_eq!(e.code, RejectionCode::WrongPhase);
    assert!(e.reason.contains("opening"), "{}", e.reason);
    assert!(c.drain_logged().is_empty());
    let mut c = controller();
    c.resupply(0.0, &args).unwrap();
    let logged = c.drain_logged();
    assert!(
        matches!(&logged[..], [Logged::Agent(n)] if matches!(&n.event, AgentEvent::Resupplied { by, supplies } if by == "p1" && supplies.len() == 2)),
        "{logged:?}"
    );
}

fn need_events(c: &mut Controller) -> Vec<EventKind> {
    c.drain_events()
        .map(|e| e.kind)
        .filter(|k| matches!(k, EventKind::NeedRaised { .. } | EventKind::NeedMet { .. }))
        .collect()
}

#[test]
fn a_low_consumable_is_a_need_raised_once_and_met_when_refilled() {
    let mut c = controller();
    let full = Consumables {
        battery_energy_j: 1000.0,
        drilling_fluid_l: 2.0,
        bit_wear: 0.0,
    };
    c.take_sensor_traits(&SensorTraits {
        full_consumables: Some(full),
        ..SensorTraits::default()
    });
    let mut toy = Toy::new();
    let feed = |c: &mut Controller, toy: &mut Toy, now: Consumables, steps: usize| {
        toy.frame.consumables = Some(now);
        assert!(!run(c, toy, steps as f64 * super::tests::DT, |_| false));
    };
    feed(&mut c, &mut toy, full, 10);
    assert!(need_events(&mut c).is_empty());
    assert!(c.needs().is_empty());
    let low = Consumables {
        battery_energy_j: 150.0,
        bit_wear: 0.85,
        ..full
    };
    feed(&mut c, &mut toy, low, 10);
    let raised = need_events(&mut c);
    assert_eq!(raised.len(), 2, "{raised:?}");
    assert!(raised.contains(&EventKind::NeedRaised {
        supply: Supply::Battery,
        level: 0.15,
        threshold: 0.2
    }));
    assert!(raised.iter().any(|k| matches!(k, EventKind::NeedRaised { supply: Supply::Bit, level, .. } if (level - 0.15).abs() < 1e-9)));
    // Lower still: no new event, the listed level follows.
    feed(
        &mut c,
        &mut toy,
        Consumables {
            battery_energy_j: 100.0,
            ..low
        },
        10,
    );
    assert!(need_events(&mut c).is_empty());
    let battery = c.needs().iter().find(|n| n.supply == Supply::Battery);
    assert_eq!(battery.map(|n| n.level), Some(0.1));
    // Just above the threshold is not met yet (hysteresis); a refill is.
    feed(
        &mut c,
        &mut toy,
        Consumables {
            battery_energy_j: 205.0,
            ..low
        },
        10,
    );
    assert!(need_events(&mut c).is_empty());
    feed(
        &mut c,
        &mut toy,
        Consumables {
            battery_energy_j: 1000.0,
            ..low
        },
        10,
    );
    assert_eq!(
        need_events(&mut c),
        vec![EventKind::NeedMet {
            supply: Supply::Battery
        }]
    );
    assert_eq!(c.needs().len(), 1);
    assert_eq!(c.status().needs, c.needs());
}

#[test]
fn a_slip_while_unheld_raises_a_hold_and_nothing_moves_until_a_full_grip() {
    let (mut c, mut toy) = braced_and_let_go();
    assert_eq!(c.holder().reported, Some(0.0));
    c.drain_logged();
    // The left tip's rock crumbles away: contact lost, braced, nobody holding.
    toy.wall_m[1] += 0.01;
    assert!(run(&mut c, &mut toy, 0.1, |c| c.phase() == Phase::Fault));
    let hold = c.needs().iter().find(|n| n.supply == Supply::Hold).copied();
    assert!(matches!(hold, Some(n) if n.level == 0.0), "{hold:?}");
    assert_eq!(c.holder_request(), Some(1.0), "the holder is asked to grip");
    assert!(c.last_setpoints().is_stopped());
    let raised = c.drain_logged().into_iter().any(|l| {
        matches!(
            l,
            Logged::Controller(e) if matches!(e.kind, EventKind::NeedRaised { supply: Supply::Hold, .. })
        )
    });
    assert!(raised);
    // A support robot cannot bring a hold.
    let e = c
        .resupply(
            toy.t,
            &ResupplyArgs {
                by: "p1".into(),
                supplies: vec![Supply::Hold],
            },
        )
        .unwrap_err();
    assert_eq!(e.code, RejectionCode::InvalidArgument);
    assert!(
        e.reason.contains("supplies") && e.reason.contains("battery"),
        "{}",
        e.reason
    );
    // Half a grip is no hold: still nothing moves.
    c.holder_reported(held_at(0.5));
    assert!(!run(&mut c, &mut toy, 0.5, |c| c.phase() != Phase::Fault
        || !c.last_setpoints().is_stopped()));
    let e = c.command(toy.t, Command::Reset).unwrap_err();
    assert_eq!(e.code, RejectionCode::FaultPersists);
    assert!(e.reason.contains("need hold"), "{}", e.reason);
    assert_eq!(c.needs()[0].level, 0.5);
    // A full grip meets it; reset leaves the brace unverified: open, to be released.
    c.holder_reported(held_at(1.0));
    assert!(c.needs().is_empty());
    let met = c.drain_logged().into_iter().any(|l| {
        matches!(
            l,
            Logged::Controller(e) if matches!(e.kind, EventKind::NeedMet { supply: Supply::Hold })
        )
    });
    assert!(met);
    c.command(toy.t, Command::Reset).unwrap();
    assert_eq!(c.phase(), Phase::Open);
    c.command(toy.t, Command::Release).unwrap();
}

#[test]
fn a_slip_while_the_holder_grips_raises_no_hold() {
    // In hard bracing the holder still grips: a lost contact faults without a hold need.
    let (mut c, mut toy) = brace_held_until(Phase::HandingOver);
    toy.wall_m[1] += 0.01;
    assert!(run(&mut c, &mut toy, 0.1, |c| c.phase() == Phase::Fault));
    assert!(c.needs().is_empty(), "{:?}", c.needs());
}
