//! [`RigLink`]: the agent's side of protocol v1 spoken straight to a [`Rig`], in AVR time: a
//! controller [`Backend`] whose every read runs the firmware one millisecond and hands back the
//! newest telemetry. The agent's controller then runs on the firmware's own clock, exactly as
//! over the pseudo-terminal but independent of how fast this machine is (tests, measurements).
//! The frames are the serial backend's (`setpoints_to_wire`, `telemetry_to_frame`), and the
//! sensor traits are the serial backend's too, so the controller meets the same robot.

use stinger_control::backend::{Backend, BackendError, LinkCounters, LinkHealth, SensorTraits};
use stinger_proto::serial::convert::{setpoints_to_wire, telemetry_to_frame};
use stinger_proto::serial::message::status_bits;
use stinger_proto::serial::{encode_frame, FrameDecoder, Message, WireTelemetry};
use stinger_proto::{SensorFrame, Setpoints};

use crate::rig::Rig;

/// Longest the link waits for the firmware's Hello, telemetry or enable, AVR ms.
const HANDSHAKE_MS: u64 = 2000;

/// The firmware in simavr as the controller's backend, stepped in AVR time.
pub struct RigLink {
    rig: Rig,
    decoder: FrameDecoder,
    tx_seq: u16,
    newest: Option<WireTelemetry>,
    fresh: bool,
    counters: LinkCounters,
    health: LinkHealth,
    /// Every telemetry frame with the simulated truth at the moment it was decoded.
    trace: Option<Vec<TraceSample>>,
    /// The simulated leg forces every AVR millisecond, while tracing.
    truth: Vec<(u64, [f64; 3])>,
    /// The force lag declared to the controller.
    force_lag_s: f64,
}

/// One telemetry frame beside the simulator's truth when the agent got it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceSample {
    /// AVR time when the agent decoded it, ms.
    pub at_ms: u64,
    /// The firmware's time stamp in it, ms.
    pub stamp_ms: u32,
    /// The leg forces it reports, N.
    pub reported_n: [f64; 3],
    /// The simulated leg forces at `at_ms`, N.
    pub truth_n: [f64; 3],
}

impl RigLink {
    /// The agent's link over `rig` (freshly booted).
    pub fn new(rig: Rig) -> Self {
        Self {
            rig,
            decoder: FrameDecoder::new(),
            tx_seq: 0,
            newest: None,
            fresh: false,
            counters: LinkCounters::default(),
            health: LinkHealth::Disconnected,
            trace: None,
            truth: Vec::new(),
            force_lag_s: stinger_proto::serial::FORCE_LAG_S,
        }
    }

    /// Declare another force lag than the serial backend's (measurements of the lag rule).
    pub fn declare_force_lag(mut self, lag_s: f64) -> Self {
        self.force_lag_s = lag_s;
        self
    }

    /// Keep every telemetry frame beside the simulated truth (see [`Self::trace`]).
    pub fn record_trace(mut self) -> Self {
        self.trace = Some(Vec::new());
        self
    }

    /// The frames recorded so far.
    pub fn trace(&self) -> &[TraceSample] {
        self.trace.as_deref().unwrap_or(&[])
    }

    /// The simulated leg forces at every AVR millisecond while tracing: (AVR ms, forces).
    pub fn truth(&self) -> &[(u64, [f64; 3])] {
        &self.truth
    }

    /// The rig, for ground truth.
    pub fn rig(&self) -> &Rig {
        &self.rig
    }

    /// The rig, mutably (the world's acts).
    pub fn rig_mut(&mut self) -> &mut Rig {
        &mut self.rig
    }

    fn send(&mut self, m: &Message) {
        let bytes = encode_frame(self.tx_seq, m);
        self.tx_seq = self.tx_seq.wrapping_add(1);
        // The board's input ring holds 64 KB; the agent sends well under the wire's rate.
        let took = self.rig.send(&bytes);
        if took < bytes.len() {
            tracing::warn!("rig link: the board's input ring is full");
        }
    }

