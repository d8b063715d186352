//! [`Backend`]: what the controller needs from the robot, with a lifecycle after ros2_control's
//! hardware interface: `configure` (open the link, say what the sensors are like), `activate`
//! (motors may move), `read` / `write` every step, `deactivate` (every motor stopped, link kept)
//! and `on_error` (stop every motor by any means left). The simulator adapter and the serial
//! link implement it; the [`crate::stepper::Stepper`] is the only caller of `read` and `write`.

pub use stinger_proto::wire::LinkCounters;
use stinger_proto::{Consumables, HolderReport, SensorFrame, Setpoints};

/// The state of a backend's link to the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkHealth {
    /// Not connected yet (or closed).
    Disconnected,
    /// Frames arrive and setpoints are delivered.
    Up,
    /// The link was up and is now lost (the backend may be reconnecting).
    Lost,
}

/// Why a backend operation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BackendError {
    /// The backend is not connected.
    #[error("backend not connected")]
    NotConnected,
    /// The link to the robot was lost.
    #[error("backend link lost: {0}")]
    LinkLost(String),
    /// The backend could not be set up (bad scenario, port, ...).
    #[error("backend setup failed: {0}")]
    Setup(String),
}

/// What a backend's sensors are like, declared on `configure`: the controller's sensor monitor
/// takes it instead of guessing from the backend's kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorTraits {
    /// Smallest force step the load cells report (0: continuous).
    pub force_resolution_n: f64,
    /// The force readings carry noise, so a reading that repeats exactly for many frames is a
    /// frozen sensor. A quantised, quiet load cell repeats legitimately.
    pub force_noisy: bool,
    /// The robot measures the drilled depth itself; otherwise the stepper derives it from the
    /// drill's extension since bit contact ([`crate::derive::DepthFromContact`]).
    pub measures_drill_depth: bool,
    /// How late a force reading reaches the controller, s (sample period, reporting and link;
    /// 0: current). A lagging reading stops a leg late, so force targets are approached slowly.
    pub force_lag_s: f64,
    /// The consumables' full levels (a charged battery, a full tank; wear 0), where the robot
    /// reports consumables: the controller's needs are shares of these. `None`: no needs.
    pub full_consumables: Option<Consumables>,
}

impl Default for SensorTraits {
    fn default() -> Self {
        Self {
            force_resolution_n: 0.0,
            force_noisy: true,
            measures_drill_depth: true,
            force_lag_s: 0.0,
            full_consumables: None,
        }
    }
}

/// A robot the controller can drive: real hardware over serial, or the simulator.
pub trait Backend {
    /// Open the link and wait for the first frame; report what the sensors are like. Calling it
    /// again on an open link is harmless.
    fn configure(&mut self) -> Result<SensorTraits, BackendError>;

    /// Let the motors move (enable the drivers). Until then every motor is held.
    fn activate(&mut self) -> Result<(), BackendError> {
        Ok(())
    }

    /// The newest sensor frame not yet returned, if any; never waits. The simulator advances
    /// one step with the last written setpoints, so it always has one; hardware has one when
    /// the firmware sent telemetry since the last read. An error means the link is down.
    fn read(&mut self) -> Result<Option<SensorFrame>, BackendError>;

    /// [`Backend::read`] into `slot`: `Ok(true)` when a new frame was written there, `Ok(false)`
    /// (and `slot` untouched) when there was none. The [`crate::stepper::Stepper`] reads this
    /// way; a backend that keeps its newest frame (the simulator) overrides it to copy the frame
    /// once instead of passing 200 bytes by value through each layer.
    fn read_into(&mut self, slot: &mut SensorFrame) -> Result<bool, BackendError> {
        Ok(match self.read()? {
            Some(frame) => {
                *slot = frame;
                true
            }
            None => false,
        })
    }

    /// Send the setpoints for the next step.
    fn write(&mut self, setpoints: &Setpoints) -> Result<(), BackendError>;

