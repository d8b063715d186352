//! [`Drive`]: the simple kinematic model both fleet robots move by: a position along the tunnel
//! axis, a speed limit, an optional acceleration limit (braking in time to stop at the target),
//! and a battery that drains per metre driven. Stepped with `dt`; no clock.

use serde::{Deserialize, Serialize};
use stinger_proto::zone::lease::{LeaseAnswer, LeaseRequest};

use crate::traffic::lanes::{Granted, Lanes};

/// Distance within which a robot counts as at its target, metres.
pub const ARRIVE_TOL_M: f64 = 1e-3;

/// The drive's limits and battery.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// Top speed, m/s.
    pub max_speed_mps: f64,
    /// Acceleration and braking, m/s^2; 0 means the speed changes at once.
    pub accel_mps2: f64,
    /// Battery capacity, Wh.
    pub battery_wh: f64,
    /// Energy per metre driven, Wh.
    pub drain_wh_per_m: f64,
    /// Energy per second while idle or holding, Wh.
    pub drain_wh_per_s: f64,
    /// Charging power at the depot, W (0: no charger).
    pub charge_w: f64,
}

impl Default for DriveSpec {
    fn default() -> Self {
        DriveSpec {
            max_speed_mps: 0.5,
            accel_mps2: 0.5,
            battery_wh: 2000.0,
            drain_wh_per_m: 0.5,
            drain_wh_per_s: 0.005,
            charge_w: 500.0,
        }
    }
}

impl DriveSpec {
    /// Checks each field, naming the one out of range.
    pub fn validate(&self) -> Result<(), String> {
        let check = |name: &str, v: f64, lo: f64, hi: f64| {
            stinger_proto::range::within(v, lo, hi)
                .map_err(|allowed| format!("{name} = {v} is out of range; allowed {allowed}"))
        };
        check("max_speed_mps", self.max_speed_mps, 1e-3, 20.0)?;
        check("accel_mps2", self.accel_mps2, 0.0, 50.0)?;
        check("battery_wh", self.battery_wh, 1e-3, 1e7)?;
        check("drain_wh_per_m", self.drain_wh_per_m, 0.0, 1e4)?;
        check("drain_wh_per_s", self.drain_wh_per_s, 0.0, 1e4)?;
        check("charge_w", self.charge_w, 0.0, 1e7)
    }
}

/// Where the robot is and how it moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Drive {
    /// Its limits.
    pub spec: DriveSpec,
    /// Position along the tunnel, metres.
    pub station_m: f64,
    /// Signed speed along the tunnel, m/s.
    pub speed_mps: f64,
    /// Where it drives to, if anywhere.
    pub target_m: Option<f64>,
    /// Energy left, Wh.
    pub battery_wh: f64,
    /// Metres driven in all.
    pub odometer_m: f64,
    /// The lane zones it holds to drive, when its robot reserves them (`None`: it drives as if
    /// it were alone in the drift).
    #[serde(skip)]
    #[cfg_attr(feature = "schema", schemars(skip))]
    pub lanes: Option<Lanes>,
    /// A drive refused for want of its zones: the next step says it.
    #[serde(skip)]
    #[cfg_attr(feature = "schema", schemars(skip))]
    refused: Option<String>,
}

/// What one step of the drive did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DriveStep {
    /// Not driving.
    Still,
    /// Still on the way.
    Moving,
    /// Reached the target this step.
    Arrived,
    /// The battery ran out on the way: stopped.
    BatteryEmpty,
    /// The zones of its way were not granted: it did not start (why, in words).
    NoWay(String),
}

impl Drive {
    /// A drive at `station_m` with a full battery.
    pub fn new(spec: DriveSpec, station_m: f64) -> Drive {
        Drive {
            battery_wh: spec.battery_wh,
            spec,
            station_m,
            speed_mps: 0.0,
            target_m: None,
            odometer_m: 0.0,
            lanes: None,
            refused: None,
        }
    }

    /// The same drive, holding the lane zones of `lanes` before it moves.
    pub fn with_lanes(mut self, lanes: Lanes) -> Drive {
        self.lanes = Some(lanes);
        self
    }

    /// True while it waits for the zones of its way before it starts.
    pub fn waiting_for_way(&self) -> bool {
        self.lanes.as_ref().is_some_and(Lanes::waiting)
    }

    /// The lane zones it holds, by name (empty when it reserves none).
    pub fn zones_held(&self) -> Vec<String> {
        self.lanes.as_ref().map(Lanes::held).unwrap_or_default()
    }

