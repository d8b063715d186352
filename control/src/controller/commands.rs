//! Which command is valid in which phase, and what an accepted command starts. A refused command
//! changes nothing and names the current phase and the reason.

use stinger_proto::mission::{
    Command, DrillArgs, EventKind, GoalId, GoalOutcome, Phase, Rejection, RejectionCode, Verb,
};

use super::{Controller, FaultReason};
use stinger_proto::fleet::Supply;

/// The phases in which `verb` is accepted (for `reset`, the cause of a fault must also be gone).
pub fn valid_phases(verb: Verb) -> &'static [Phase] {
    use Phase::*;
    match verb {
        Verb::Open => &[Stowed, Open],
        Verb::Brace => &[Stowed, Held, Open],
        Verb::Drill => &[Braced],
        Verb::Release => &[Held, Open, Braced],
        // In `Held` nothing moves: an abort is accepted and changes nothing.
        Verb::Abort => &[
            Held,
            Opening,
            InitialBracing,
            HardBracing,
            HandingOver,
            DrillAligning,
            DrillApproaching,
            Drilling,
            DrillRetracting,
            Releasing,
        ],
        // An emergency stop is never refused.
        Verb::Estop => &Phase::ALL,
        Verb::Reset => &[EStop, Fault],
        // Cancel is checked against the running goal instead.
        Verb::Cancel => &Phase::ALL,
        // A holder's report is taken whatever the robot does: it is what the holder does.
        Verb::Holder => &Phase::ALL,
        // Not while anything moves (a support robot's hands near a moving leg or a turning bit).
        Verb::Resupply => &[Stowed, Held, Open, Braced, EStop, Fault],
    }
}

/// Refuses `verb` where it is not valid in the current phase.
pub fn check_phase(c: &Controller, verb: Verb) -> Result<(), Rejection> {
    if valid_phases(verb).contains(&c.phase) {
        Ok(())
    } else {
        Err(wrong_phase(c, verb))
    }
}

/// The share of a full grip a holder must report before `release` when one is required.
pub const FULL_GRIP: f64 = 0.99;

/// `release` with a holder required: refused while a leg is out or loaded and the latest
/// holder report is not a full grip (retracting would drop the robot).
fn check_held(c: &Controller) -> Result<(), Rejection> {
    if !c.holder_required || !super::start::leg_out_or_loaded(c) {
        return Ok(());
    }
    match c.holder.reported {
        Some(f) if f >= FULL_GRIP => Ok(()),
        reported => Err(reject(
            c,
            RejectionCode::NotHeld,
            format!(
                "`release` would drop the robot: a leg is out or loaded and {}; a holder must \
                 grip it and report load_fraction >= {FULL_GRIP} on cmd/holder first",
                match reported {
                    Some(f) => format!("the holder carries only {f:.2} of its load"),
                    None => "no holder has reported".to_string(),
                }
            ),
        )),
    }
}

fn check_capacity(c: &Controller, capacity: Option<f64>) -> Result<(), Rejection> {
    match capacity {
        Some(v) if !(v > 0.0 && v.is_finite()) => Err(invalid(
            c,
            "thrust_capacity_n",
            v,
            "a finite number > 0 N".into(),
        )),
        _ => Ok(()),
    }
}

fn reject(c: &Controller, code: RejectionCode, reason: String) -> Rejection {
    Rejection {
        code,
        phase: c.phase,
        reason,
    }
}

fn wrong_phase(c: &Controller, verb: Verb) -> Rejection {
    let allowed: Vec<&str> = valid_phases(verb).iter().map(|p| p.name()).collect();
    reject(
        c,
        RejectionCode::WrongPhase,
        format!(
            "`{verb}` is not valid in phase {}; valid in: {}",
            c.phase,
            allowed.join(", ")
        ),
    )
}

fn invalid(c: &Controller, field: &str, value: f64, allowed: String) -> Rejection {
    reject(
        c,
        RejectionCode::InvalidArgument,
        format!("{field} = {value} is out of range: allowed {allowed}"),
    )
}

