//! Test-only fault injection into a simulated Stinger's world over the network (issue 19: a slip
//! while nobody holds the body, in a real campaign).
//!
//! **Only the end-to-end tests' agent program has it**: `stinger-agent-under-test` (this crate's
//! binary) takes `--test-fault-slip ID:LEG@DEPTH_MM` and, if its `--id` is `ID` (a campaign's
//! launcher gives every Stinger the same extra flags), wraps its simulator backend in a
//! [`SlipAtDepth`] (through `stinger_agent::cli::main_with`'s hook). The shipped `stinger-agent`
//! has no such flag, key or code path, so no configuration, campaign or network message can
//! reach it in production; the test program also refuses it with `--zenoh-config` (secure
//! mode) or `--config`, and on any backend but the simulator.
//!
//! The fault: once per agent run, the first time the simulated bit is turning with the hole
//! (ground truth) at least `DEPTH_MM` deep, the rock under that leg's tip crumbles
//! (`stinger_sim::FaultKind::TipSlip`: it recedes 10 mm and its friction falls to a tenth).
//! `--test-fault-log FILE` writes what the world saw ([`SlipLog`], JSON) when the slip starts,
//! every 0.5 s of simulated time while nobody holds the body, and when a holder grips fully:
//! how far the body moved meanwhile, the legs' forces, when the bit stopped.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use stinger_control::backend::{Backend, BackendError, LinkCounters, LinkHealth, SensorTraits};
use stinger_control::sim_backend::SimBackend;
use stinger_control::sim_world::SimWorld;
use stinger_proto::{HolderReport, Leg, SensorFrame, Setpoints};
use stinger_sim::FaultKind;

/// The flag that arms the slip.
pub const SLIP_FLAG: &str = "--test-fault-slip";
/// The flag naming the log file.
pub const LOG_FLAG: &str = "--test-fault-log";

/// How far the rock recedes under the tip.
const CRUMBLE_M: f64 = 0.01;
/// A holder carrying this share of the body grips it fully (as the controller counts it).
const FULL_GRIP: f64 = 0.99;
/// How often the log is written while nobody holds the body, simulated seconds.
const LOG_EVERY_S: f64 = 0.5;

/// Which Stinger's tip slips, and at what depth of the hole.
#[derive(Debug, Clone, PartialEq)]
pub struct SlipSpec {
    /// The Stinger (its `--id`).
    pub stinger: String,
    /// The leg whose rock crumbles.
    pub leg: Leg,
    /// The hole's depth at which it does, metres.
    pub at_depth_m: f64,
}

impl SlipSpec {
    /// Parses `ID:LEG@DEPTH_MM` (`s1:right@5`): a Stinger, a leg name and a depth in (0, 300]
    /// mm.
    pub fn parse(text: &str) -> Result<Self, String> {
        let expected =
            || format!("{SLIP_FLAG} {text:?}: expected ID:LEG@DEPTH_MM, e.g. s1:right@5");
        let (stinger, rest) = text.split_once(':').ok_or_else(expected)?;
        let (leg, mm) = rest.split_once('@').ok_or_else(expected)?;
        if stinger.is_empty() {
            return Err(expected());
        }
        let leg = Leg::ALL
            .into_iter()
            .find(|l| l.name() == leg)
            .ok_or_else(|| format!("{SLIP_FLAG}: leg {leg:?}; allowed central, left, right"))?;
        let mm: f64 = mm
            .parse()
            .map_err(|_| format!("{SLIP_FLAG}: depth {mm:?} is not a number of millimetres"))?;
        if !(mm > 0.0 && mm <= 300.0) {
            return Err(format!(
                "{SLIP_FLAG}: depth {mm} mm is out of range; allowed (0, 300]"
            ));
        }
        Ok(Self {
            stinger: stinger.to_string(),
            leg,
            at_depth_m: mm / 1000.0,
        })
    }
}

/// What the simulated world saw of the slip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlipLog {
    /// The leg whose rock crumbled.
    pub leg: Leg,
    /// Simulated time of the slip, s.
    pub slipped_at_s: f64,
    /// The hole's true depth then, m.
    pub depth_m: f64,
    /// The body's pose then (x, y, yaw).
    pub pose_at_slip: [f64; 3],
    /// How long after the slip the bit stopped turning, s (`None`: still turning).
    pub bit_stopped_after_s: Option<f64>,
    /// The farthest the body's centre moved from where it was at the slip while no holder
    /// gripped it fully, m.
    pub moved_unheld_m: f64,
    /// Each leg's smallest axial force while nobody held the body, N.
    pub min_leg_force_unheld_n: [f64; 3],
    /// Each leg's axial force at the last log, N.
    pub leg_force_n: [f64; 3],
    /// Simulated time a holder gripped it fully after the slip (`None`: not yet).
    pub held_at_s: Option<f64>,
}

/// A simulator backend that makes one tip slip at a depth (see the module's notes).
pub struct SlipAtDepth {
    inner: SimBackend,
    spec: SlipSpec,
    log_path: Option<PathBuf>,
    log: Option<SlipLog>,
    logged_at_s: f64,
}

