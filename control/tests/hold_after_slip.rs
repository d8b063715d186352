//! A slip that starts while nobody holds the body (issue 19): a Koutzi section placed by the
//! planner, braced and handed over, drilling; the right tip's rock crumbles. The robot stops the
//! bit and every motor (its gears keep the brace), raises a `hold` need and asks its holder to
//! grip; nothing moves (`reset` is refused, naming the need) until a holder grips fully, which
//! meets the need; then the robot rests `open` (the brace no longer verified) and may be
//! released into the grip.

use stinger_control::placement::resolve_for_depth;
use stinger_control::runner::{RunOptions, Runner};
use stinger_control::sim_backend::SimBackend;
use stinger_control::{Controller, ControllerConfig};
use stinger_proto::fleet::Supply;
use stinger_proto::mission::{Command, DrillArgs, EventKind, FaultReason, Phase, RejectionCode};
use stinger_proto::Leg;
use stinger_sim::{FaultKind, PlacementMode, Scenario};

#[test]
fn a_slip_while_unheld_stops_the_bit_keeps_the_brace_and_waits_for_a_hold() {
    let mut s = Scenario::builtin("koutzi-x+061.0").unwrap();
    s.placement_mode = PlacementMode::Plan;
    let placed = resolve_for_depth(&s, 0.1).unwrap();
    let mut controller =
        Controller::new(ControllerConfig::default(), placed.scenario.robot.clone()).unwrap();
    controller
        .set_thrust_capacity_n(placed.thrust_capacity_n())
        .unwrap();
    let plan = vec![
        Command::Brace(placed.brace_args()),
        Command::Drill(DrillArgs {
            depth_m: 0.1,
            thrust_n: 1200.0,
            align_rad: None,
        }),
    ];
    let backend = SimBackend::new(&placed.scenario, 1e-3).unwrap();
    let options = RunOptions {
        max_time_s: 600.0,
        sample_every: 0,
        ..Default::default()
    };
    let mut r = Runner::new(backend, controller, plan, options).unwrap();
    // Handed over (the holder let go), the bit cutting.
    while !(r.controller().phase() == Phase::Drilling && r.controller().drill_depth_m() > 0.005) {
        assert!(
            r.step().is_none(),
            "ended before drilling: {:?}",
            r.outcome()
        );
    }
    assert_eq!(r.backend().simulator().holder_load_fraction(), 0.0);
    assert!(r.controller().needs().is_empty());
    r.backend_mut().inject(FaultKind::TipSlip {
        leg: Leg::Right,
        depth_m: 0.01,
    });
    let t0 = r.time_s();
    while r.controller().phase() != Phase::Fault {
        r.step();
        assert!(r.time_s() - t0 < 0.05, "slip not caught within 50 ms");
    }
    assert!(matches!(
        r.controller().fault(),
        Some(
            FaultReason::ContactLost {
                leg: Leg::Right,
                ..
            } | FaultReason::LegSlipping { .. }
        )
    ));
    // Stopped: no motor, no bit; the holder asked to grip. The simulated world's holder is
    // always at hand and grips within the step (the fleet's comes when the campaign sends it:
    // `controller::fleet_tests` has the wait, with `reset` refused until then).
    assert!(r.controller().last_setpoints().is_stopped());
    assert!(!r.controller().last_setpoints().drill_spin);
    assert_eq!(r.controller().holder_request(), Some(1.0));
    let caught_at = r.backend().simulator().truth().pose;
    for _ in 0..1000 {
        r.step();
        assert!(r.controller().last_setpoints().is_stopped());
        assert!(!r.backend().simulator().truth().drill_spinning);
    }
    assert_eq!(r.backend().simulator().holder_load_fraction(), 1.0);
    let pose = r.backend().simulator().truth().pose;
    let moved = (pose.x_m - caught_at.x_m).hypot(pose.y_m - caught_at.y_m);
    assert!(
        moved < 0.005,
        "the body moved {:.1} mm once held",
        moved * 1e3
    );
    assert!(r.controller().needs().is_empty());
    // Held: reset clears the fault; the brace is no longer verified, so it rests open and may
    // be released into the grip (or braced again).
    r.command(Command::Reset).unwrap();
    assert_eq!(r.controller().phase(), Phase::Open);
    let drill = Command::Drill(DrillArgs {
        depth_m: 0.1,
        thrust_n: 300.0,
        align_rad: None,
    });
    assert_eq!(
        r.command(drill).unwrap_err().code,
        RejectionCode::WrongPhase
    );
    r.command(Command::Release).unwrap();
    let t1 = r.time_s();
    while r.controller().phase() != Phase::Stowed {
        r.step();
        assert!(
            r.time_s() - t1 < 120.0,
            "never stowed: {}",
            r.controller().phase()
        );
    }
    let events = r.into_report().events;
    let raised = events.iter().position(|e| {
        matches!(
            e.kind,
            EventKind::NeedRaised {
                supply: Supply::Hold,
                ..
            }
        )
    });
    let met = events.iter().position(|e| {
        matches!(
            e.kind,
            EventKind::NeedMet {
                supply: Supply::Hold
            }
        )
    });
    assert!(
        matches!((raised, met), (Some(a), Some(b)) if a < b),
        "{raised:?} {met:?}"
    );
}