fn check_side_targets(c: &Controller, targets: Option<[f64; 2]>) -> Result<[f64; 2], Rejection> {
    let Some(targets) = targets else {
        return Ok(c.config.open_angle_rad);
    };
    for (i, t) in targets.iter().enumerate() {
        let field = if i == 0 {
            "side_angle_target_rad[0]"
        } else {
            "side_angle_target_rad[1]"
        };
        if let Err(e) = c.config.check_side_target(field, *t, &c.spec) {
            return Err(reject(c, RejectionCode::InvalidArgument, e.to_string()));
        }
    }
    Ok(targets)
}

fn check_drill(c: &Controller, args: &DrillArgs) -> Result<(), Rejection> {
    let d = &c.spec.drill;
    if !(args.depth_m > 0.0 && args.depth_m <= d.stroke_m) {
        return Err(invalid(
            c,
            "depth_m",
            args.depth_m,
            format!("> 0 and <= the drill stroke {} m", d.stroke_m),
        ));
    }
    if !(args.thrust_n > c.config.bit_contact_n && args.thrust_n <= d.max_thrust_n) {
        return Err(invalid(
            c,
            "thrust_n",
            args.thrust_n,
            format!(
                "> bit_contact_n {} N and <= the drill's max thrust {} N",
                c.config.bit_contact_n, d.max_thrust_n
            ),
        ));
    }
    if let Some(a) = args.align_rad {
        if a.is_nan() || a.abs() > d.max_align_rad {
            return Err(invalid(
                c,
                "align_rad",
                a,
                format!("-{0} ..= {0} rad", d.max_align_rad),
            ));
        }
    }
    Ok(())
}

/// Whether the cause of `reason` is still present in the latest frame.
fn fault_persists(c: &Controller, reason: &FaultReason) -> Option<String> {
    // Nothing moves after a slip until someone holds the body again.
    if c.needs.iter().any(|n| n.supply == Supply::Hold) {
        return Some(
            "a slip began while nobody held the body: a deployment robot must grip it fully \
             first (need hold)"
                .into(),
        );
    }
    let frame = c.last_frame.as_ref()?;
    let stale = c.link_down || c.time_s - c.last_fresh_s > c.config.link_timeout_s;
    match reason {
        FaultReason::LinkLost { .. } if stale => Some("the backend link is still down".into()),
        FaultReason::SensorBad { .. } => c
            .monitor
            .check_values(frame, c.phase)
            .map(|f| format!("the sensor is still bad: {f}")),
        FaultReason::UnexpectedLimit { side, end, .. } => {
            let i = side.index();
            let pressed = match end {
                stinger_proto::mission::LimitEnd::Min => frame.side_limit_min[i],
                stinger_proto::mission::LimitEnd::Max => frame.side_limit_max[i],
            };
            pressed.then(|| format!("the {side} side joint's limit switch is still pressed"))
        }
        FaultReason::SupplyLow { .. } => c
            .monitor
            .check_supply(frame, c.phase)
            .map(|f| format!("the supply is still low: {f}")),
        FaultReason::Firmware { bit, .. } => super::start::firmware_bit_set(frame, *bit)
            .then(|| format!("the firmware still reports that {bit}")),
        FaultReason::Overload { leg, .. } => {
            let f = frame.leg_force_n[leg.index()];
            (f > c.config.safety_limit_n).then(|| {
                format!(
                    "the {leg} leg force {f:.0} N is still above the safety limit {} N",
                    c.config.safety_limit_n
                )
            })
        }
        _ => None,
    }
    .or_else(|| stale.then(|| "no fresh sensor frame: the backend link is down".to_string()))
}

