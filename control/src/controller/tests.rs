//! State-machine tests on synthetic sensor frames from a toy plant (no simulator): phase
//! sequences, the command table in every phase, and faults.

use stinger_proto::mission::{
    BraceArgs, CancelArgs, Command, DrillArgs, EventKind, FaultReason, GoalId, GoalOutcome,
    OpenArgs, Phase, RejectionCode, Verb,
};
use stinger_proto::{HolderReport, Leg, RobotSpec, SensorFrame, Setpoints};

use super::commands::valid_phases;
use super::{Controller, ControllerConfig, Input};

pub(super) const DT: f64 = 1e-3;

/// A toy robot: legs extend at the commanded speed until a wall, then push like springs; side
/// joints slew to their targets; the bit cuts while it spins and presses.
#[derive(Debug, Clone)]
pub(super) struct Toy {
    pub(super) t: f64,
    pub(super) frame: SensorFrame,
    pub(super) wall_m: [f64; 3],
    bit_gap_m: f64,
    noise_k: u64,
    slew_rad_s: f64,
}

impl Toy {
    pub(super) fn new() -> Self {
        let spec = RobotSpec::default();
        let mut frame = SensorFrame {
            leg_length_m: [spec.legs.min_length_m; 3],
            side_angle_rad: [spec.side_joints.min_angle_rad; 2],
            side_limit_min: [true; 2],
            supply_voltage_v: 24.0,
            ..Default::default()
        };
        frame.drill.extension_m = 0.0;
        Self {
            t: 0.0,
            frame,
            wall_m: [0.80, 0.85, 0.85],
            bit_gap_m: 0.05,
            noise_k: 0,
            slew_rad_s: 0.8,
        }
    }

    pub(super) fn step(&mut self, sp: &Setpoints) -> SensorFrame {
        let spec = RobotSpec::default();
        self.t += DT;
        let f = &mut self.frame;
        f.time_s = self.t;
        let k_leg = 4.0e4;
        for i in 0..3 {
            let v = sp.leg_velocity_mps[i];
            let len =
                (f.leg_length_m[i] + v * DT).clamp(spec.legs.min_length_m, spec.legs.max_length_m);
            f.leg_length_m[i] = len;
        }
        for s in 0..2 {
            if let Some(target) = sp.side_angle_target_rad[s] {
                let err = target - f.side_angle_rad[s];
                let step = self.slew_rad_s * DT;
                f.side_angle_rad[s] += err.clamp(-step, step);
            }
            f.side_limit_min[s] = f.side_angle_rad[s] <= spec.side_joints.min_angle_rad + 1e-3;
        }
        if let Some(a) = sp.drill_align_target_rad {
            f.drill.align_angle_rad = a;
        }
        f.drill.extension_m = (f.drill.extension_m + sp.drill_velocity_mps * DT).max(0.0);
        let press = (f.drill.extension_m - self.bit_gap_m - f.drill.depth_m).max(0.0);
        self.noise_k += 1;
        f.drill.bit_force_n = 2.0e4 * press + 0.1 * ((self.noise_k as f64) * 0.91).cos();
        f.drill.spinning = sp.drill_spin;
        if sp.drill_spin && press > 0.0 {
            f.drill.depth_m += 1e-3 * DT * (f.drill.bit_force_n / 200.0).min(1.0);
        }
        // The central leg takes the bit's reaction, the sides share the bracing preload.
        for i in 0..3 {
            self.noise_k += 1;
            let noise = 0.1 * ((self.noise_k as f64) * 1.37).sin();
            let squeeze = (f.leg_length_m[i] - self.wall_m[i]).max(0.0);
            let reaction = if i == 0 { f.drill.bit_force_n } else { 0.0 };
            let touching = squeeze > 0.0;
            f.leg_force_n[i] = if touching {
                k_leg * squeeze + reaction + noise
            } else {
                noise
            };
        }
        *f
    }
}

/// A holder report of a grip at `load_fraction` that feels no motion.
pub(super) fn held_at(load_fraction: f64) -> HolderReport {
    HolderReport {
        load_fraction,
        moved_m: 0.0,
    }
}

pub(super) fn controller() -> Controller {
    Controller::new(ControllerConfig::default(), RobotSpec::default()).unwrap()
}

/// Step controller and toy until `until` holds or `max_s` passes; returns whether it held.
pub(super) fn run(
    c: &mut Controller,
    toy: &mut Toy,
    max_s: f64,
    until: impl Fn(&Controller) -> bool,
) -> bool {
    let mut sp = Setpoints::STOP;
    let steps = (max_s / DT) as usize;
    for _ in 0..steps {
        let frame = toy.step(&sp);
        sp = c.step(frame.time_s, Input::Frame(&frame));
        if until(c) {
            return true;
        }
    }
    false
}