    /// One millisecond of AVR time; decodes what the firmware sent in it.
    fn tick(&mut self) -> Result<(), BackendError> {
        self.rig
            .step_ms()
            .map_err(|e| BackendError::LinkLost(format!("the firmware stopped: {e}")))?;
        if self.trace.is_some() {
            self.truth
                .push((self.rig.time_ms(), self.rig.frame().leg_force_n));
        }
        let bytes = self.rig.take();
        let mut telemetry = Vec::new();
        let mut bad = 0u64;
        let mut hello_again = false;
        self.decoder.push(&bytes, |r| match r {
            Ok(f) => match f.message {
                Message::Telemetry(t) => telemetry.push(t),
                Message::Hello { .. } => hello_again = true,
                _ => {}
            },
            Err(_) => bad += 1,
        });
        self.counters.bad_frames += bad;
        if hello_again && self.health == LinkHealth::Up {
            self.health = LinkHealth::Lost;
            return Err(BackendError::LinkLost("the firmware restarted".into()));
        }
        for t in telemetry {
            self.counters.frames += 1;
            self.newest = Some(t);
            self.fresh = true;
            if let Some(trace) = self.trace.as_mut() {
                let f = self.rig.frame();
                trace.push(TraceSample {
                    at_ms: self.rig.time_ms(),
                    stamp_ms: t.time_ms,
                    reported_n: t.leg_force.map(|v| f64::from(v) * 0.1),
                    truth_n: f.leg_force_n,
                });
            }
        }
        Ok(())
    }

    /// Runs until `done` holds for the newest telemetry, at most [`HANDSHAKE_MS`].
    fn run_until(
        &mut self,
        what: &str,
        done: impl Fn(&WireTelemetry) -> bool,
    ) -> Result<(), BackendError> {
        for _ in 0..HANDSHAKE_MS {
            self.tick()?;
            if self.newest.as_ref().is_some_and(&done) {
                return Ok(());
            }
        }
        Err(BackendError::Setup(format!(
            "the firmware gave no {what} within {HANDSHAKE_MS} ms of AVR time"
        )))
    }
}

impl Backend for RigLink {
    fn configure(&mut self) -> Result<SensorTraits, BackendError> {
        if self.health != LinkHealth::Up {
            self.send(&Message::Connect);
            self.run_until("telemetry after Connect", |_| true)?;
            self.health = LinkHealth::Up;
        }
        // The serial backend's traits (serial/src/backend.rs): 0.1 N steps, no depth sensor,
        // the firmware's force lag.
        Ok(SensorTraits {
            force_resolution_n: 0.1,
            force_noisy: false,
            measures_drill_depth: false,
            force_lag_s: self.force_lag_s,
            full_consumables: None,
        })
    }

    fn activate(&mut self) -> Result<(), BackendError> {
        self.send(&Message::Enable {
            request_id: 1,
            enabled: true,
        });
        self.run_until("enable", |t| t.status & status_bits::ENABLED != 0)
    }

    fn read(&mut self) -> Result<Option<SensorFrame>, BackendError> {
        self.tick()?;
        if !std::mem::take(&mut self.fresh) {
            return Ok(None);
        }
        let spec = self.rig.spec();
        Ok(self.newest.as_ref().map(|t| telemetry_to_frame(t, spec)))
    }

    fn write(&mut self, setpoints: &Setpoints) -> Result<(), BackendError> {
        self.send(&Message::Setpoints(setpoints_to_wire(setpoints)));
        Ok(())
    }

    fn estop(&mut self) -> Result<(), BackendError> {
        self.write(&Setpoints::STOP)?;
        self.send(&Message::EStop { request_id: 2 });
        Ok(())
    }

    fn clear_estop(&mut self) -> Result<(), BackendError> {
        self.send(&Message::ClearEStop { request_id: 3 });
        Ok(())
    }

    fn link_health(&self) -> LinkHealth {
        self.health
    }

    fn link_counters(&self) -> LinkCounters {
        self.counters
    }
}
