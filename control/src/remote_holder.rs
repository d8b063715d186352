//! [`RemoteHolder`]: a backend whose holder (the deployment robot's grip) reports over the fleet
//! interface (`cmd/holder`) instead of through the backend. The controller's holder report is
//! the latest remote one; the controller's requests go out as events for the holder to act on,
//! and nothing here acts on the world (on the simulator, its grip changes only through
//! `{ns}/sim/stinger/{id}/grip`).

use stinger_proto::{HolderReport, SensorFrame, Setpoints};

use crate::backend::{Backend, BackendError, LinkCounters, LinkHealth, SensorTraits};
use crate::sim_world::SimWorld;

/// `inner` with its holder replaced by the latest remote report.
#[derive(Debug, Clone)]
pub struct RemoteHolder<B> {
    inner: B,
    latest: Option<HolderReport>,
}

impl<B: Backend> RemoteHolder<B> {
    /// `inner`, with no holder report yet (no hand-over until a holder reports).
    pub fn new(inner: B) -> Self {
        Self {
            inner,
            latest: None,
        }
    }

    /// The backend inside.
    pub fn inner(&self) -> &B {
        &self.inner
    }

    /// The latest remote report.
    pub fn latest(&self) -> Option<HolderReport> {
        self.latest
    }
}

impl<B: Backend> Backend for RemoteHolder<B> {
    fn configure(&mut self) -> Result<SensorTraits, BackendError> {
        self.inner.configure()
    }
    fn activate(&mut self) -> Result<(), BackendError> {
        self.inner.activate()
    }
    fn read(&mut self) -> Result<Option<SensorFrame>, BackendError> {
        self.inner.read()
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
    /// The latest remote report; the request is the holder's to act on, not the backend's.
    fn holder(&mut self, _request: Option<f64>) -> Option<HolderReport> {
        self.latest
    }
    fn take_holder_report(&mut self, report: HolderReport) -> bool {
        self.latest = Some(report);
        true
    }
    fn forget_holder(&mut self) -> bool {
        self.latest = None;
        true
    }
    fn sim_world(&mut self) -> Option<&mut dyn SimWorld> {
        self.inner.sim_world()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim_backend::SimBackend;

    #[test]
    fn the_remote_report_is_the_holder_and_the_world_is_not_touched() {
        let scenario = stinger_sim::Scenario::builtin("paper").unwrap();
        let mut b = RemoteHolder::new(SimBackend::new(&scenario, 0.001).unwrap());
        b.configure().unwrap();
        assert_eq!(b.holder(Some(0.5)), None);
        assert_eq!(b.inner().simulator().holder_load_fraction(), 1.0);
        let report = HolderReport {
            load_fraction: 0.75,
            moved_m: 0.001,
        };
        assert!(b.take_holder_report(report));
        assert_eq!(b.holder(Some(0.0)), Some(report));
        // The world's grip changes only through the world's own keys.
        assert_eq!(b.inner().simulator().holder_load_fraction(), 1.0);
        let world = b.sim_world().expect("a simulator has a world");
        let r = world.grip(stinger_proto::fleet::SimGrip::Ease { load_fraction: 0.5 });
        assert_eq!(r.unwrap().load_fraction, 0.5);
        assert_eq!(b.inner().simulator().holder_load_fraction(), 0.5);
    }
}
