//! One robot's zone state as its shell keeps it (the Stinger's control loop and the fleet
//! robots' node loop alike): the fences, whether one holds the robot now, and the zone stop that
//! made its stop, which its status shows until its own `reset` goes through.

use super::{Fence, ZoneAction, ZoneChange, ZoneFences, ZoneOrder};
use crate::reject::Rejected;

/// A robot's fences, whether one holds it, and the zone stop behind its stop.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ZoneGuard {
    fences: ZoneFences,
    held: bool,
    zone_stop: Option<Fence>,
}

impl ZoneGuard {
    /// The fences, oldest first.
    pub fn fences(&self) -> &[Fence] {
        self.fences.fences()
    }

    /// The zone stop that made the robot's stop, until its reset (`None` for a stop that was
    /// there before, a person's `estop` or a fault: that stop stays its own).
    pub fn zone_stop(&self) -> Option<&Fence> {
        self.zone_stop.as_ref()
    }

    /// Applies a checked order to robot `robot` at `station_m`, `stopped` saying whether it is
    /// stopped already. The change's `stop_now` tells the shell to stop it.
    pub fn order(
        &mut self,
        robot: &str,
        zone: &str,
        action: ZoneAction,
        order: &ZoneOrder,
        station_m: Option<f64>,
        stopped: bool,
    ) -> Result<ZoneChange, Rejected> {
        let change = self.fences.apply(robot, zone, action, order, station_m)?;
        if change.stop_now && !stopped {
            self.zone_stop = self.fences.holding(station_m).cloned();
        }
        self.held = change.answer.stopped;
        Ok(change)
    }

    /// After the robot moved (or learnt its station): the change to publish, and who stopped
    /// the zone, when it came into a stopped zone while free; the shell stops it.
    pub fn moved(
        &mut self,
        robot: &str,
        station_m: Option<f64>,
        stopped: bool,
    ) -> Option<(ZoneChange, String)> {
        let entered = self.fences.entered(robot, self.held, station_m);
        if entered.is_some() && !stopped {
            self.zone_stop = self.fences.holding(station_m).cloned();
        }
        self.held = self.fences.holding(station_m).is_some();
        entered
    }

    /// The refusal of a `reset` while a fence holds the robot at `station_m`.
    pub fn reset_refusal(&self, station_m: Option<f64>) -> Option<Rejected> {
        self.fences.refusal("reset", station_m)
    }

    /// The robot's reset went through: the zone's stop is over.
    pub fn reset_done(&mut self) {
        self.zone_stop = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn order(from_m: f64, to_m: f64) -> ZoneOrder {
        ZoneOrder {
            by: "operator:ana".into(),
            from_m,
            to_m,
            margin_m: 0.0,
        }
    }

    #[test]
    fn a_zone_stop_is_the_robots_until_its_reset_and_a_person_s_stop_stays_its_own() {
        let mut g = ZoneGuard::default();
        let c = g
            .order(
                "d1",
                "zone-1",
                ZoneAction::Stop,
                &order(10.0, 20.0),
                Some(15.0),
                false,
            )
            .unwrap();
        assert!(c.stop_now);
        assert_eq!(g.zone_stop().map(|f| f.zone.as_str()), Some("zone-1"));
        assert!(g.reset_refusal(Some(15.0)).is_some());
        g.order(
            "d1",
            "zone-1",
            ZoneAction::Clear,
            &order(10.0, 20.0),
            Some(15.0),
            true,
        )
        .unwrap();
        assert!(g.reset_refusal(Some(15.0)).is_none());
        assert!(g.zone_stop().is_some(), "kept until the reset goes through");
        g.reset_done();
        assert!(g.zone_stop().is_none());

        // Stopped already (an estop): the zone holds it, but the stop is not the zone's.
        let mut g = ZoneGuard::default();
        g.order(
            "d1",
            "zone-1",
            ZoneAction::Stop,
            &order(10.0, 20.0),
            Some(15.0),
            true,
        )
        .unwrap();
        assert!(g.zone_stop().is_none());
        assert!(g.reset_refusal(Some(15.0)).is_some());
    }

    #[test]
    fn a_robot_driving_into_a_stopped_zone_is_stopped_once() {
        let mut g = ZoneGuard::default();
        let c = g
            .order(
                "d1",
                "zone-1",
                ZoneAction::Stop,
                &order(10.0, 20.0),
                Some(2.0),
                false,
            )
            .unwrap();
        assert!(!c.stop_now);
        assert!(g.moved("d1", Some(5.0), false).is_none());
        let (c, by) = g.moved("d1", Some(10.5), false).expect("entered");
        assert!(c.stop_now);
        assert_eq!(by, "operator:ana");
        assert_eq!(g.zone_stop().map(|f| f.zone.as_str()), Some("zone-1"));
        assert!(g.moved("d1", Some(10.6), true).is_none(), "held already");
    }
}
