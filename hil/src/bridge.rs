//! The rig on a pseudo-terminal the agent opens like the Mega's USB port. AVR time follows wall
//! time (scaled); every byte the agent writes is queued for the firmware's UART, which takes it
//! at its baud rate as its receiver raises XON (nothing is dropped, unlike simavr's stock
//! uart_pty); every byte the firmware sends is written to the terminal as it leaves the UART.

use std::io::{Read, Write};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use serialport::{SerialPort, TTYPort};

use crate::board::LoopStats;
use crate::rig::Rig;

/// A command for the running bridge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Press (true) or release the e-stop button.
    EStop(bool),
    /// Print the statistics.
    Stats,
    /// Stop.
    Quit,
}

/// Parses a control line: `estop on|off`, `stats`, `quit`.
pub fn parse_control(line: &str) -> Result<Control, String> {
    let words: Vec<&str> = line.split_whitespace().collect();
    match words.as_slice() {
        ["estop", "on"] => Ok(Control::EStop(true)),
        ["estop", "off"] => Ok(Control::EStop(false)),
        ["stats"] => Ok(Control::Stats),
        ["quit"] | ["exit"] => Ok(Control::Quit),
        _ => Err(format!(
            "unknown command {line:?}; commands: estop on, estop off, stats, quit"
        )),
    }
}

/// What a run measured.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct BridgeStats {
    /// AVR time simulated, seconds.
    pub avr_s: f64,
    /// Wall time, seconds.
    pub wall_s: f64,
    /// AVR seconds per wall second.
    pub speed: f64,
    /// Bytes the agent sent to the firmware.
    pub bytes_to_firmware: u64,
    /// Bytes the firmware sent to the agent.
    pub bytes_to_agent: u64,
    /// Bytes lost between the terminal and the firmware's UART (must stay 0).
    pub bytes_lost: u64,
    /// Longest run behind wall time, AVR ms.
    pub max_lag_ms: u64,
    /// Longest wall time between two looks at the terminal, ms: past the agent's 100 ms link
    /// time-out, the agent saw silence because the rig stalled, not because the firmware did.
    pub max_stall_ms: u64,
    /// The firmware's control step.
    pub loop_stats: LoopStats,
}

/// Asks for a higher scheduling priority (nice -10) for every thread of this process, where
/// allowed (threads started later inherit it): the agent declares the link lost after 100 ms of
/// wall time without telemetry, so on a busy machine neither the firmware's clock nor an
/// in-process agent must be starved. Returns whether it was granted.
pub fn raise_priority() -> bool {
    let mut granted = true;
    let tasks = std::fs::read_dir("/proc/self/task")
        .into_iter()
        .flatten()
        .flatten();
    for t in tasks {
        if let Some(tid) = t
            .file_name()
            .to_str()
            .and_then(|n| n.parse::<libc::id_t>().ok())
        {
            // SAFETY: a plain system call on one of this process's thread ids.
            granted &= unsafe { libc::setpriority(libc::PRIO_PROCESS, tid, -10) } == 0;
        }
    }
    granted
}

/// Asks the real-time round-robin policy for the calling thread (the rig's), where allowed:
/// at nice -10 a busy 2-core machine (load 11) still left the rig 100 ms without the CPU and
/// at half of wall speed, and the agent then declares the link lost. The kernel's real-time
/// throttling (95 % by default) keeps the rest of the machine alive while the rig catches up.
/// Returns whether it was granted.
pub fn run_in_real_time() -> bool {
    let param = libc::sched_param { sched_priority: 10 };
    // SAFETY: a plain system call on the calling thread (pid 0) with a valid parameter.
    unsafe { libc::sched_setscheduler(0, libc::SCHED_RR, &param) == 0 }
}

/// Runs the rig on a new pseudo-terminal until `Quit` or the control channel closes;
/// `on_ready` gets the path the agent should open.
pub fn run(
    mut rig: Rig,
    time_scale: f64,
    control: Receiver<Control>,
    on_ready: impl FnOnce(&str),
) -> Result<BridgeStats> {
    if !run_in_real_time() && !raise_priority() {
        tracing::debug!("running at normal priority (sched_setscheduler and setpriority refused)");
    }
    let (mut master, slave) = TTYPort::pair().context("creating a pseudo-terminal")?;
    // The bridge keeps the slave end open so the terminal survives the agent closing it.
    let path = slave.name().context("the pseudo-terminal has no name")?;
    master.set_timeout(Duration::from_millis(0))?;
    on_ready(&path);
    let start = Instant::now();
    let start_ms = rig.time_ms();
    let mut stats = BridgeStats::default();
    let mut buf = [0u8; 1024];
    let mut pending_out: Vec<u8> = Vec::new();
    let mut last_look = Instant::now();
    loop {
        let look = Instant::now();
        stats.max_stall_ms = stats
            .max_stall_ms
            .max(look.duration_since(last_look).as_millis() as u64);
        last_look = look;
        match control.try_recv() {
            Ok(Control::EStop(on)) => rig.press_estop(on),
            Ok(Control::Stats) => println!(
                "STATS {}",
                serde_json::to_string(&finish(&rig, &stats, start, start_ms))?
            ),
            Ok(Control::Quit) | Err(TryRecvError::Disconnected) => break,
            Err(TryRecvError::Empty) => {}
        }
        let due_ms = start_ms + (start.elapsed().as_secs_f64() * time_scale * 1e3) as u64;
        stats.max_lag_ms = stats.max_lag_ms.max(due_ms.saturating_sub(rig.time_ms()));
        let mut stepped = false;
        // At most 5 ms of AVR time between looks at the terminal.
        for _ in 0..5 {
            if rig.time_ms() >= due_ms {
                break;
            }
            rig.step_ms()?;
            stepped = true;
            pending_out.extend(rig.take());
        }
        match master.read(&mut buf) {
            Ok(n) if n > 0 => {
                stats.bytes_to_firmware += n as u64;
                let took = rig.send(&buf[..n]);
                stats.bytes_lost += (n - took) as u64;
            }
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            // No agent has the port open right now: the firmware runs on.
            Err(_) => {}
        }
        if !pending_out.is_empty() {
            match master.write(&pending_out) {
                Ok(n) => {
                    stats.bytes_to_agent += n as u64;
                    pending_out.drain(..n);
                }
                Err(_) => {
                    // Nobody reads the terminal: what the firmware says goes nowhere, as on a
                    // USB port with no host.
                    if pending_out.len() > 65536 {
                        pending_out.clear();
                    }
                }
            }
        }
        if !stepped {
            std::thread::sleep(Duration::from_micros(300));
        }
    }
    drop(slave);
    Ok(finish(&rig, &stats, start, start_ms))
}

fn finish(rig: &Rig, stats: &BridgeStats, start: Instant, start_ms: u64) -> BridgeStats {
    let wall_s = start.elapsed().as_secs_f64();
    let avr_s = (rig.time_ms() - start_ms) as f64 * 1e-3;
    BridgeStats {
        avr_s,
        wall_s,
        speed: if wall_s > 0.0 { avr_s / wall_s } else { 0.0 },
        loop_stats: rig.loop_stats(),
        ..*stats
    }
}
