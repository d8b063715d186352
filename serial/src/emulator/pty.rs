//! The emulator's shell: a pseudo-terminal the agent opens like the Mega's USB port, real-time
//! pacing (optionally at the baud rate's byte budget), and control commands from standard input.

use anyhow::{Context, Result};
use serialport::{SerialPort, TTYPort};
use std::io::{Read, Write};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

use super::firmware::{Firmware, Plant};
use super::link::{LinkFaults, LinkStats};

/// How the emulator runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PtyOptions {
    /// Plant time runs this many times faster than real time.
    pub time_scale: f64,
    /// Pace outgoing bytes at this baud rate (8N1: 10 bits a byte); `None` sends at once.
    pub pace_baud: Option<u32>,
    /// Seed of the link faults.
    pub seed: u64,
    /// Initial probability per bit of a flip, both directions.
    pub bit_error_rate: f64,
    /// Initial probability per byte of a drop, both directions.
    pub drop_rate: f64,
}

/// A command typed on the emulator's standard input.
#[derive(Debug, Clone, PartialEq)]
pub enum Control {
    /// The cable is pulled for this many real seconds: nothing crosses either way.
    Pause(f64),
    /// The board reboots (motors off, session forgotten, `Hello` again).
    Reset,
    /// Bit error rate from now on.
    BitErrorRate(f64),
    /// Byte drop rate from now on.
    DropRate(f64),
    /// Print the statistics as one JSON line.
    Stats,
    /// Stop.
    Quit,
}

/// Parses one control line: `pause SECONDS`, `reset`, `ber RATE`, `drop RATE`, `stats`, `quit`.
pub fn parse_control(line: &str) -> Result<Control, String> {
    let mut words = line.split_whitespace();
    let verb = words.next().unwrap_or("");
    let number = |w: Option<&str>, what: &str, max: f64| -> Result<f64, String> {
        let v: f64 = w
            .ok_or(format!("{verb} needs {what}"))?
            .parse()
            .map_err(|_| format!("{verb}: {what} must be a number"))?;
        if (0.0..=max).contains(&v) {
            Ok(v)
        } else {
            Err(format!(
                "{verb}: {what} = {v} is out of range; allowed [0, {max}]"
            ))
        }
    };
    Ok(match verb {
        "pause" => Control::Pause(number(words.next(), "SECONDS", 3600.0)?),
        "reset" => Control::Reset,
        "ber" => Control::BitErrorRate(number(words.next(), "RATE", 0.5)?),
        "drop" => Control::DropRate(number(words.next(), "RATE", 0.5)?),
        "stats" => Control::Stats,
        "quit" | "exit" => Control::Quit,
        other => return Err(format!("unknown command {other:?}; commands: pause SECONDS, reset, ber RATE, drop RATE, stats, quit")),
    })
}

/// Statistics printed on `stats` and at exit, one JSON object on a line starting `STATS `.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct EmulatorStats {
    /// Firmware to agent.
    pub to_agent: LinkStats,
    /// Agent to firmware.
    pub to_firmware: LinkStats,
    /// Agent frames the firmware rejected.
    pub firmware_bad_frames: u64,
    /// Agent frames the firmware accepted.
    pub firmware_good_frames: u64,
    /// Plant time.
    pub time_s: f64,
}

/// Frames waiting for the wire. A firmware that produces faster than the baud rate carries
/// drops its oldest unsent frames whole, never the rest of a frame it has begun to send.
#[derive(Debug, Default)]
struct SendQueue {
    frames: std::collections::VecDeque<Vec<u8>>,
    queued_bytes: usize,
    current: Vec<u8>,
    sent: usize,
}

impl SendQueue {
    /// The Mega's serial transmit buffer is 64 bytes: a firmware that finds it full skips that
    /// telemetry, so what goes out is always recent.
    const MAX_QUEUED_BYTES: usize = 64;

    fn push(&mut self, bytes: &[u8]) {
        for frame in bytes.split_inclusive(|b| *b == 0) {
            self.queued_bytes += frame.len();
            self.frames.push_back(frame.to_vec());
        }
        while self.queued_bytes > Self::MAX_QUEUED_BYTES {
            match self.frames.pop_front() {
                Some(f) => self.queued_bytes -= f.len(),
                None => break,
            }
        }
    }

