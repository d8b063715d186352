//! One session of the serial link on an open port: the handshake (Connect until Hello, then
//! Enable), then telemetry until the line goes silent, the firmware restarts or a write fails.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use serialport::SerialPort;
use stinger_proto::serial::convert::telemetry_to_frame;
use stinger_proto::serial::message::status_bits;
use stinger_proto::serial::{Frame, FrameDecoder, Message};
use stinger_proto::RobotSpec;

use stinger_control::backend::LinkHealth;

use super::{enable_request, send, LinkState, SerialConfig, Shared, ENABLE_RETRY};

/// Where one session on an open port stands: the handshake, and when each thing last happened.
struct Session {
    opened: Instant,
    last_connect: Option<Instant>,
    hello: bool,
    streaming: bool,
    last_enable: Instant,
    last_rx: Instant,
}

impl Session {
    fn new() -> Self {
        let now = Instant::now();
        Self {
            opened: now,
            last_connect: None,
            hello: false,
            streaming: false,
            last_enable: now,
            last_rx: now,
        }
    }

    /// Before each read: ask for the handshake until the firmware says Hello, then watch for
    /// telemetry going silent. `Err` ends the session, saying why.
    fn tick(&mut self, shared: &Shared, config: &SerialConfig) -> Result<(), String> {
        if !self.hello {
            if self.opened.elapsed() > config.hello_timeout {
                return Err(format!(
                    "no Hello from the firmware within {:?}",
                    config.hello_timeout
                ));
            }
            // Ask again every 500 ms, in case the boot Hello was missed.
            if self
                .last_connect
                .is_none_or(|t| t.elapsed() > Duration::from_millis(500))
            {
                let mut st = shared.lock();
                send(&mut st, &Message::Connect).map_err(|e| format!("write failed: {e}"))?;
                self.last_connect = Some(Instant::now());
            }
        } else if self.last_rx.elapsed() > config.link_timeout * 5 {
            return Err(format!("no telemetry for {:?}", self.last_rx.elapsed()));
        }
        Ok(())
    }

    /// One decoded frame: counted, then acted on. `Err` ends the session, saying why.
    fn on_frame(
        &mut self,
        shared: &Shared,
        st: &mut LinkState,
        f: Frame,
        config: &SerialConfig,
        spec: &RobotSpec,
    ) -> Result<(), String> {
        self.last_rx = Instant::now();
        if let Some(prev) = st.rx_seq {
            let gap = f.seq.wrapping_sub(prev).wrapping_sub(1);
            // A gap larger than half the sequence space is a reordering or restart, not loss.
            if gap < 0x8000 {
                st.counters.seq_gaps += u64::from(gap);
            }
        }
        st.rx_seq = Some(f.seq);
        st.counters.frames += 1;
        match f.message {
            Message::Hello { .. } => {
                // A boot Hello may wait in the port's buffer before the one that answers
                // Connect; only a Hello after telemetry has flowed means a reboot.
                if self.streaming {
                    // The board rebooted: its motors are off and it forgot the session.
                    st.health = Some(LinkHealth::Lost);
                    return Err("the firmware restarted".into());
                }
                self.hello = true;
                send(st, &enable_request()).map_err(|e| format!("write failed: {e}"))?;
                self.last_enable = Instant::now();
            }
            Message::Telemetry(t) if self.hello => {
                self.streaming = true;
                // The Enable request (or its Ack) can be lost on a noisy line: ask again
                // while the firmware reports its motors disabled.
                let disabled = t.status & status_bits::ENABLED == 0;
                if disabled && self.last_enable.elapsed() > ENABLE_RETRY {
                    send(st, &enable_request()).map_err(|e| format!("write failed: {e}"))?;
                    self.last_enable = Instant::now();
                }
                st.newest = Some(telemetry_to_frame(&t, spec));
                st.newest_count += 1;
                st.newest_at = Some(Instant::now());
                if st.health != Some(LinkHealth::Up) {
                    tracing::info!("serial link up on {}", config.port);
                }
                st.health = Some(LinkHealth::Up);
                shared.fresh.notify_all();
            }
            Message::Ack { request_id, result } => {
                tracing::debug!("firmware ack {request_id}: {result:?}");
            }
            Message::Error { code, detail } => {
                if code == 3 {
                    // Sent after the boot Hello: the previous session ended in a hung loop.
                    tracing::warn!(
                        "the firmware's hardware watchdog reset the board (MCUSR {detail:#04x})"
                    );
                } else {
                    tracing::warn!("firmware error {code} ({detail})");
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// One session on an open port: handshake, then telemetry until silence or an error.
pub(super) fn session(
    shared: &Shared,
    config: &SerialConfig,
    spec: &RobotSpec,
    mut port: Box<dyn SerialPort>,
) -> String {
    let writer = match port.try_clone() {
        Ok(w) => w,
        Err(e) => return format!("cannot clone the port: {e}"),
    };
    {
        let mut st = shared.lock();
        st.writer = Some(writer);
        st.rx_seq = None;
    }
    let mut decoder = FrameDecoder::new();
    let mut buf = [0u8; 256];
    let mut session = Session::new();
    loop {
        if shared.stop.load(Ordering::Relaxed) {
            return "backend closed".into();
        }
        if let Err(why) = session.tick(shared, config) {
            return why;
        }
        let n = match port.read(&mut buf) {
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => 0,
            Err(e) => return format!("read failed: {e}"),
        };
        if n == 0 {
            continue;
        }
        let mut frames = Vec::new();
        let mut bad = 0u64;
        decoder.push(&buf[..n], |r| match r {
            Ok(f) => frames.push(f),
            Err(_) => bad += 1,
        });
        let mut st = shared.lock();
        st.counters.bad_frames += bad;
        for f in frames {
            if let Err(why) = session.on_frame(shared, &mut st, f, config, spec) {
                return why;
            }
        }
    }
}