impl SlipAtDepth {
    /// `inner`, armed with `spec`, logging to `log_path`.
    pub fn new(inner: SimBackend, spec: SlipSpec, log_path: Option<PathBuf>) -> Self {
        Self {
            inner,
            spec,
            log_path,
            log: None,
            logged_at_s: 0.0,
        }
    }

    fn write_log(&mut self) {
        let (Some(path), Some(log)) = (&self.log_path, &self.log) else {
            return;
        };
        self.logged_at_s = log.held_at_s.unwrap_or(self.inner.simulator().time_s());
        match serde_json::to_string_pretty(log) {
            // Written whole, then renamed: a reader never sees half a file.
            Ok(text) => {
                let tmp = path.with_extension("tmp");
                if std::fs::write(&tmp, text).is_ok() {
                    let _ = std::fs::rename(&tmp, path);
                }
            }
            Err(e) => eprintln!("test fault log: {e}"),
        }
    }

    /// After each step: fire the slip when due, then follow the body until a holder grips.
    fn watch(&mut self) {
        let sim = self.inner.simulator();
        let truth = *sim.truth();
        let held = sim.holder_load_fraction() >= FULL_GRIP;
        let Some(log) = &mut self.log else {
            if truth.drill_spinning && truth.drill_depth_m >= self.spec.at_depth_m && !held {
                self.inner.inject(FaultKind::TipSlip {
                    leg: self.spec.leg,
                    depth_m: CRUMBLE_M,
                });
                eprintln!(
                    "TEST FAULT: the rock under the {} tip crumbles at {:.1} mm of the hole \
                     (t = {:.2} s)",
                    self.spec.leg.name(),
                    truth.drill_depth_m * 1e3,
                    truth.time_s
                );
                self.log = Some(SlipLog {
                    leg: self.spec.leg,
                    slipped_at_s: truth.time_s,
                    depth_m: truth.drill_depth_m,
                    pose_at_slip: [truth.pose.x_m, truth.pose.y_m, truth.pose.yaw_rad],
                    bit_stopped_after_s: None,
                    moved_unheld_m: 0.0,
                    min_leg_force_unheld_n: truth.leg_axial_force_n,
                    leg_force_n: truth.leg_axial_force_n,
                    held_at_s: None,
                });
                self.write_log();
            }
            return;
        };
        if log.held_at_s.is_some() {
            return;
        }
        if !truth.drill_spinning && log.bit_stopped_after_s.is_none() {
            log.bit_stopped_after_s = Some(truth.time_s - log.slipped_at_s);
        }
        log.leg_force_n = truth.leg_axial_force_n;
        if held {
            log.held_at_s = Some(truth.time_s);
            self.write_log();
            return;
        }
        let [x, y, _] = log.pose_at_slip;
        let moved = (truth.pose.x_m - x).hypot(truth.pose.y_m - y);
        log.moved_unheld_m = log.moved_unheld_m.max(moved);
        for (min, f) in log
            .min_leg_force_unheld_n
            .iter_mut()
            .zip(truth.leg_axial_force_n)
        {
            *min = min.min(f);
        }
        if truth.time_s - self.logged_at_s >= LOG_EVERY_S {
            self.write_log();
        }
    }
}

impl Backend for SlipAtDepth {
    fn configure(&mut self) -> Result<SensorTraits, BackendError> {
        self.inner.configure()
    }
    fn activate(&mut self) -> Result<(), BackendError> {
        self.inner.activate()
    }
    fn read(&mut self) -> Result<Option<SensorFrame>, BackendError> {
        let frame = self.inner.read()?;
        self.watch();
        Ok(frame)
    }
    fn write(&mut self, setpoints: &Setpoints) -> Result<(), BackendError> {
        self.inner.write(setpoints)
    }
    fn deactivate(&mut self) -> Result<(), BackendError> {
        self.inner.deactivate()
    }
    fn on_error(&mut self) {
        self.inner.on_error()
    }
    fn estop(&mut self) -> Result<(), BackendError> {
        self.inner.estop()
    }
    fn clear_estop(&mut self) -> Result<(), BackendError> {
        self.inner.clear_estop()
    }
    fn link_health(&self) -> LinkHealth {
        self.inner.link_health()
    }
    fn link_counters(&self) -> LinkCounters {
        self.inner.link_counters()
    }
    fn holder(&mut self, request: Option<f64>) -> Option<HolderReport> {
        self.inner.holder(request)
    }
    fn take_holder_report(&mut self, report: HolderReport) -> bool {
        self.inner.take_holder_report(report)
    }
    fn forget_holder(&mut self) -> bool {
        self.inner.forget_holder()
    }
    fn sim_world(&mut self) -> Option<&mut dyn SimWorld> {
        self.inner.sim_world()
    }
}

/// The agent's own command line, and the slip armed for it with its log file, if any.
pub type Split = (Vec<std::ffi::OsString>, Option<(SlipSpec, Option<PathBuf>)>);

