//! What is derived from the measured frame, in one place: the drilled depth, for backends whose
//! robot has no depth sensor (the serial firmware reports extension and bit force only).

use stinger_proto::SensorFrame;

/// Extension below which the drill counts as home (a new hole starts).
const DRILL_HOME_M: f64 = 1e-3;

/// Drilled depth as the drill's extension since the spinning bit first pressed on rock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthFromContact {
    contact_n: f64,
    contact_extension_m: Option<f64>,
}

impl DepthFromContact {
    /// Contact is a bit force above `contact_n` (the controller's `bit_contact_n`).
    pub fn new(contact_n: f64) -> Self {
        Self {
            contact_n,
            contact_extension_m: None,
        }
    }

    /// Fill `frame.drill.depth_m`.
    pub fn derive(&mut self, frame: &mut SensorFrame) {
        let d = &mut frame.drill;
        if d.extension_m < DRILL_HOME_M {
            self.contact_extension_m = None;
        } else if d.spinning && d.bit_force_n > self.contact_n && self.contact_extension_m.is_none()
        {
            self.contact_extension_m = Some(d.extension_m);
        }
        d.depth_m = self
            .contact_extension_m
            .map_or(0.0, |start| (d.extension_m - start).max(0.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(extension_m: f64, bit_force_n: f64, spinning: bool) -> SensorFrame {
        let mut f = SensorFrame::default();
        f.drill.extension_m = extension_m;
        f.drill.bit_force_n = bit_force_n;
        f.drill.spinning = spinning;
        f
    }

    #[test]
    fn depth_counts_from_the_spinning_bit_s_contact_and_restarts_at_home() {
        let mut d = DepthFromContact::new(10.0);
        let mut f = frame(0.05, 50.0, false);
        d.derive(&mut f);
        assert_eq!(f.drill.depth_m, 0.0, "pressing without spinning is no hole");
        let mut f = frame(0.06, 50.0, true);
        d.derive(&mut f);
        assert_eq!(f.drill.depth_m, 0.0);
        let mut f = frame(0.09, 800.0, true);
        d.derive(&mut f);
        assert!(
            (f.drill.depth_m - 0.03).abs() < 1e-12,
            "{}",
            f.drill.depth_m
        );
        let mut f = frame(0.0, 0.0, false);
        d.derive(&mut f);
        let mut f = frame(0.02, 5.0, true);
        d.derive(&mut f);
        assert_eq!(f.drill.depth_m, 0.0, "a new hole after the drill came home");
    }
}
