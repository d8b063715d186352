//! [`Trip`]: one drive from rest to rest in closed form, the profile [`crate::drive::Drive`]
//! steps through (accelerate at `accel_mps2` up to `max_speed_mps`, brake in time to stop):
//! how long it takes and when it passes a given station.

use crate::drive::DriveSpec;

/// A drive from `from_m` to `to_m`, starting at rest at `start_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trip {
    /// Where it starts, metres.
    pub from_m: f64,
    /// Where it stops, metres.
    pub to_m: f64,
    /// When it starts, seconds.
    pub start_s: f64,
    /// Its top speed on this trip (the limit, or the peak of a short trip), m/s.
    peak_mps: f64,
    accel_mps2: f64,
}

impl Trip {
    /// The trip `from_m` to `to_m` by `spec`, from `start_s`.
    pub fn new(spec: &DriveSpec, from_m: f64, to_m: f64, start_s: f64) -> Trip {
        let d = (to_m - from_m).abs();
        let v = spec.max_speed_mps.max(1e-6);
        let a = spec.accel_mps2;
        // A short trip never reaches the limit: it peaks where it must start braking.
        let peak_mps = if a > 0.0 { v.min((a * d).sqrt()) } else { v };
        Trip {
            from_m,
            to_m,
            start_s,
            peak_mps,
            accel_mps2: a,
        }
    }

    /// Its length, metres.
    pub fn length_m(&self) -> f64 {
        (self.to_m - self.from_m).abs()
    }

    /// Seconds from the start until it has covered `x_m` (0 to its length).
    pub fn time_to(&self, x_m: f64) -> f64 {
        let d = self.length_m();
        let x = x_m.clamp(0.0, d);
        let (v, a) = (self.peak_mps, self.accel_mps2);
        if d == 0.0 || v <= 0.0 {
            return 0.0;
        }
        if a <= 0.0 {
            return x / v;
        }
        let ramp_m = v * v / (2.0 * a);
        let ramp_s = v / a;
        let cruise_m = (d - 2.0 * ramp_m).max(0.0);
        if x <= ramp_m {
            (2.0 * x / a).sqrt()
        } else if x <= ramp_m + cruise_m {
            ramp_s + (x - ramp_m) / v
        } else {
            let left = (d - x).max(0.0);
            2.0 * ramp_s + cruise_m / v - (2.0 * left / a).sqrt()
        }
    }

    /// How long the whole trip takes, seconds.
    pub fn duration_s(&self) -> f64 {
        self.time_to(self.length_m())
    }

    /// When it ends, seconds.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s()
    }

    /// When it passes station `s_m` (clamped to the trip), seconds.
    pub fn time_at(&self, s_m: f64) -> f64 {
        self.start_s + self.time_to((s_m - self.from_m).abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drive::{Drive, DriveStep};

    #[test]
    fn the_closed_form_matches_the_stepped_drive() {
        for (d, v, a) in [
            (30.0, 0.5, 0.5),
            (0.2, 0.5, 0.5),
            (100.0, 1.5, 0.2),
            (12.0, 0.5, 0.0),
        ] {
            let spec = DriveSpec {
                max_speed_mps: v,
                accel_mps2: a,
                ..DriveSpec::default()
            };
            let trip = Trip::new(&spec, 5.0, 5.0 + d, 0.0);
            let mut drive = Drive::new(spec, 5.0);
            drive.go_to(5.0 + d);
            let (dt, mut t) = (0.001, 0.0);
            while drive.step(dt, false) != DriveStep::Arrived {
                t += dt;
            }
            let want = trip.duration_s();
            assert!(
                (t - want).abs() < 0.02 * want + 0.05,
                "{d} m: stepped {t}, closed {want}"
            );
            // Halfway is halfway in time for a symmetric profile.
            assert!((trip.time_to(d / 2.0) - want / 2.0).abs() < 1e-9);
        }
        let back = Trip::new(&DriveSpec::default(), 10.0, 0.0, 4.0);
        assert_eq!(back.time_at(10.0), 4.0);
        assert!((back.end_s() - back.time_at(0.0)).abs() < 1e-12);
        assert!(back.time_at(5.0) > 4.0 && back.time_at(5.0) < back.end_s());
    }
}
