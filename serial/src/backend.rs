//! [`SerialBackend`]: the robot's Arduino over USB serial (protocol v1, `docs/serial-protocol.md`).
//!
//! A link thread owns the port's reading side: it opens the port, waits for the firmware's
//! `Hello`, enables the motors, decodes telemetry and keeps the newest frame; on silence or an
//! I/O error it closes the port and reconnects with back-off. The stepper's `read` takes the
//! newest frame if one came since the last read, never waiting (no frame for `link_timeout`: the
//! link is lost); `write` sends setpoints, which also feed the firmware's watchdog; `estop`
//! latches the firmware's own e-stop. Corrupt frames are dropped and counted, never acted upon.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serialport::SerialPort;
use stinger_proto::serial::convert::setpoints_to_wire;
use stinger_proto::serial::{encode_frame, Message, DEFAULT_BAUD};
use stinger_proto::{RobotSpec, SensorFrame, Setpoints};

use stinger_control::backend::{Backend, BackendError, LinkCounters, LinkHealth, SensorTraits};

mod session;

use session::session;

/// How long to wait for the firmware to report its motors enabled before asking again.
const ENABLE_RETRY: Duration = Duration::from_millis(100);

/// The request that enables the motor drivers (acknowledged; repeated until telemetry shows it).
fn enable_request() -> Message {
    Message::Enable {
        request_id: 1,
        enabled: true,
    }
}

/// Request id of the e-stop latch and its release (acknowledged by the firmware).
const ESTOP_REQUEST_ID: u16 = 2;

/// How to reach the firmware.
#[derive(Debug, Clone, PartialEq)]
pub struct SerialConfig {
    /// Port path, e.g. `/dev/ttyACM0`.
    pub port: String,
    /// Baud rate (8N1).
    pub baud: u32,
    /// No telemetry for this long: the link is lost.
    pub link_timeout: Duration,
    /// How long to wait for `Hello` after opening (the Mega reboots on open).
    pub hello_timeout: Duration,
    /// Longest pause between reconnection attempts.
    pub max_backoff: Duration,
}

impl SerialConfig {
    /// The defaults for a port: 115200 baud, link lost after 100 ms, hello within 3 s.
    pub fn new(port: impl Into<String>) -> Self {
        Self {
            port: port.into(),
            baud: DEFAULT_BAUD,
            link_timeout: Duration::from_millis(100),
            hello_timeout: Duration::from_secs(3),
            max_backoff: Duration::from_secs(2),
        }
    }
}

#[derive(Default)]
struct LinkState {
    health: Option<LinkHealth>,
    newest: Option<SensorFrame>,
    newest_count: u64,
    newest_at: Option<Instant>,
    writer: Option<Box<dyn SerialPort>>,
    tx_seq: u16,
    rx_seq: Option<u16>,
    counters: LinkCounters,
    error: Option<String>,
    /// Sessions that have ended (cable, silence, a rebooted board).
    sessions_ended: u64,
}

struct Shared {
    state: Mutex<LinkState>,
    fresh: Condvar,
    stop: AtomicBool,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, LinkState> {
        // A panicked link thread leaves plain data behind; keep using it.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits at most `left` for the link thread's next news (a frame, or the link's end).
    fn wait_fresh<'a>(
        &self,
        st: MutexGuard<'a, LinkState>,
        left: Duration,
    ) -> MutexGuard<'a, LinkState> {
        self.fresh
            .wait_timeout(st, left)
            .map(|(g, _)| g)
            .unwrap_or_else(|e| e.into_inner().0)
    }
}

/// The serial hardware backend.
pub struct SerialBackend {
    config: SerialConfig,
    spec: RobotSpec,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    returned_count: u64,
    time_offset_s: f64,
    last_time_s: f64,
    seen_session_ends: u64,
}

impl SerialBackend {
    /// A backend for this port and robot; nothing is opened until `connect`.
    pub fn new(config: SerialConfig, spec: RobotSpec) -> Self {
        Self {
            config,
            spec,
            shared: Arc::new(Shared {
                state: Mutex::new(LinkState::default()),
                fresh: Condvar::new(),
                stop: AtomicBool::new(false),
            }),
            thread: None,
            returned_count: 0,
            time_offset_s: 0.0,
            last_time_s: 0.0,
            seen_session_ends: 0,
        }
    }

