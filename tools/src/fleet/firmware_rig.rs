//! `stingerctl mission --backend firmware`: the firmware (`firmware/`) built if needed, run in
//! simavr in the loop with the simulator (`stinger-hil`), on a pseudo-terminal the agent's
//! serial backend opens.

use std::sync::mpsc::Sender;
use std::thread::JoinHandle;

use stinger_hil::bridge::{self, BridgeStats, Control};

/// The firmware running on its pseudo-terminal; stopped when dropped or by [`Self::stop`].
pub struct FirmwareRig {
    /// The pseudo-terminal the agent should open.
    pub path: String,
    control: Sender<Control>,
    thread: Option<JoinHandle<anyhow::Result<BridgeStats>>>,
}

impl FirmwareRig {
    /// Builds the firmware (make decides whether anything changed), boots it over `scenario`'s
    /// simulated robot and bridges it at `time_scale` times wall time.
    pub fn start(scenario: &str, time_scale: f64) -> anyhow::Result<Self> {
        anyhow::ensure!(
            (1.0..=10.0).contains(&time_scale),
            "--firmware-time-scale {time_scale} is out of range; allowed [1, 10] (the agent's clock assumes the robot's runs at least at wall speed)"
        );
        let elf = stinger_hil::elf::build()?;
        // Before the agent's threads start, so they inherit it.
        bridge::raise_priority();
        let scenario = stinger_sim::resolve_scenario(scenario)?;
        let rig = stinger_hil::Rig::new(&elf, &scenario)?;
        let (control, rx) = std::sync::mpsc::channel();
        let (path_tx, path_rx) = std::sync::mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("stinger-hil".into())
            .spawn(move || {
                bridge::run(rig, time_scale, rx, |p| {
                    let _ = path_tx.send(p.to_string());
                })
            })?;
        let path = match path_rx.recv() {
            Ok(p) => p,
            Err(_) => {
                let why = thread
                    .join()
                    .map_err(|_| anyhow::anyhow!("the firmware bridge panicked"))?
                    .err()
                    .map(|e| e.to_string())
                    .unwrap_or_default();
                anyhow::bail!("the firmware bridge did not start: {why}");
            }
        };
        println!(
            "firmware {} in simavr (ATmega2560, 16 MHz), {time_scale}x wall time, on {path}",
            elf.display()
        );
        Ok(Self {
            path,
            control,
            thread: Some(thread),
        })
    }

    /// Stops the firmware; returns what the run measured.
    pub fn stop(mut self) -> anyhow::Result<BridgeStats> {
        let _ = self.control.send(Control::Quit);
        match self.thread.take() {
            Some(t) => t
                .join()
                .map_err(|_| anyhow::anyhow!("the firmware bridge panicked"))?,
            None => anyhow::bail!("the firmware bridge already stopped"),
        }
    }
}

impl Drop for FirmwareRig {
    fn drop(&mut self) {
        let _ = self.control.send(Control::Quit);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Prints what the firmware run measured.
pub fn print_stats(s: &BridgeStats) {
    println!(
        "firmware: {:.1} s of AVR time in {:.1} s of wall time ({:.2}x, at most {} ms behind, longest stall {} ms); control step {:.0} cycles mean, {} max (of 16000 a tick); {} bytes to the firmware, {} from it, {} lost",
        s.avr_s,
        s.wall_s,
        s.speed,
        s.max_lag_ms,
        s.max_stall_ms,
        s.loop_stats.mean_cycles,
        s.loop_stats.max_cycles,
        s.bytes_to_firmware,
        s.bytes_to_agent,
        s.bytes_lost
    );
}