pub(super) fn phases_seen(c: &Controller) -> Vec<Phase> {
    c.pending_events()
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::PhaseChanged { to, .. } => Some(to),
            _ => None,
        })
        .collect()
}

#[test]
fn brace_drill_release_runs_the_four_phases_in_order() {
    let mut c = controller();
    let mut toy = Toy::new();
    let brace = c
        .command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    assert!(brace.is_some());
    assert!(run(&mut c, &mut toy, 60.0, |c| c.phase() == Phase::Braced));
    let drill = Command::Drill(DrillArgs {
        depth_m: 0.01,
        thrust_n: 150.0,
        align_rad: None,
    });
    c.command(toy.t, drill).unwrap();
    assert!(run(&mut c, &mut toy, 120.0, |c| c.phase() == Phase::Braced));
    assert!(toy.frame.drill.depth_m >= 0.01);
    c.command(toy.t, Command::Release).unwrap();
    assert!(run(&mut c, &mut toy, 90.0, |c| c.phase() == Phase::Stowed));
    use Phase::*;
    assert_eq!(
        phases_seen(&c),
        vec![
            Opening,
            InitialBracing,
            HardBracing,
            Braced,
            DrillAligning,
            DrillApproaching,
            Drilling,
            DrillRetracting,
            Braced,
            Releasing,
            Stowed
        ]
    );
    let events = c.pending_events();
    let contacts = events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::LegContact { .. }))
        .count();
    let hard = events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::LegHardBraced { .. }))
        .count();
    assert_eq!((contacts, hard), (3, 3));
    let succeeded = events
        .iter()
        .filter(|e| {
            matches!(
                e.kind,
                EventKind::GoalFinished {
                    outcome: GoalOutcome::Succeeded,
                    ..
                }
            )
        })
        .count();
    assert_eq!(succeeded, 3);
    assert!(events.windows(2).all(|w| w[1].seq == w[0].seq + 1));
}

#[test]
fn every_leg_stops_at_its_thresholds_and_latched_legs_stay_stopped() {
    let mut c = controller();
    let mut toy = Toy::new();
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    assert!(run(&mut c, &mut toy, 60.0, |c| c.phase() == Phase::HardBracing));
    for f in c.status().leg_force_n {
        assert!((10.0..20.0).contains(&f), "contact force {f}");
    }
    assert!(run(&mut c, &mut toy, 60.0, |c| c.phase() == Phase::Braced));
    for f in c.status().leg_force_n {
        assert!((140.0..200.0).contains(&f), "hard force {f}");
    }
    // Braced: nothing moves.
    let frame = toy.step(&Setpoints::STOP);
    assert!(c.step(frame.time_s, Input::Frame(&frame)).is_stopped());
}

#[test]
fn drilling_stays_within_capacity_a_safety_limit_still_halts_and_never_spins_outside_braced_phases()
{
    let mut c = controller();
    let mut toy = Toy::new();
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    let mut sp = Setpoints::STOP;
    let mut spun_outside = false;
    let mut step = |c: &mut Controller, toy: &mut Toy, sp: &mut Setpoints| {
        let frame = toy.step(sp);
        *sp = c.step(frame.time_s, Input::Frame(&frame));
        if sp.drill_spin && !c.phase().is_braced_family() {
            spun_outside = true;
        }
    };
    while c.phase() != Phase::Braced && toy.t < 60.0 {
        step(&mut c, &mut toy, &mut sp);
    }
    // A thrust far above what the central leg can carry: the legs reach the limit first.
    c.command(
        toy.t,
        Command::Drill(DrillArgs {
            depth_m: 0.2,
            thrust_n: 1400.0,
            align_rad: None,
        }),
    )
    .unwrap();
    let mut peak: f64 = 0.0;
    let ceiling = {
        let k = c.config();
        k.safety_limit_n * (1.0 - k.drill_leg_margin)
    };
    // The thrust backs off before the central leg nears the limit: the bit keeps cutting.
    while toy.t < 200.0 && toy.frame.drill.depth_m < 0.01 {
        step(&mut c, &mut toy, &mut sp);
        peak = peak.max(toy.frame.leg_force_n[0]);
    }
    assert_eq!(c.phase(), Phase::Drilling);
    assert!(peak < ceiling + 20.0, "peak central force {peak} N");
    // A shock the regulator cannot foresee (the central leg's floor heaves by 2 cm): the
    // safety limit still halts the drill.
    toy.wall_m[0] -= 0.02;
    while toy.t < 400.0 {
        step(&mut c, &mut toy, &mut sp);
        peak = peak.max(toy.frame.leg_force_n[0]);
        if c.phase() == Phase::Braced {
            break;
        }
    }
    assert!(!spun_outside);
    assert!(peak > 1000.0, "peak central force {peak}");
    let halted = c.pending_events().iter().any(|e| {
        matches!(
            e.kind,
            EventKind::GoalFinished {
                outcome: GoalOutcome::Halted { .. },
                ..
            }
        )
    });
    assert!(halted);
}