    /// The last link error, for status and logs.
    pub fn last_error(&self) -> Option<String> {
        self.shared.lock().error.clone()
    }
}

fn send(state: &mut LinkState, message: &Message) -> std::io::Result<()> {
    let bytes = encode_frame(state.tx_seq, message);
    state.tx_seq = state.tx_seq.wrapping_add(1);
    match state.writer.as_mut() {
        Some(w) => w.write_all(&bytes),
        None => Err(std::io::Error::new(
            std::io::ErrorKind::NotConnected,
            "port closed",
        )),
    }
}

fn link_thread(shared: Arc<Shared>, config: SerialConfig, spec: RobotSpec) {
    let mut backoff = Duration::from_millis(100);
    let mut sessions = 0u64;
    while !shared.stop.load(Ordering::Relaxed) {
        let opened = serialport::new(&config.port, config.baud)
            .timeout(Duration::from_millis(10))
            .open();
        let reason = match opened {
            Ok(port) => {
                if sessions > 0 {
                    shared.lock().counters.reconnects += 1;
                }
                sessions += 1;
                let reason = session(&shared, &config, &spec, port);
                backoff = Duration::from_millis(100);
                reason
            }
            Err(e) => format!("cannot open {}: {e}", config.port),
        };
        {
            let mut st = shared.lock();
            st.writer = None;
            st.sessions_ended += 1;
            if st.health == Some(LinkHealth::Up) || st.health == Some(LinkHealth::Lost) {
                st.health = Some(LinkHealth::Lost);
            }
            if st.error.as_deref() != Some(reason.as_str()) {
                tracing::warn!("serial link: {reason}; reconnecting in {backoff:?}");
            }
            st.error = Some(reason);
            shared.fresh.notify_all();
        }
        let until = Instant::now() + backoff;
        while Instant::now() < until && !shared.stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(10));
        }
        backoff = (backoff * 2).min(config.max_backoff);
    }
}

impl SerialBackend {
    /// Sends one message to the firmware now.
    fn send_now(&mut self, message: &Message) -> Result<(), BackendError> {
        let mut st = self.shared.lock();
        if st.health != Some(LinkHealth::Up) {
            return Err(BackendError::LinkLost(
                st.error.clone().unwrap_or_else(|| "link down".into()),
            ));
        }
        send(&mut st, message).map_err(|e| BackendError::LinkLost(format!("write failed: {e}")))
    }

    fn connect(&mut self) -> Result<(), BackendError> {
        if self.thread.is_some() {
            return Ok(());
        }
        if !(1_200..=4_000_000).contains(&self.config.baud) {
            return Err(BackendError::Setup(format!(
                "baud = {} is out of range; allowed [1200, 4000000]",
                self.config.baud
            )));
        }
        let (shared, config, spec) = (self.shared.clone(), self.config.clone(), self.spec.clone());
        let handle = std::thread::Builder::new()
            .name("stinger-serial".into())
            .spawn(move || link_thread(shared, config, spec))
            .map_err(|e| BackendError::Setup(format!("cannot start the serial thread: {e}")))?;
        self.thread = Some(handle);
        // Wait for the first telemetry, so the controller starts on a real frame.
        let deadline = Instant::now() + self.config.hello_timeout + Duration::from_millis(500);
        let mut st = self.shared.lock();
        while st.health != Some(LinkHealth::Up) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                let why = st.error.clone().unwrap_or_else(|| "no telemetry".into());
                return Err(BackendError::Setup(format!(
                    "serial port {}: {why}",
                    self.config.port
                )));
            }
            st = self.shared.wait_fresh(st, left);
        }
        self.seen_session_ends = st.sessions_ended;
        Ok(())
    }
}

impl Backend for SerialBackend {
    fn configure(&mut self) -> Result<SensorTraits, BackendError> {
        self.connect()?;
        // Telemetry carries forces in 0.1 N steps: a quiet load cell repeats a reading exactly.
        // The firmware has no depth sensor: the stepper derives it. Its load cells sample at
        // 80 Hz: a force reaches the controller up to FORCE_LAG_S late.
        Ok(SensorTraits {
            force_resolution_n: 0.1,
            force_noisy: false,
            measures_drill_depth: false,
            force_lag_s: stinger_proto::serial::FORCE_LAG_S,
            full_consumables: None,
        })
    }

