//! The checks of the fleet's messages: what the codec cannot tell (ranges, ids, non-empty
//! lists), each refusal naming the field, its value and the allowed range, as the wire's
//! `out_of_range`.

use super::{HolderArgs, ResupplyArgs, SimGrip, SimPlace, SimRefill, Supply};
use crate::keys::validate_id;
use crate::reject::{RejectCode, Rejected};

/// A refusal of a value out of its range, naming the field, the value and the range.
fn out_of_range(field: &str, value: impl std::fmt::Display, allowed: &str) -> Rejected {
    Rejected {
        code: RejectCode::OutOfRange,
        reason: format!("{field} = {value} is out of range: allowed {allowed}"),
    }
}

fn check_fraction(field: &str, v: f64) -> Result<(), Rejected> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(out_of_range(field, v, "0 ..= 1"))
    }
}

fn check_finite(field: &str, v: f64) -> Result<(), Rejected> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(out_of_range(field, v, "a finite number"))
    }
}

fn check_robot_id(field: &str, id: &str) -> Result<(), Rejected> {
    validate_id(id).map_err(|e| Rejected {
        code: RejectCode::OutOfRange,
        reason: format!("{field}: {e}"),
    })
}

fn check_supplies(supplies: &[Supply]) -> Result<(), Rejected> {
    if supplies.is_empty() {
        return Err(Rejected {
            code: RejectCode::OutOfRange,
            reason: "supplies is empty: allowed one or more of battery, fluid, bit".into(),
        });
    }
    if let Some(s) = supplies.iter().find(|s| !s.is_consumable()) {
        return Err(Rejected {
            code: RejectCode::OutOfRange,
            reason: format!(
                "supplies: {} is not a consumable (a deployment robot's grip meets it): \
                 allowed one or more of battery, fluid, bit",
                s.name()
            ),
        });
    }
    Ok(())
}

impl HolderArgs {
    /// Checks every field (the codec has checked the types): the holder's id is a robot id,
    /// `load_fraction` in 0..=1, `moved_m` finite and >= 0, `station_m` finite.
    pub fn check(&self) -> Result<(), Rejected> {
        check_robot_id("holder_id", &self.holder_id)?;
        check_fraction("load_fraction", self.load_fraction)?;
        if !(self.moved_m.is_finite() && self.moved_m >= 0.0) {
            return Err(out_of_range(
                "moved_m",
                self.moved_m,
                "a finite number >= 0",
            ));
        }
        if let Some(station) = self.station_m {
            check_finite("station_m", station)?;
        }
        Ok(())
    }
}

impl ResupplyArgs {
    /// Checks every field: `by` is a robot id, `supplies` names at least one.
    pub fn check(&self) -> Result<(), Rejected> {
        check_robot_id("by", &self.by)?;
        check_supplies(&self.supplies)
    }
}

impl SimPlace {
    /// Checks what can be checked without the world: at least three finite points, a finite
    /// pose and station, gravity within 100 m/s^2 per axis, friction in 0..=3 (the simulator's
    /// ranges). The world checks the rest (a counter-clockwise polygon, the pose inside it).
    pub fn check(&self) -> Result<(), Rejected> {
        if self.section_m.len() < 3 {
            return Err(out_of_range(
                "section_m",
                format!("{} points", self.section_m.len()),
                "at least 3 points",
            ));
        }
        for (i, p) in self.section_m.iter().enumerate() {
            for (j, v) in p.iter().enumerate() {
                check_finite(&format!("section_m[{i}][{j}]"), *v)?;
            }
        }
        check_finite("pose.x_m", self.pose.x_m)?;
        check_finite("pose.y_m", self.pose.y_m)?;
        check_finite("pose.yaw_rad", self.pose.yaw_rad)?;
        for (i, g) in self.gravity_mps2.iter().enumerate() {
            if !(g.is_finite() && g.abs() <= 100.0) {
                return Err(out_of_range(
                    &format!("gravity_mps2[{i}]"),
                    g,
                    "-100 ..= 100 m/s^2",
                ));
            }
        }
        if !(0.0..=3.0).contains(&self.friction_mu) {
            return Err(out_of_range("friction_mu", self.friction_mu, "0 ..= 3"));
        }
        check_finite("station_m", self.station_m)
    }
}

impl SimGrip {
    /// Checks the action's fields: an easing's `load_fraction` in 0..=1.
    pub fn check(&self) -> Result<(), Rejected> {
        match self {
            SimGrip::Ease { load_fraction } => check_fraction("load_fraction", *load_fraction),
            _ => Ok(()),
        }
    }
}

impl SimRefill {
    /// Checks every field: `supplies` names at least one.
    pub fn check(&self) -> Result<(), Rejected> {
        check_supplies(&self.supplies)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::BodyPose;

    #[test]
    fn checks_name_the_field_and_the_range() {
        let mut h = HolderArgs {
            holder_id: "d1".into(),
            load_fraction: 1.0,
            moved_m: 0.0,
            station_m: Some(12.0),
        };
        assert!(h.check().is_ok());
        h.load_fraction = 1.5;
        let e = h.check().unwrap_err();
        assert_eq!(e.code, RejectCode::OutOfRange);
        assert!(
            e.reason.contains("load_fraction") && e.reason.contains("0 ..= 1"),
            "{e}"
        );
        h.load_fraction = f64::NAN;
        assert!(h.check().is_err());
        h.load_fraction = 0.5;
        h.holder_id = "d 1".into();
        assert!(h.check().unwrap_err().reason.contains("holder_id"));
        let r = ResupplyArgs {
            by: "p1".into(),
            supplies: vec![],
        };
        let e = r.check().unwrap_err();
        assert!(e.reason.contains("supplies"), "{e}");
        let e = SimGrip::Ease {
            load_fraction: -0.1,
        }
        .check()
        .unwrap_err();
        assert!(e.reason.contains("load_fraction"), "{e}");
        let mut p = SimPlace {
            section_m: vec![[-1.0, 0.0], [1.0, 0.0], [0.0, 2.0]],
            pose: BodyPose {
                x_m: 0.0,
                y_m: 1.0,
                yaw_rad: 0.0,
            },
            gravity_mps2: [0.0, -9.81],
            friction_mu: 0.6,
            station_m: 3.0,
        };
        assert!(p.check().is_ok());
        p.section_m[1][0] = f64::INFINITY;
        assert!(p.check().unwrap_err().reason.contains("section_m[1][0]"));
        p.section_m[1][0] = 1.0;
        p.friction_mu = 4.0;
        assert!(p.check().unwrap_err().reason.contains("friction_mu"));
    }
}