/// A controller stopped in each phase, reached through the mission.
fn controllers_in_every_phase() -> Vec<(Controller, Toy)> {
    let mut found: Vec<(Controller, Toy)> = Vec::new();
    let keep = |c: &Controller, toy: &Toy, found: &mut Vec<(Controller, Toy)>| {
        if !found.iter().any(|(k, _)| k.phase() == c.phase()) {
            found.push((c.clone(), toy.clone()));
        }
    };
    let mut c = controller();
    let mut toy = Toy::new();
    // A holder that does at once what it is asked, so the hand-over is reached too.
    c.holder_reported(held_at(1.0));
    keep(&c, &toy, &mut found);
    c.command(0.0, Command::Open(OpenArgs::default())).unwrap();
    let mut sp = Setpoints::STOP;
    let mut drive = |c: &mut Controller, toy: &mut Toy, found: &mut Vec<_>, until: Phase| {
        for _ in 0..200_000 {
            let frame = toy.step(&sp);
            sp = c.step(frame.time_s, Input::Frame(&frame));
            if let Some(asked) = c.holder_request() {
                c.holder_reported(held_at(asked));
            }
            keep(c, toy, found);
            if c.phase() == until {
                return;
            }
        }
        panic!("never reached {until}");
    };
    drive(&mut c, &mut toy, &mut found, Phase::Open);
    c.command(toy.t, Command::Brace(BraceArgs::default()))
        .unwrap();
    drive(&mut c, &mut toy, &mut found, Phase::Braced);
    c.command(
        toy.t,
        Command::Drill(DrillArgs {
            depth_m: 0.005,
            thrust_n: 150.0,
            align_rad: Some(0.1),
        }),
    )
    .unwrap();
    drive(&mut c, &mut toy, &mut found, Phase::Drilling);
    c.command(toy.t, Command::Abort).unwrap();
    drive(&mut c, &mut toy, &mut found, Phase::Braced);
    c.command(
        toy.t,
        Command::Drill(DrillArgs {
            depth_m: 0.005,
            thrust_n: 150.0,
            align_rad: None,
        }),
    )
    .unwrap();
    drive(&mut c, &mut toy, &mut found, Phase::Braced);
    c.command(toy.t, Command::Release).unwrap();
    drive(&mut c, &mut toy, &mut found, Phase::Stowed);
    c.command(toy.t, Command::Estop).unwrap();
    keep(&c, &toy, &mut found);
    let mut f = controller();
    let mut t2 = Toy::new();
    let mut frame = t2.step(&Setpoints::STOP);
    frame.leg_force_n[1] = f64::NAN;
    f.step(frame.time_s, Input::Frame(&frame));
    keep(&f, &t2, &mut found);
    // Started with a leg out: held.
    let mut h = controller();
    let mut t3 = Toy::new();
    t3.frame.leg_length_m[0] += 0.1;
    let frame = t3.step(&Setpoints::STOP);
    h.step(frame.time_s, Input::Frame(&frame));
    keep(&h, &t3, &mut found);
    found
}

#[test]
fn every_command_in_every_phase_is_accepted_or_refused_by_the_table() {
    let states = controllers_in_every_phase();
    let mut phases: Vec<Phase> = states.iter().map(|(c, _)| c.phase()).collect();
    phases.sort_by_key(|p| p.name());
    let mut all = Phase::ALL.to_vec();
    all.sort_by_key(|p| p.name());
    assert_eq!(phases, all, "not every phase was reached");
    let drill = DrillArgs {
        depth_m: 0.01,
        thrust_n: 200.0,
        align_rad: None,
    };
    for (base, toy) in &states {
        let goal = base.status().goal.map(|g| g.id).unwrap_or(GoalId(999));
        let commands = [
            Command::Open(OpenArgs::default()),
            Command::Brace(BraceArgs::default()),
            Command::Drill(drill),
            Command::Release,
            Command::Abort,
            Command::Estop,
            Command::Reset,
            Command::Cancel(CancelArgs { goal_id: goal }),
        ];
        for command in commands {
            let mut c = base.clone();
            let before = c.pending_events().len();
            let result = c.command(toy.t, command);
            let phase = base.phase();
            let expected = match command.verb() {
                Verb::Cancel => base.status().goal.is_some(),
                // The toy's NaN is only in one frame: the cause is gone by the last frame? No:
                // the last frame is the bad one, so reset from Fault is refused.
                Verb::Reset if phase == Phase::Fault => false,
                v => valid_phases(v).contains(&phase),
            };
            match result {
                Ok(_) => assert!(expected, "{} accepted in {phase}", command.verb()),
                Err(r) => {
                    assert!(!expected, "{} refused in {phase}: {r}", command.verb());
                    assert_eq!(r.phase, phase);
                    assert!(r.reason.contains(phase.name()) || r.code != RejectionCode::WrongPhase);
                    assert_eq!(c.phase(), phase, "a refusal changed the phase");
                    assert_eq!(c.pending_events().len(), before, "a refusal emitted events");
                }
            }
        }
    }
}