    fn activate(&mut self) -> Result<(), BackendError> {
        // The link thread enables the drivers on every session; wait until telemetry says so,
        // so the first goal does not meet disabled motors.
        let deadline = Instant::now() + self.config.hello_timeout;
        let mut st = self.shared.lock();
        while st.newest.is_none_or(|f| f.firmware.motors_disabled) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(BackendError::Setup(format!(
                    "serial port {}: the firmware did not enable its motors",
                    self.config.port
                )));
            }
            st = self.shared.wait_fresh(st, left);
        }
        Ok(())
    }

    fn read(&mut self) -> Result<Option<SensorFrame>, BackendError> {
        if self.thread.is_none() {
            return Err(BackendError::NotConnected);
        }
        let timeout = self.config.link_timeout;
        let mut st = self.shared.lock();
        if st.newest_count == self.returned_count {
            // No news: fine until the link time-out passes without a frame.
            let silent = st.newest_at.is_none_or(|t| t.elapsed() > timeout);
            if st.health == Some(LinkHealth::Up) && !silent {
                return Ok(None);
            }
            if st.health == Some(LinkHealth::Up) {
                st.health = Some(LinkHealth::Lost);
            }
            let quiet_ms = st.newest_at.map(|t| t.elapsed().as_millis());
            let why = st
                .error
                .clone()
                .filter(|_| st.health != Some(LinkHealth::Up))
                .unwrap_or_else(|| match quiet_ms {
                    Some(ms) => {
                        format!("no telemetry for {ms} ms (the link time-out is {timeout:?})")
                    }
                    None => format!("no telemetry for {timeout:?}"),
                });
            return Err(BackendError::LinkLost(why));
        }
        // A session that ended and came back between two reads (a rebooted board, a short
        // cut) is still a lost link: the firmware stopped its motors and forgot its state, so
        // the controller must hear of it and wait for a reset.
        if st.sessions_ended != self.seen_session_ends {
            self.seen_session_ends = st.sessions_ended;
            let why = st
                .error
                .clone()
                .unwrap_or_else(|| "link re-established".into());
            return Err(BackendError::LinkLost(why));
        }
        self.returned_count = st.newest_count;
        let mut frame = st.newest.ok_or(BackendError::NotConnected)?;
        drop(st);
        // A rebooted board restarts its clock: keep the controller's time running forwards.
        if frame.time_s + self.time_offset_s < self.last_time_s {
            self.time_offset_s = self.last_time_s - frame.time_s;
        }
        frame.time_s += self.time_offset_s;
        self.last_time_s = frame.time_s;
        Ok(Some(frame))
    }

    fn write(&mut self, setpoints: &Setpoints) -> Result<(), BackendError> {
        let mut st = self.shared.lock();
        if st.health != Some(LinkHealth::Up) {
            return Err(BackendError::LinkLost(
                st.error.clone().unwrap_or_else(|| "link down".into()),
            ));
        }
        send(&mut st, &Message::Setpoints(setpoints_to_wire(setpoints)))
            .map_err(|e| BackendError::LinkLost(format!("write failed: {e}")))
    }

    fn estop(&mut self) -> Result<(), BackendError> {
        // Setpoints first: they stop the motors even if the EStop frame is lost on the line.
        let stop = self.write(&Setpoints::STOP);
        self.send_now(&Message::EStop {
            request_id: ESTOP_REQUEST_ID,
        })?;
        stop
    }

    fn clear_estop(&mut self) -> Result<(), BackendError> {
        self.send_now(&Message::ClearEStop {
            request_id: ESTOP_REQUEST_ID,
        })
    }

    fn link_health(&self) -> LinkHealth {
        self.shared
            .lock()
            .health
            .unwrap_or(LinkHealth::Disconnected)
    }

    fn link_counters(&self) -> LinkCounters {
        self.shared.lock().counters
    }
}

impl Drop for SerialBackend {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