    /// Stop every motor (worm gears hold the brace) and keep the link; the normal end.
    fn deactivate(&mut self) -> Result<(), BackendError> {
        self.write(&Setpoints::STOP)
    }

    /// The error path: stop every motor by any means left; never fails loudly.
    fn on_error(&mut self) {
        if let Err(e) = self.write(&Setpoints::STOP) {
            tracing::warn!("on_error: stop not delivered: {e}");
        }
    }

    /// Latch an emergency stop in the robot itself (on hardware: the firmware's `EStop`), so
    /// the motors stay off whatever later setpoints say, until [`Backend::clear_estop`].
    fn estop(&mut self) -> Result<(), BackendError> {
        self.write(&Setpoints::STOP)
    }

    /// Release the robot's own e-stop latch (after the controller's `reset`).
    fn clear_estop(&mut self) -> Result<(), BackendError> {
        Ok(())
    }

    /// The link's health now.
    fn link_health(&self) -> LinkHealth;

    /// What crossed the link so far.
    fn link_counters(&self) -> LinkCounters {
        LinkCounters::default()
    }

    /// Pass the controller's request to the deployment robot's grip where this backend has one
    /// (the simulated world's holder), and return what the holder reports now. `None`: no holder
    /// behind this backend (on a real robot the deployment robot reports over the fleet
    /// interface instead).
    fn holder(&mut self, _request: Option<f64>) -> Option<HolderReport> {
        None
    }

    /// A holder's report over the fleet interface (`cmd/holder`), for a backend whose holder
    /// reports remotely ([`crate::remote_holder::RemoteHolder`]): it becomes what
    /// [`Backend::holder`] returns. `false`: this backend's holder is its own (the simulated
    /// world's grip, or none) and the report is not taken.
    fn take_holder_report(&mut self, _report: HolderReport) -> bool {
        false
    }

    /// Forgets the holder's last report (the holder is gone from the network): true where the
    /// holder reports from outside ([`crate::RemoteHolder`]).
    fn forget_holder(&mut self) -> bool {
        false
    }

    /// The simulated world behind this backend, for the fleet's simulated robots
    /// (`docs/fleet.md`); `None` on a real robot.
    fn sim_world(&mut self) -> Option<&mut dyn crate::sim_world::SimWorld> {
        None
    }
}

impl<B: Backend + ?Sized> Backend for Box<B> {
    fn configure(&mut self) -> Result<SensorTraits, BackendError> {
        (**self).configure()
    }
    fn activate(&mut self) -> Result<(), BackendError> {
        (**self).activate()
    }
    fn read(&mut self) -> Result<Option<SensorFrame>, BackendError> {
        (**self).read()
    }
    fn read_into(&mut self, slot: &mut SensorFrame) -> Result<bool, BackendError> {
        (**self).read_into(slot)
    }
    fn write(&mut self, setpoints: &Setpoints) -> Result<(), BackendError> {
        (**self).write(setpoints)
    }
    fn deactivate(&mut self) -> Result<(), BackendError> {
        (**self).deactivate()
    }
    fn on_error(&mut self) {
        (**self).on_error()
    }
    fn estop(&mut self) -> Result<(), BackendError> {
        (**self).estop()
    }
    fn clear_estop(&mut self) -> Result<(), BackendError> {
        (**self).clear_estop()
    }
    fn link_health(&self) -> LinkHealth {
        (**self).link_health()
    }
    fn link_counters(&self) -> LinkCounters {
        (**self).link_counters()
    }
    fn holder(&mut self, request: Option<f64>) -> Option<HolderReport> {
        (**self).holder(request)
    }
    fn take_holder_report(&mut self, report: HolderReport) -> bool {
        (**self).take_holder_report(report)
    }
    fn forget_holder(&mut self) -> bool {
        (**self).forget_holder()
    }
    fn sim_world(&mut self) -> Option<&mut dyn crate::sim_world::SimWorld> {
        (**self).sim_world()
    }
}
