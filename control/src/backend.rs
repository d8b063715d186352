//! [`Backend`]: what the controller needs from the robot, in the spirit of ros2_control's hardware
//! interface (connect, read, write, report health). The simulator adapter and, later, the serial
//! link implement it.

pub use stinger_proto::wire::LinkCounters;
use stinger_proto::{HolderReport, SensorFrame, Setpoints};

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

/// A robot the controller can drive: real hardware over serial, or the simulator.
pub trait Backend {
    /// Open the link. Calling it again on an open link is harmless.
    fn connect(&mut self) -> Result<(), BackendError>;

    /// The next sensor frame. On hardware this waits for the next frame from the firmware; the
    /// simulator advances one step with the last written setpoints.
    fn read(&mut self) -> Result<SensorFrame, BackendError>;

    /// Send the setpoints for the next step.
    fn write(&mut self, setpoints: &Setpoints) -> Result<(), BackendError>;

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
}
