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
    /// The host's latency, when modelled: what the agent sends waits in `outbox`.
    host: Option<HostDelay>,
    /// Frames the agent sent, each with the AVR ms it reaches the firmware's UART.
    outbox: std::collections::VecDeque<(u64, Vec<u8>)>,
}

/// A host between the firmware and the agent's controller, as over the pseudo-terminal: every
/// frame the agent sends reaches the firmware `min_ms..=max_ms` AVR milliseconds later (a
/// seeded sequence, in order), and the firmware's bytes reach the agent in `chunk_ms` batches
/// (the bridge steps the firmware in 5 ms runs between looks at the terminal).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HostDelay {
    /// Shortest delay of a frame to the firmware, AVR ms.
    pub min_ms: u64,
    /// Longest delay, AVR ms.
    pub max_ms: u64,
    /// The firmware's output reaches the agent every this many AVR ms (1: at once).
    pub chunk_ms: u64,
    /// The delays' seed.
    pub seed: u64,
}

impl HostDelay {
    /// The next delay: a splitmix64 step mapped onto `min_ms..=max_ms`.
    fn next_ms(&mut self) -> u64 {
        self.seed = self.seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        let span = self.max_ms.saturating_sub(self.min_ms) + 1;
        self.min_ms + z % span
    }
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
            host: None,
            outbox: std::collections::VecDeque::new(),
        }
    }

    /// Put a host with this latency between the agent and the firmware (see [`HostDelay`]).
    pub fn with_host_delay(mut self, delay: HostDelay) -> Self {
        self.host = Some(delay);
        self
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
        if let Some(host) = self.host.as_mut() {
            // In order: a frame never overtakes the one before it.
            let after = self.outbox.back().map_or(0, |(at, _)| *at);
            let at = (self.rig.time_ms() + host.next_ms()).max(after);
            self.outbox.push_back((at, bytes));
            return;
        }
        self.deliver(&bytes);
    }

    fn deliver(&mut self, bytes: &[u8]) {
        // The board's input ring holds 64 KB; the agent sends well under the wire's rate.
        let took = self.rig.send(bytes);
        if took < bytes.len() {
            tracing::warn!("rig link: the board's input ring is full");
        }
    }

    /// One millisecond of AVR time; decodes what the firmware sent in it.
    fn tick(&mut self) -> Result<(), BackendError> {
        while self
            .outbox
            .front()
            .is_some_and(|(at, _)| *at <= self.rig.time_ms())
        {
            if let Some((_, bytes)) = self.outbox.pop_front() {
                self.deliver(&bytes);
            }
        }
        self.rig
            .step_ms()
            .map_err(|e| BackendError::LinkLost(format!("the firmware stopped: {e}")))?;
        if self.trace.is_some() {
            self.truth
                .push((self.rig.time_ms(), self.rig.frame().leg_force_n));
        }
        let chunk_ms = self.host.map_or(1, |h| h.chunk_ms.max(1));
        if !self.rig.time_ms().is_multiple_of(chunk_ms) {
            // The firmware's bytes wait in the bridge until its run of steps ends.
            return Ok(());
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