    /// What its shell must do with its leases (taken).
    pub fn take_lease_requests(&mut self) -> Vec<LeaseRequest> {
        self.lanes
            .as_mut()
            .map(Lanes::take_requests)
            .unwrap_or_default()
    }

    /// The shell's answer to a claim: the drive starts, or its next step says why not.
    pub fn lease_answer(&mut self, answer: &LeaseAnswer) {
        match self.lanes.as_mut().and_then(|l| l.answer(answer)) {
            Some(Granted::Drive(target_m)) => self.target_m = Some(target_m),
            Some(Granted::Refused(why)) => self.refused = Some(why),
            None => {}
        }
    }

    /// The battery's charge, 0 to 1.
    pub fn battery_fraction(&self) -> f64 {
        (self.battery_wh / self.spec.battery_wh).clamp(0.0, 1.0)
    }

    /// Starts driving to `target_m`; with lanes, once the zones of the way are held.
    pub fn go_to(&mut self, target_m: f64) {
        self.refused = None;
        let station_m = self.station_m;
        let may_start = self
            .lanes
            .as_mut()
            .is_none_or(|l| l.want(station_m, target_m));
        self.target_m = may_start.then_some(target_m);
    }

    /// Stops where it is (at once: a halt, not a planned stop); with lanes, a claim asked is
    /// given up and the zones behind let go.
    pub fn halt(&mut self) {
        self.target_m = None;
        self.speed_mps = 0.0;
        let station_m = self.station_m;
        if let Some(l) = self.lanes.as_mut() {
            l.give_up(station_m);
        }
    }

    /// True at `station_m` (within [`ARRIVE_TOL_M`]).
    pub fn is_at(&self, station_m: f64) -> bool {
        (self.station_m - station_m).abs() <= ARRIVE_TOL_M
    }

    /// Advances `dt_s`; `charging` adds the depot charger's power when standing still.
    pub fn step(&mut self, dt_s: f64, charging: bool) -> DriveStep {
        if let Some(why) = self.refused.take() {
            return DriveStep::NoWay(why);
        }
        let step = self.step_kinematics(dt_s, charging);
        let (station_m, target_m) = (self.station_m, self.target_m);
        if let Some(l) = self.lanes.as_mut() {
            l.at(station_m, target_m);
        }
        step
    }

    fn step_kinematics(&mut self, dt_s: f64, charging: bool) -> DriveStep {
        let dt = dt_s.max(0.0);
        let Some(target) = self.target_m else {
            self.battery_wh = (self.battery_wh - self.spec.drain_wh_per_s * dt).max(0.0);
            if charging {
                self.battery_wh =
                    (self.battery_wh + self.spec.charge_w * dt / 3600.0).min(self.spec.battery_wh);
            }
            return DriveStep::Still;
        };
        if self.battery_wh <= 0.0 {
            self.halt();
            return DriveStep::BatteryEmpty;
        }
        let to_go = target - self.station_m;
        if to_go.abs() <= ARRIVE_TOL_M {
            self.station_m = target;
            self.halt();
            return DriveStep::Arrived;
        }
        let dir = to_go.signum();
        let v_max = self.spec.max_speed_mps;
        let a = self.spec.accel_mps2;
        // The speed from which it can still stop at the target, and the step's change.
        let v_stop = if a > 0.0 {
            (2.0 * a * to_go.abs()).sqrt()
        } else {
            f64::INFINITY
        };
        let wanted = v_max.min(v_stop);
        let v_now = self.speed_mps * dir;
        let v_next = if a > 0.0 {
            (v_now + a * dt).min(wanted).max(0.0)
        } else {
            wanted
        };
        let mut step = 0.5 * (v_now.max(0.0) + v_next) * dt;
        if a == 0.0 {
            step = v_next * dt;
        }
        // Ramps at the end of a trip are cut short rather than crawl: the last bit is taken
        // when it is shorter than the step.
        let arrived = step >= to_go.abs() - ARRIVE_TOL_M;
        let step = if arrived {
            to_go.abs()
        } else {
            step.min(to_go.abs())
        };
        self.station_m += dir * step;
        self.odometer_m += step;
        self.battery_wh = (self.battery_wh - self.spec.drain_wh_per_m * step).max(0.0);
        if arrived {
            self.station_m = target;
            self.halt();
            return DriveStep::Arrived;
        }
        self.speed_mps = dir * v_next;
        DriveStep::Moving
    }
}
