//! Scaling between protocol v1's integers and the SI types the controller uses.
//!
//! Out-of-range values saturate at the wire type's limits (a speed beyond 327 mm/s is not a
//! command any of the robot's actuators can follow; the controller never asks for one).

use crate::serial::message::{
    setpoint_flags as sf, status_bits as sb, WireSetpoints, WireTelemetry,
};
use crate::{DrillReading, RobotSpec, SensorFrame, Setpoints};

/// Side joint encoder counts per radian of joint output (after the 80:1 gearbox).
pub const COUNTS_PER_RAD: f64 = 1000.0;

fn sat_i16(v: f64) -> i16 {
    // `as` saturates and maps NaN to 0 (stop), which is what a bad number should do here.
    v.round() as i16
}

fn sat_i32(v: f64) -> i32 {
    v.round() as i32
}

/// The setpoints as the firmware receives them.
pub fn setpoints_to_wire(s: &Setpoints) -> WireSetpoints {
    let mut flags = 0;
    let mut side_target_counts = [0; 2];
    for (i, target) in s.side_angle_target_rad.iter().enumerate() {
        if let Some(a) = target {
            side_target_counts[i] = sat_i32(a * COUNTS_PER_RAD);
            flags |= if i == 0 {
                sf::DRIVE_LEFT
            } else {
                sf::DRIVE_RIGHT
            };
        }
    }
    let drill_align_mrad = match s.drill_align_target_rad {
        Some(a) => {
            flags |= sf::DRIVE_ALIGN;
            sat_i16(a * 1e3)
        }
        None => 0,
    };
    if s.drill_spin {
        flags |= sf::SPIN;
    }
    WireSetpoints {
        leg_velocity: s.leg_velocity_mps.map(|v| sat_i16(v * 1e5)),
        side_target_counts,
        drill_align_mrad,
        drill_velocity: sat_i16(s.drill_velocity_mps * 1e5),
        flags,
    }
}

/// The setpoints the firmware acts on, back in SI (for the emulator).
pub fn setpoints_from_wire(w: &WireSetpoints) -> Setpoints {
    let drive =
        |bit: u8, counts: i32| (w.flags & bit != 0).then(|| f64::from(counts) / COUNTS_PER_RAD);
    Setpoints {
        leg_velocity_mps: w.leg_velocity.map(|v| f64::from(v) * 1e-5),
        side_angle_target_rad: [
            drive(sf::DRIVE_LEFT, w.side_target_counts[0]),
            drive(sf::DRIVE_RIGHT, w.side_target_counts[1]),
        ],
        drill_align_target_rad: (w.flags & sf::DRIVE_ALIGN != 0)
            .then(|| f64::from(w.drill_align_mrad) * 1e-3),
        drill_velocity_mps: f64::from(w.drill_velocity) * 1e-5,
        drill_spin: w.flags & sf::SPIN != 0,
    }
}

/// A sensor frame as the firmware reports it (for the emulator). Drilled depth, energy and
/// consumables are not measured by the firmware and are not sent.
pub fn telemetry_from_frame(
    f: &SensorFrame,
    spec: &RobotSpec,
    status_extra: u8,
    last_command_seq: u16,
) -> WireTelemetry {
    let lmin = spec.legs.min_length_m;
    let mut status = status_extra & (sb::ESTOP | sb::ENABLED | sb::WATCHDOG);
    for (bit, on) in [
        (sb::LEFT_MIN, f.side_limit_min[0]),
        (sb::LEFT_MAX, f.side_limit_max[0]),
        (sb::RIGHT_MIN, f.side_limit_min[1]),
        (sb::RIGHT_MAX, f.side_limit_max[1]),
        (sb::SPINNING, f.drill.spinning),
    ] {
        if on {
            status |= bit;
        }
    }
    WireTelemetry {
        time_ms: (f.time_s * 1e3).round().clamp(0.0, f64::from(u32::MAX)) as u32,
        side_counts: f.side_angle_rad.map(|a| sat_i32(a * COUNTS_PER_RAD)),
        leg_extension: f
            .leg_length_m
            .map(|l| ((l - lmin) * 1e5).round().clamp(0.0, 65535.0) as u16),
        leg_force: f.leg_force_n.map(|n| sat_i16(n * 10.0)),
        bit_force: sat_i16(f.drill.bit_force_n * 10.0),
        drill_extension: (f.drill.extension_m * 1e4).round().clamp(0.0, 65535.0) as u16,
        drill_align_mrad: sat_i16(f.drill.align_angle_rad * 1e3),
        supply_mv: (f.supply_voltage_v * 1e3).round().clamp(0.0, 65535.0) as u16,
        status,
        faults: 0,
        last_command_seq,
    }
}

/// The SI sensor frame the controller reads, from a telemetry message.
pub fn telemetry_to_frame(t: &WireTelemetry, spec: &RobotSpec) -> SensorFrame {
    let lmin = spec.legs.min_length_m;
    let bit = |b: u8| t.status & b != 0;
    SensorFrame {
        time_s: f64::from(t.time_ms) * 1e-3,
        leg_force_n: t.leg_force.map(|v| f64::from(v) * 0.1),
        leg_length_m: t.leg_extension.map(|v| lmin + f64::from(v) * 1e-5),
        side_angle_rad: t.side_counts.map(|c| f64::from(c) / COUNTS_PER_RAD),
        side_limit_min: [bit(sb::LEFT_MIN), bit(sb::RIGHT_MIN)],
        side_limit_max: [bit(sb::LEFT_MAX), bit(sb::RIGHT_MAX)],
        drill: DrillReading {
            align_angle_rad: f64::from(t.drill_align_mrad) * 1e-3,
            extension_m: f64::from(t.drill_extension) * 1e-4,
            bit_force_n: f64::from(t.bit_force) * 0.1,
            spinning: bit(sb::SPINNING),
            depth_m: 0.0,
        },
        supply_voltage_v: f64::from(t.supply_mv) * 1e-3,
        firmware: crate::FirmwareFlags {
            estop_latched: bit(sb::ESTOP),
            watchdog_tripped: bit(sb::WATCHDOG),
            motors_disabled: !bit(sb::ENABLED),
        },
        ..SensorFrame::default()
    }
}
