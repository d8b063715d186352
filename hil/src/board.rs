//! [`Board`]: the ATmega2560 in simavr with the Stinger's board around it (csrc/board.c): the
//! UART's byte rings, the HX711 cells, the encoders, the switches and the motor outputs.

use std::path::Path;

/// Why the board could not be made.
#[derive(Debug, thiserror::Error)]
pub enum BoardError {
    /// This build has no simavr (its headers were missing when it was compiled).
    #[error("simavr is not available in this build (install libsimavr-dev and libelf-dev, then rebuild)")]
    NoSimavr,
    /// simavr could not load the ELF.
    #[error("simavr could not load the firmware {0}")]
    Load(String),
    /// The CPU stopped (crashed, or the program ended).
    #[error("the AVR stopped at cycle {cycle} (simavr state {state})")]
    Stopped {
        /// Cycle count when it stopped.
        cycle: u64,
        /// simavr's cpu state.
        state: i32,
    },
}

/// Motor outputs as the pins carry them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    /// Signed duty per actuator (legs C/L/R, joints L/R, feed, alignment, spindle), -1..1.
    pub duty: [f64; 8],
    /// The drivers' common enable (sleep) line.
    pub drivers_on: bool,
}

impl Outputs {
    /// Every motor still.
    pub fn all_off(&self) -> bool {
        self.duty.iter().all(|d| *d == 0.0)
    }
}

/// Control-step timing measured on the firmware's loop pin.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct LoopStats {
    /// Longest control step, cycles.
    pub max_cycles: u64,
    /// Mean control step, cycles.
    pub mean_cycles: f64,
    /// Steps measured.
    pub steps: u64,
}

#[cfg(simavr)]
mod ffi {
    use std::ffi::{c_char, c_int, c_void};
    extern "C" {
        pub fn board_new(elf: *const c_char, frequency: u32) -> *mut c_void;
        pub fn board_free(b: *mut c_void);
        pub fn board_run_until(b: *mut c_void, cycle: u64) -> c_int;
        pub fn board_cycle(b: *const c_void) -> u64;
        pub fn board_resets(b: *const c_void) -> u32;
        pub fn board_uart_push(b: *mut c_void, bytes: *const u8, n: u32) -> u32;
        pub fn board_uart_pending(b: *const c_void) -> u32;
        pub fn board_uart_take(b: *mut c_void, out: *mut u8, cap: u32) -> u32;
        pub fn board_outputs(b: *const c_void, duty: *mut i32, drivers_on: *mut u8);
        pub fn board_set_encoder(b: *mut c_void, i: c_int, count: i32);
        pub fn board_init_encoder(b: *mut c_void, i: c_int, count: i32);
        pub fn board_encoder_at(b: *const c_void, i: c_int) -> i32;
        pub fn board_set_cell(b: *mut c_void, i: c_int, raw: i32, alive: u8);
        pub fn board_set_pin(b: *mut c_void, port: c_char, bit: c_int, level: c_int);
        pub fn board_set_adc_mv(b: *mut c_void, channel: c_int, mv: u32);
        pub fn board_loop_stats(b: *const c_void, max: *mut u64, total: *mut u64, count: *mut u64);
        pub fn board_uart_out_dropped(b: *const c_void) -> u32;
        pub fn board_uart_rx_read(b: *const c_void, last_cycle: *mut u64) -> u64;
        pub fn board_peek(b: *const c_void, addr: u16) -> u8;
    }
}

/// The AVR's clock.
pub const F_CPU_HZ: u32 = 16_000_000;

/// simavr states that end a run (sim_avr.h: cpu_Done, cpu_Crashed).
#[cfg(simavr)]
const CPU_DONE: i32 = 6;
#[cfg(simavr)]
const CPU_CRASHED: i32 = 7;

/// The simulated board. Not `Send`-shared: one thread drives it.
pub struct Board {
    #[cfg(simavr)]
    raw: *mut std::ffi::c_void,
}

// The board's C state is owned by this value alone and touched by one thread at a time.
unsafe impl Send for Board {}

#[cfg(simavr)]
impl Board {
    /// Loads the ELF into a fresh ATmega2560 at 16 MHz with the board around it.
    pub fn new(elf: &Path) -> Result<Self, BoardError> {
        let path = std::ffi::CString::new(elf.to_string_lossy().as_bytes())
            .map_err(|_| BoardError::Load(elf.display().to_string()))?;
        if !elf.is_file() {
            return Err(BoardError::Load(format!(
                "{} (no such file)",
                elf.display()
            )));
        }
        // SAFETY: a valid C string; board_new returns null on failure.
        let raw = unsafe { ffi::board_new(path.as_ptr(), F_CPU_HZ) };
        if raw.is_null() {
            return Err(BoardError::Load(elf.display().to_string()));
        }
        Ok(Self { raw })
    }