    /// Up to `budget` bytes to send now, in order.
    fn take(&mut self, budget: usize) -> Vec<u8> {
        let mut out = Vec::new();
        while out.len() < budget {
            if self.sent == self.current.len() {
                match self.frames.pop_front() {
                    Some(f) => {
                        self.queued_bytes -= f.len();
                        self.current = f;
                        self.sent = 0;
                    }
                    None => break,
                }
            }
            let n = (budget - out.len()).min(self.current.len() - self.sent);
            out.extend_from_slice(&self.current[self.sent..self.sent + n]);
            self.sent += n;
        }
        out
    }

    fn clear(&mut self) {
        self.frames.clear();
        self.queued_bytes = 0;
        self.current.clear();
        self.sent = 0;
    }
}

/// Runs the emulator on a new pseudo-terminal until `Quit` or the control channel closes.
/// `on_ready` gets the path the agent should open.
pub fn run<P: Plant>(
    mut firmware: Firmware<P>,
    options: PtyOptions,
    control: Receiver<Control>,
    on_ready: impl FnOnce(&str),
) -> Result<EmulatorStats> {
    let (mut master, slave) = TTYPort::pair().context("creating a pseudo-terminal")?;
    // The emulator keeps the slave end open so the pty survives the agent closing it.
    let path = slave.name().context("the pseudo-terminal has no name")?;
    master.set_timeout(Duration::from_millis(1))?;
    on_ready(&path);

    let mut to_agent = LinkFaults::new(options.seed);
    let mut to_firmware = LinkFaults::new(options.seed ^ 0x5eed);
    for l in [&mut to_agent, &mut to_firmware] {
        l.bit_error_rate = options.bit_error_rate;
        l.drop_rate = options.drop_rate;
    }
    let start = Instant::now();
    let mut paused_until: Option<Instant> = None;
    let mut outbox: Vec<u8> = firmware.boot();
    let mut queue = SendQueue::default();
    let mut bytes_sent: f64 = 0.0;
    let mut buf = [0u8; 512];
    let mut watchdog_was = false;
    loop {
        let turn = Turn {
            firmware: &mut firmware,
            to_agent: &mut to_agent,
            to_firmware: &mut to_firmware,
            queue: &mut queue,
            outbox: &mut outbox,
            paused_until: &mut paused_until,
        };
        if !turn.take_control(&control)? {
            break;
        }
        let paused = match paused_until {
            Some(t) if Instant::now() < t => true,
            Some(_) => {
                println!("EVENT cable_back");
                paused_until = None;
                false
            }
            None => false,
        };

        // Plant time follows real time, scaled; at most 50 ms of it per turn, so a stalled
        // process does not make the physics jump.
        let due_ms = (start.elapsed().as_secs_f64() * options.time_scale * 1e3) as u64;
        let lag = due_ms.saturating_sub(firmware.time_ms()).min(50);
        let telemetry = firmware.tick(lag);
        outbox.extend(telemetry);
        // Tests read these lines to see what the firmware did on its side of the wire.
        if firmware.watchdog_tripped() != watchdog_was {
            watchdog_was = firmware.watchdog_tripped();
            let what = if watchdog_was {
                "watchdog_tripped"
            } else {
                "watchdog_cleared"
            };
            println!(
                "EVENT {what} time_s={:.3}",
                firmware.time_ms() as f64 * 1e-3
            );
        }

        match master.read(&mut buf) {
            Ok(n) if n > 0 && !paused => {
                let bytes = to_firmware.apply(&buf[..n]);
                outbox.extend(firmware.receive(&bytes));
            }
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            // No agent has the port open right now: keep running the physics.
            Err(_) => std::thread::sleep(Duration::from_millis(1)),
        }

        queue.push(&outbox);
        outbox.clear();
        if paused {
            queue.clear();
            continue;
        }
        let budget = match options.pace_baud {
            Some(baud) => wire_budget(start, baud, &mut bytes_sent),
            None => usize::MAX,
        };
        let chunk = queue.take(budget);
        if !chunk.is_empty() {
            let wire = to_agent.apply(&chunk);
            if master.write_all(&wire).is_ok() {
                bytes_sent += chunk.len() as f64;
            }
        }
    }
    drop(slave);
    Ok(stats(&firmware, &to_agent, &to_firmware))
}