/// The test agent's command line split: the agent's own flags, and the slip and its log if
/// asked for this agent's `--id`. Refused (the reason): a slip in secure mode
/// (`--zenoh-config`), with a `--config` file (which could name one), or on another backend
/// than the simulator.
pub fn split_command_line(args: Vec<std::ffi::OsString>) -> Result<Split, String> {
    let mut rest = Vec::new();
    let (mut slip, mut log) = (None, None);
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        let text = a.to_string_lossy().to_string();
        let (flag, inline) = match text.split_once('=') {
            Some((f, v)) if f == SLIP_FLAG || f == LOG_FLAG => (f.to_string(), Some(v.to_string())),
            _ => (text.clone(), None),
        };
        if flag != SLIP_FLAG && flag != LOG_FLAG {
            rest.push(a);
            continue;
        }
        let value = match inline {
            Some(v) => v,
            None => it
                .next()
                .map(|v| v.to_string_lossy().to_string())
                .ok_or_else(|| format!("{flag} needs a value"))?,
        };
        if flag == SLIP_FLAG {
            slip = Some(SlipSpec::parse(&value)?);
        } else {
            log = Some(PathBuf::from(value));
        }
    }
    let Some(slip) = slip else {
        if log.is_some() {
            return Err(format!("{LOG_FLAG} without {SLIP_FLAG}"));
        }
        return Ok((rest, None));
    };
    let text: Vec<String> = rest
        .iter()
        .map(|a| a.to_string_lossy().to_string())
        .collect();
    let has = |flag: &str| {
        text.iter()
            .any(|a| a == flag || a.starts_with(&format!("{flag}=")))
    };
    if has("--zenoh-config") {
        return Err(format!(
            "{SLIP_FLAG} is refused in secure mode (--zenoh-config): a test fault never runs on \
             a fleet with real credentials"
        ));
    }
    if has("--config") {
        return Err(format!(
            "{SLIP_FLAG} is refused with --config: give the flags"
        ));
    }
    if text
        .windows(2)
        .any(|w| w[0] == "--backend" && w[1] != "sim")
        || text
            .iter()
            .any(|a| a.starts_with("--backend=") && a != "--backend=sim")
    {
        return Err(format!("{SLIP_FLAG} needs the simulator backend"));
    }
    let id = text
        .windows(2)
        .find(|w| w[0] == "--id")
        .map(|w| w[1].clone())
        .or_else(|| {
            text.iter()
                .find_map(|a| a.strip_prefix("--id=").map(str::to_string))
        });
    if id.as_deref() != Some(slip.stinger.as_str()) {
        return Ok((rest, None));
    }
    Ok((rest, Some((slip, log))))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn os(args: &[&str]) -> Vec<std::ffi::OsString> {
        args.iter().map(Into::into).collect()
    }

    #[test]
    fn the_slip_flags_are_taken_out_and_checked() {
        let (rest, slip) = split_command_line(os(&[
            "agent",
            "--id",
            "s1",
            "--test-fault-slip",
            "s1:right@5",
            "--test-fault-log=/tmp/x.json",
        ]))
        .unwrap();
        assert_eq!(rest, os(&["agent", "--id", "s1"]));
        let (spec, log) = slip.unwrap();
        assert_eq!(spec.leg, Leg::Right);
        assert!((spec.at_depth_m - 0.005).abs() < 1e-12);
        assert_eq!(log, Some(PathBuf::from("/tmp/x.json")));
        let (rest, slip) = split_command_line(os(&["agent", "--id", "s1"])).unwrap();
        assert_eq!((rest.len(), slip), (3, None));
        // Another Stinger's slip: taken out, not armed here.
        let (rest, slip) =
            split_command_line(os(&["agent", "--id=s2", "--test-fault-slip", "s1:left@3"]))
                .unwrap();
        assert_eq!((rest, slip), (os(&["agent", "--id=s2"]), None));
        for (bad, words) in [
            (
                &["a", "--test-fault-slip", "s1:knee@5"][..],
                "allowed central",
            ),
            (&["a", "--test-fault-slip", "s1:right@0"], "out of range"),
            (&["a", "--test-fault-slip", "s1:right"], "ID:LEG@DEPTH_MM"),
            (&["a", "--test-fault-slip", "right@5"], "ID:LEG@DEPTH_MM"),
            (&["a", "--test-fault-slip"], "needs a value"),
            (&["a", "--test-fault-log", "f"], "without"),
            (
                &[
                    "a",
                    "--zenoh-config",
                    "z.json5",
                    "--test-fault-slip",
                    "s1:left@3",
                ],
                "secure mode",
            ),
            (
                &["a", "--config", "c.toml", "--test-fault-slip", "s1:left@3"],
                "--config",
            ),
            (
                &["a", "--backend", "serial", "--test-fault-slip", "s1:left@3"],
                "simulator",
            ),
        ] {
            let e = split_command_line(os(bad)).unwrap_err();
            assert!(e.contains(words), "{bad:?}: {e}");
        }
    }
}