    /// Runs the AVR until its cycle count reaches `cycle`.
    pub fn run_until(&mut self, cycle: u64) -> Result<(), BoardError> {
        // SAFETY: raw is a live board (freed only in Drop).
        let state = unsafe { ffi::board_run_until(self.raw, cycle) };
        if state == CPU_DONE || state == CPU_CRASHED {
            return Err(BoardError::Stopped {
                cycle: self.cycle(),
                state,
            });
        }
        Ok(())
    }

    /// AVR cycles since reset.
    pub fn cycle(&self) -> u64 {
        unsafe { ffi::board_cycle(self.raw) }
    }

    /// Resets of the chip since the board was made (its watchdog's; power-on not counted).
    pub fn resets(&self) -> u32 {
        unsafe { ffi::board_resets(self.raw) }
    }

    /// Queues bytes for UART0's receiver (fed as the UART raises XON); returns how many fitted.
    pub fn uart_push(&mut self, bytes: &[u8]) -> usize {
        let n = u32::try_from(bytes.len()).unwrap_or(u32::MAX);
        unsafe { ffi::board_uart_push(self.raw, bytes.as_ptr(), n) as usize }
    }

    /// Bytes queued that the UART has not taken yet.
    pub fn uart_pending(&self) -> usize {
        unsafe { ffi::board_uart_pending(self.raw) as usize }
    }

    /// Bytes the firmware sent since the last call.
    pub fn uart_take(&mut self) -> Vec<u8> {
        let mut out = vec![0u8; 4096];
        let n = unsafe { ffi::board_uart_take(self.raw, out.as_mut_ptr(), out.len() as u32) };
        out.truncate(n as usize);
        out
    }

    /// Bytes the board's ring had to drop (never, unless nobody takes them).
    pub fn uart_out_dropped(&self) -> u32 {
        unsafe { ffi::board_uart_out_dropped(self.raw) }
    }

    /// Bytes the firmware has read from its UART, and the cycle it read the last one.
    pub fn uart_rx_read(&self) -> (u64, u64) {
        let mut last = 0u64;
        let n = unsafe { ffi::board_uart_rx_read(self.raw, &mut last) };
        (n, last)
    }

    /// One byte of the AVR's data space (I/O registers from 0x20, RAM from 0x200).
    pub fn peek(&self, addr: u16) -> u8 {
        unsafe { ffi::board_peek(self.raw, addr) }
    }

    /// The motor outputs now.
    pub fn outputs(&self) -> Outputs {
        let mut duty = [0i32; 8];
        let mut on = 0u8;
        unsafe { ffi::board_outputs(self.raw, duty.as_mut_ptr(), &mut on) };
        Outputs {
            duty: duty.map(|d| f64::from(d) / 10_000.0),
            drivers_on: on != 0,
        }
    }

    /// The position encoder `i` should reach (edges follow at the board's edge rate).
    pub fn set_encoder(&mut self, i: usize, count: i32) {
        unsafe { ffi::board_set_encoder(self.raw, i as i32, count) }
    }

    /// Sets encoder `i`'s pins to the state of position `count`, with no edges.
    pub fn init_encoder(&mut self, i: usize, count: i32) {
        unsafe { ffi::board_init_encoder(self.raw, i as i32, count) }
    }

    /// Where encoder `i`'s pins are.
    pub fn encoder_at(&self, i: usize) -> i32 {
        unsafe { ffi::board_encoder_at(self.raw, i as i32) }
    }

    /// Load cell `i`'s next conversion (24-bit raw), and whether it answers at all.
    pub fn set_cell(&mut self, i: usize, raw: i32, alive: bool) {
        unsafe { ffi::board_set_cell(self.raw, i as i32, raw, u8::from(alive)) }
    }

    /// Drives an input pin.
    pub fn set_pin(&mut self, port: char, bit: u8, high: bool) {
        unsafe {
            ffi::board_set_pin(
                self.raw,
                port as u8 as std::ffi::c_char,
                i32::from(bit),
                i32::from(high),
            )
        }
    }

    /// An analog input, millivolts.
    pub fn set_adc_mv(&mut self, channel: u8, mv: u32) {
        unsafe { ffi::board_set_adc_mv(self.raw, i32::from(channel), mv) }
    }

    /// The control step's timing so far.
    pub fn loop_stats(&self) -> LoopStats {
        let (mut max, mut total, mut count) = (0, 0, 0);
        unsafe { ffi::board_loop_stats(self.raw, &mut max, &mut total, &mut count) };
        LoopStats {
            max_cycles: max,
            mean_cycles: if count > 0 {
                total as f64 / count as f64
            } else {
                0.0
            },
            steps: count,
        }
    }
}

#[cfg(simavr)]
impl Drop for Board {
    fn drop(&mut self) {
        unsafe { ffi::board_free(self.raw) }
    }
}

#[cfg(not(simavr))]
impl Board {
    /// This build has no simavr.
    pub fn new(_elf: &Path) -> Result<Self, BoardError> {
        Err(BoardError::NoSimavr)
    }
}

/// Whether this build can run the firmware at all.
pub const HAS_SIMAVR: bool = cfg!(simavr);