#[test]
fn bad_arguments_are_refused_with_the_field() {
    let mut c = controller();
    let e = c
        .command(
            0.0,
            Command::Open(OpenArgs {
                side_angle_target_rad: Some([0.5, 1.6]),
            }),
        )
        .unwrap_err();
    assert_eq!(e.code, RejectionCode::InvalidArgument);
    assert!(e.reason.contains("side_angle_target_rad[1]"), "{e}");
    assert_eq!(c.phase(), Phase::Stowed);
    assert!(c.pending_events().is_empty());
}

#[test]
fn no_contact_at_full_extension_is_a_fault() {
    let mut c = controller();
    let mut toy = Toy::new();
    toy.wall_m[2] = 5.0;
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    assert!(run(&mut c, &mut toy, 60.0, |c| c.phase() == Phase::Fault));
    assert_eq!(
        c.fault(),
        Some(FaultReason::NoContact {
            leg: Leg::Right,
            phase: Phase::InitialBracing
        })
    );
}

#[test]
fn link_loss_and_stale_frames_fault_and_reset_needs_the_link_back() {
    let mut c = controller();
    let mut toy = Toy::new();
    let frame = toy.step(&Setpoints::STOP);
    c.step(frame.time_s, Input::Frame(&frame));
    assert!(c.step(frame.time_s + DT, Input::LinkLost).is_stopped());
    assert_eq!(
        c.fault(),
        Some(FaultReason::LinkLost {
            phase: Phase::Stowed
        })
    );
    // The same frame again and again: the backend time does not advance.
    let mut t = frame.time_s + DT;
    for _ in 0..200 {
        t += DT;
        c.step(t, Input::Frame(&frame));
    }
    let e = c.command(t, Command::Reset).unwrap_err();
    assert_eq!(e.code, RejectionCode::FaultPersists);
    let fresh = toy.step(&Setpoints::STOP);
    c.step(t + DT, Input::Frame(&fresh));
    c.command(t + DT, Command::Reset).unwrap();
    assert_eq!(c.phase(), Phase::Stowed);
}

#[test]
fn a_phase_past_its_timeout_faults() {
    // An override shorter than the swing the spec allows is refused, naming the field.
    let short = ControllerConfig {
        timeouts: super::Timeouts {
            opening_s: Some(0.5),
            ..Default::default()
        },
        ..Default::default()
    };
    let e = short
        .validate(&RobotSpec::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("timeouts.opening_s") && e.contains("3.9"), "{e}");
    let config = ControllerConfig {
        timeouts: super::Timeouts {
            opening_s: Some(4.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut c = Controller::new(config, RobotSpec::default()).unwrap();
    let mut toy = Toy::new();
    // A joint far slower than its spec: the swing outlasts the time-out.
    toy.slew_rad_s = 0.3;
    c.command(0.0, Command::Open(OpenArgs::default())).unwrap();
    assert!(run(&mut c, &mut toy, 5.0, |c| c.phase() == Phase::Fault));
    assert!(matches!(
        c.fault(),
        Some(FaultReason::Timeout {
            phase: Phase::Opening,
            ..
        })
    ));
    assert!((toy.t - 4.0).abs() < 0.01, "fault at {}", toy.t);
}

#[test]
fn an_unexpected_limit_switch_faults_and_reset_waits_for_its_release() {
    let mut c = controller();
    let mut toy = Toy::new();
    c.command(0.0, Command::Brace(BraceArgs::default()))
        .unwrap();
    assert!(run(&mut c, &mut toy, 60.0, |c| c.phase() == Phase::Braced));
    let mut frame = toy.step(&Setpoints::STOP);
    frame.side_limit_max[0] = true;
    c.step(frame.time_s, Input::Frame(&frame));
    assert_eq!(c.phase(), Phase::Fault);
    assert!(matches!(
        c.fault(),
        Some(FaultReason::UnexpectedLimit { .. })
    ));
    assert!(c.command(frame.time_s, Command::Reset).is_err());
    let frame = toy.step(&Setpoints::STOP);
    c.step(frame.time_s, Input::Frame(&frame));
    c.command(frame.time_s, Command::Reset).unwrap();
    // Still hard-braced: the worm gears held, so the robot settles back in Braced.
    assert_eq!(c.phase(), Phase::Braced);
}