/// Apply `command` to `c` at `time_s`.
pub fn apply(
    c: &mut Controller,
    time_s: f64,
    command: Command,
) -> Result<Option<GoalId>, Rejection> {
    let verb = command.verb();
    if let Command::Cancel(args) = command {
        return match c.goal {
            Some(goal) if goal.id == args.goal_id => {
                c.time_s = c.time_s.max(time_s);
                start_abort(c);
                Ok(None)
            }
            _ => Err(reject(
                c,
                RejectionCode::UnknownGoal,
                format!(
                    "{} is not running in phase {}{}",
                    args.goal_id,
                    c.phase,
                    c.goal
                        .map(|g| format!(" (the running goal is {})", g.id))
                        .unwrap_or_default()
                ),
            )),
        };
    }
    if !valid_phases(verb).contains(&c.phase) {
        return Err(wrong_phase(c, verb));
    }
    // Validate every argument before anything changes.
    let targets = match command {
        Command::Open(a) => Some(check_side_targets(c, a.side_angle_target_rad)?),
        Command::Brace(a) if matches!(c.phase, Phase::Stowed | Phase::Held) => {
            check_capacity(c, a.thrust_capacity_n)?;
            Some(check_side_targets(c, a.side_angle_target_rad)?)
        }
        Command::Brace(a) => {
            check_capacity(c, a.thrust_capacity_n)?;
            None
        }
        Command::Drill(ref a) => {
            check_drill(c, a)?;
            None
        }
        Command::Release => {
            check_held(c)?;
            None
        }
        _ => None,
    };
    if verb == Verb::Reset && c.phase == Phase::Fault {
        if let Some(reason) = c.fault.as_ref().and_then(|f| fault_persists(c, f)) {
            return Err(reject(c, RejectionCode::FaultPersists, reason));
        }
    }
    c.time_s = c.time_s.max(time_s);
    match command {
        Command::Open(_) => {
            c.side_targets_rad = targets.unwrap_or(c.config.open_angle_rad);
            let id = c.new_goal(Verb::Open, None);
            c.set_phase(Phase::Opening);
            Ok(Some(id))
        }
        Command::Brace(a) => {
            if let Some(t) = targets {
                c.side_targets_rad = t;
            }
            c.thrust_capacity_n = a.thrust_capacity_n.or(c.planned_thrust_capacity_n);
            let id = c.new_goal(Verb::Brace, None);
            if c.phase == Phase::Stowed || (c.phase == Phase::Held && !super::start::sides_open(c))
            {
                c.set_phase(Phase::Opening);
            } else {
                super::phases::start_bracing(c);
            }
            Ok(Some(id))
        }
        Command::Drill(args) => {
            let id = c.new_goal(Verb::Drill, Some(args));
            super::drilling::start(c);
            c.set_phase(Phase::DrillAligning);
            Ok(Some(id))
        }
        Command::Release => {
            let id = c.new_goal(Verb::Release, None);
            c.set_phase(Phase::Releasing);
            Ok(Some(id))
        }
        Command::Abort if c.phase == Phase::Held => Ok(None),
        Command::Abort => {
            start_abort(c);
            Ok(None)
        }
        Command::Estop => {
            if !matches!(c.phase, Phase::EStop | Phase::Fault) {
                c.finish_goal(GoalOutcome::Cancelled);
                c.set_phase(Phase::EStop);
            }
            Ok(None)
        }
        Command::Reset => {
            if c.phase == Phase::Fault {
                c.fault = None;
                c.emit(EventKind::FaultCleared);
            }
            c.monitor.clear();
            let rest = c.rest_phase();
            c.set_phase(rest);
            Ok(None)
        }
        Command::Cancel(_) => Ok(None),
    }
}

fn start_abort(c: &mut Controller) {
    c.finish_goal(GoalOutcome::Cancelled);
    c.set_phase(Phase::Aborting);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estop_is_valid_everywhere_and_reset_only_when_stopped() {
        for p in Phase::ALL {
            assert!(valid_phases(Verb::Estop).contains(&p));
            assert_eq!(
                valid_phases(Verb::Reset).contains(&p),
                matches!(p, Phase::EStop | Phase::Fault)
            );
        }
        assert_eq!(valid_phases(Verb::Drill), &[Phase::Braced]);
    }
}
