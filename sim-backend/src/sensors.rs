//! The sensor model: turns the ground truth into a [`SensorFrame`] with seeded noise, bias,
//! quantisation and the active sensor faults. Every random draw comes from one ChaCha stream, in a
//! fixed order, so a seed fixes every frame bit for bit.

use rand::distributions::{Distribution, Uniform};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use stinger_proto::{Consumables, DrillReading, ImuReading, SensorFrame};

use crate::scenario::SensorSpec;
use crate::truth::GroundTruth;

/// How a force sensor misbehaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum ForceFault {
    /// Healthy.
    #[default]
    None,
    /// Reads 0.
    Dropout,
    /// Repeats its last reading.
    Frozen,
    /// Reads NaN.
    Nan,
}

/// `x.round()` (half away from zero), bit for bit, without a call: on the x86-64 baseline
/// `f64::round` is a libm call, six of them a step (and a saturating `as i64` costs several
/// instructions more than the two additions here).
fn round(x: f64) -> f64 {
    /// 2^52: from here on every double is an integer.
    const WHOLE: f64 = 4_503_599_627_370_496.0;
    let a = x.abs();
    // NaN and the infinities come back as they are.
    if a >= WHOLE || a.is_nan() {
        return x;
    }
    // Adding 2^52 rounds `a` to the nearest integer, ties to even (exact below 2^52); a tie
    // that went down to the even neighbour is half away from zero one more.
    let nearest = (a + WHOLE) - WHOLE;
    let rounded = if a - nearest == 0.5 {
        nearest + 1.0
    } else {
        nearest
    };
    // Keeps the sign of a zero result, as `round` does (-0.3 rounds to -0.0).
    rounded.copysign(x)
}

/// Sensor state: the noise stream, the faults, the last readings (the imperfections
/// themselves, [`SensorSpec`], are the model's).
#[derive(Debug, Clone)]
pub(crate) struct SensorModel {
    rng: ChaCha8Rng,
    /// Per force sensor (central, left, right, bit).
    pub force_fault: [ForceFault; 4],
    last_force: [f64; 4],
    /// Encoder glitch per side: (offset, until time).
    pub glitch: [Option<(f64, f64)>; 2],
    /// The uniform noises in use, by their half-width's bits: `gen_range(-n..=n)` is
    /// `Uniform::new_inclusive(-n, n).sample` (the same draw), and making one costs as much as
    /// drawing from it.
    encoder_noise: Option<(u64, Uniform<f64>)>,
    imu_noise: Option<(u64, Uniform<f64>)>,
}

/// The draw of `rng.gen_range(-n..=n)`, from the noise kept in `cache` while `n` is the same.
fn uniform_noise(cache: &mut Option<(u64, Uniform<f64>)>, rng: &mut ChaCha8Rng, n: f64) -> f64 {
    let u = match *cache {
        Some((bits, u)) if bits == n.to_bits() => u,
        _ => {
            let u = Uniform::new_inclusive(-n, n);
            *cache = Some((n.to_bits(), u));
            u
        }
    };
    u.sample(rng)
}