/// The emulator's figures so far.
fn stats<P: Plant>(fw: &Firmware<P>, a: &LinkFaults, f: &LinkFaults) -> EmulatorStats {
    EmulatorStats {
        to_agent: a.stats,
        to_firmware: f.stats,
        firmware_bad_frames: fw.bad_frames,
        firmware_good_frames: fw.good_frames,
        time_s: fw.time_ms() as f64 * 1e-3,
    }
}

/// How many bytes the paced wire may carry now: 8N1 is ten bits a byte; `bytes_sent` counts
/// what it carried (and what an idle wire let go by).
fn wire_budget(start: Instant, baud: u32, bytes_sent: &mut f64) -> usize {
    let allowed = start.elapsed().as_secs_f64() * f64::from(baud) / 10.0 - *bytes_sent;
    // A wire that was idle does not store up bandwidth.
    if allowed > 256.0 {
        *bytes_sent += allowed - 256.0;
    }
    allowed.clamp(0.0, 256.0) as usize
}

/// What one turn of the emulator's loop may change when the control channel asks.
struct Turn<'a, P: Plant> {
    firmware: &'a mut Firmware<P>,
    to_agent: &'a mut LinkFaults,
    to_firmware: &'a mut LinkFaults,
    queue: &'a mut SendQueue,
    outbox: &'a mut Vec<u8>,
    paused_until: &'a mut Option<Instant>,
}

impl<P: Plant> Turn<'_, P> {
    /// Carries out the control channel's next request, if any; false once it says quit or
    /// closes.
    fn take_control(self, control: &Receiver<Control>) -> Result<bool> {
        match control.try_recv() {
            Ok(Control::Pause(s)) => {
                println!("EVENT cable_pulled seconds={s}");
                *self.paused_until = Some(Instant::now() + Duration::from_secs_f64(s));
            }
            Ok(Control::Reset) => {
                println!("EVENT board_reset");
                self.queue.clear();
                *self.outbox = self.firmware.reboot();
            }
            Ok(Control::BitErrorRate(r)) => {
                self.to_agent.bit_error_rate = r;
                self.to_firmware.bit_error_rate = r;
            }
            Ok(Control::DropRate(r)) => {
                self.to_agent.drop_rate = r;
                self.to_firmware.drop_rate = r;
            }
            Ok(Control::Stats) => {
                let s = stats(self.firmware, self.to_agent, self.to_firmware);
                println!("STATS {}", serde_json::to_string(&s)?);
            }
            Ok(Control::Quit) | Err(TryRecvError::Disconnected) => return Ok(false),
            Err(TryRecvError::Empty) => {}
        }
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_overfull_queue_drops_whole_unsent_frames() {
        let mut q = SendQueue::default();
        let frame = |k: u8| {
            let mut f = vec![k; 46];
            f.push(0);
            f
        };
        q.push(&frame(1));
        let head = q.take(10);
        assert_eq!(head, vec![1; 10]);
        for k in 2..200 {
            q.push(&frame(k));
        }
        let rest = q.take(usize::MAX);
        // The frame begun first is finished, then whole frames follow, each with its delimiter.
        assert_eq!(rest[..36], [1; 36]);
        assert_eq!(rest[36], 0);
        assert!(rest[37..]
            .chunks(47)
            .all(|f| f.len() == 47 && f[46] == 0 && f[..46].iter().all(|b| *b == f[0])));
        assert!(rest.len() <= 37 + SendQueue::MAX_QUEUED_BYTES);
    }

    #[test]
    fn control_lines_parse_and_bad_ones_say_why() {
        assert_eq!(parse_control("pause 2.5"), Ok(Control::Pause(2.5)));
        assert_eq!(parse_control("ber 1e-4"), Ok(Control::BitErrorRate(1e-4)));
        assert_eq!(parse_control(" reset "), Ok(Control::Reset));
        assert!(parse_control("pause").unwrap_err().contains("SECONDS"));
        assert!(parse_control("ber 2")
            .unwrap_err()
            .contains("allowed [0, 0.5]"));
        assert!(parse_control("jump")
            .unwrap_err()
            .contains("unknown command"));
    }
}
