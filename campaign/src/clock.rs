//! Campaign time, kept apart so the runner and the links read one clock without importing
//! each other.

use std::time::Instant;

/// Campaign time: wall-clock seconds since the start times the fleet's time scale.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    start: Instant,
    scale: f64,
}

impl Clock {
    /// A clock starting now at `scale` campaign seconds per wall second.
    pub fn new(scale: f64) -> Self {
        Self {
            start: Instant::now(),
            scale,
        }
    }

    /// Campaign seconds since the start.
    pub fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64() * self.scale
    }

    /// Campaign seconds in `wall_s` wall-clock seconds.
    pub fn campaign_s(&self, wall_s: f64) -> f64 {
        wall_s * self.scale
    }

    /// Wall-clock seconds since the start.
    pub fn wall_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}