impl SensorModel {
    pub(crate) fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            force_fault: [ForceFault::None; 4],
            last_force: [0.0; 4],
            glitch: [None; 2],
            encoder_noise: None,
            imu_noise: None,
        }
    }

    fn quantise(x: f64, step: f64) -> f64 {
        if step > 0.0 {
            round(x / step) * step
        } else {
            x
        }
    }

    fn force(&mut self, spec: &SensorSpec, i: usize, true_n: f64) -> f64 {
        let noise: f64 = self.rng.sample(StandardNormal);
        let raw = true_n + spec.force_bias_n[i] + spec.force_noise_n * noise;
        let out = match self.force_fault[i] {
            ForceFault::None => raw,
            ForceFault::Dropout => 0.0,
            ForceFault::Frozen => self.last_force[i],
            ForceFault::Nan => f64::NAN,
        };
        self.last_force[i] = out;
        out
    }

    /// The frame the robot's sensors report for this truth.
    #[cfg(test)]
    pub(crate) fn read(
        &mut self,
        spec: &SensorSpec,
        t: &GroundTruth,
        limits: (f64, f64),
    ) -> SensorFrame {
        let mut frame = SensorFrame::default();
        self.read_into(spec, t, limits, &mut frame);
        frame
    }

    /// The frame the robot's sensors report for this truth, written into `out` (the state's
    /// own frame: a step builds it in place rather than copying 200 bytes about).
    pub(crate) fn read_into(
        &mut self,
        spec: &SensorSpec,
        t: &GroundTruth,
        limits: (f64, f64),
        out: &mut SensorFrame,
    ) {
        let mut leg_force_n = [0.0; 3];
        for (i, f) in leg_force_n.iter_mut().enumerate() {
            *f = self.force(spec, i, t.leg_axial_force_n[i]);
        }
        let bit_force_n = self.force(spec, 3, t.bit_force_n);
        let mut side_angle_rad = [0.0; 2];
        for (i, a) in side_angle_rad.iter_mut().enumerate() {
            let n = spec.encoder_noise_rad;
            let noise = if n > 0.0 {
                uniform_noise(&mut self.encoder_noise, &mut self.rng, n)
            } else {
                0.0
            };
            let mut r = Self::quantise(t.side_angle_rad[i] + noise, spec.encoder_resolution_rad);
            if let Some((off, until)) = self.glitch[i] {
                if t.time_s < until {
                    r += off;
                } else {
                    self.glitch[i] = None;
                }
            }
            *a = r;
        }
        let res = spec.length_resolution_m;
        let mut leg_length_m = [0.0; 3];
        for (i, l) in leg_length_m.iter_mut().enumerate() {
            *l = Self::quantise(t.actuator_length_m[i], res);
        }
        let (lo, hi) = limits;
        let volts = t.supply_voltage_v;
        let vn: f64 = self.rng.sample(StandardNormal);
        // Drawn last, and only when fitted, so scenarios without an IMU keep their noise stream.
        let imu = spec.imu.then(|| {
            let n = spec.imu_noise_rad;
            let noise = if n > 0.0 {
                uniform_noise(&mut self.imu_noise, &mut self.rng, n)
            } else {
                0.0
            };
            ImuReading {
                attitude_rad: t.pose.yaw_rad + noise,
                rate_rad_per_s: t.yaw_rate_rad_s,
            }
        });
        *out = SensorFrame {
            time_s: t.time_s,
            leg_force_n,
            leg_length_m,
            side_angle_rad,
            side_limit_min: t.side_angle_rad.map(|a| a <= lo + 1.0e-3),
            side_limit_max: t.side_angle_rad.map(|a| a >= hi - 1.0e-3),
            drill: DrillReading {
                align_angle_rad: t.drill_align_rad,
                extension_m: Self::quantise(t.drill_extension_m, res),
                bit_force_n,
                spinning: t.drill_spinning,
                depth_m: t.drill_depth_m,
            },
            supply_voltage_v: (volts + spec.voltage_noise_v * vn).max(0.0),
            energy_used_j: t.energy_used_j,
            consumables: Some(Consumables {
                battery_energy_j: t.battery_energy_j,
                drilling_fluid_l: t.drilling_fluid_l,
                bit_wear: t.bit_wear,
            }),
            imu,
            firmware: Default::default(),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kept_uniform_noise_draws_what_gen_range_draws() {
        let mut a = ChaCha8Rng::seed_from_u64(7);
        let mut b = a.clone();
        let mut cache = None;
        for (k, n) in [0.008, 0.008, 0.002, 0.5, 0.008]
            .into_iter()
            .cycle()
            .take(5000)
            .enumerate()
        {
            let kept = uniform_noise(&mut cache, &mut a, n);
            let fresh: f64 = b.gen_range(-n..=n);
            assert_eq!(kept.to_bits(), fresh.to_bits(), "draw {k}, n = {n}");
        }
    }

    #[test]
    fn the_quick_round_is_f64_round_bit_for_bit() {
        let mut probes = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            0.49999999999999994,
            -0.49999999999999994,
            4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
            -0.3,
            0.3,
        ];
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..200_000 {
            // A spread of magnitudes, signs and fractions (xorshift).
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            probes.push(v);
            probes.push((x % 20_000) as f64 / 8.0 - 1250.0);
        }
        for v in probes {
            let (quick, libm) = (round(v), v.round());
            if v.is_nan() {
                assert!(quick.is_nan() && libm.is_nan());
            } else {
                assert_eq!(quick.to_bits(), libm.to_bits(), "{v:e}");
            }
        }
    }
}
