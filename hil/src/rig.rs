//! [`Rig`]: the firmware on its board in simavr, in the loop with the simulator, stepped one
//! millisecond of AVR time at a time. Outputs (PWM duty, direction, drivers' enable) drive the
//! simulated actuators; the simulated positions, forces, switches and supply come back through
//! the firmware's own inputs (encoder edges, HX711 bits, pin levels, ADC).

use std::path::Path;

use stinger_control::backend::Backend;
use stinger_control::sim_backend::SimBackend;
use stinger_proto::{RobotSpec, SensorFrame, Setpoints};
use stinger_sim::scenario::Scenario;

use crate::board::{Board, LoopStats, Outputs, F_CPU_HZ};
use crate::wiring;

/// AVR cycles per millisecond.
pub const CYCLES_PER_MS: u64 = F_CPU_HZ as u64 / 1000;

/// Encoder positions the firmware assumes at power-up (config.h: the stowed pose).
pub const BOOT_COUNTS: [i32; 7] = [0, 0, 0, -1571, -1571, 0, 0];

/// Force each leg presses with before this world's deployment robot lets go. The same fixture
/// as the firmware emulator's world (serial/src/emulator/cli.rs, copied: protocol v1
/// carries no hand-over, so the holder cannot follow the controller): it lets go once every leg
/// presses on rock and grips again when all retract.
const RELEASE_FORCE_N: f64 = 70.0;

/// Why the rig could not start or go on.
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// The board (simavr) failed.
    #[error(transparent)]
    Board(#[from] crate::board::BoardError),
    /// The simulator would not take the scenario.
    #[error("simulator: {0}")]
    Sim(String),
    /// The scenario's robot is not in the pose the firmware's incremental encoders start from.
    #[error("the scenario starts with encoder counts {found:?}; the firmware boots assuming the stowed pose {BOOT_COUNTS:?} (legs retracted, joints folded, drill back)")]
    BootPose {
        /// What the scenario's first frame shows.
        found: [i32; 7],
    },
}

/// The firmware and the simulated robot, closed in a loop.
pub struct Rig {
    board: Board,
    sim: SimBackend,
    spec: RobotSpec,
    frame: SensorFrame,
    ms: u64,
    estop_pressed: bool,
    cells_alive: [bool; 4],
    setpoints: Setpoints,
    bytes_sent: u64,
}

impl Rig {
    /// Boots the firmware `elf` on a fresh board over the scenario's simulated robot.
    pub fn new(elf: &Path, scenario: &Scenario) -> Result<Self, RigError> {
        let mut sim = SimBackend::new(scenario, 1e-3).map_err(|e| RigError::Sim(e.to_string()))?;
        sim.configure().map_err(|e| RigError::Sim(e.to_string()))?;
        let frame = sim.advance(&Setpoints::STOP, 1e-3);
        let spec = scenario.robot.clone();
        let counts = wiring::encoder_counts(sim.simulator().truth(), &spec);
        if counts
            .iter()
            .zip(BOOT_COUNTS)
            .any(|(c, b)| (c - b).abs() > 1)
        {
            return Err(RigError::BootPose { found: counts });
        }
        let mut board = Board::new(elf)?;
        for (i, c) in counts.iter().enumerate() {
            board.init_encoder(i, *c);
        }
        let mut rig = Self {
            board,
            sim,
            spec,
            frame,
            ms: 0,
            estop_pressed: false,
            cells_alive: [true; 4],
            setpoints: Setpoints::STOP,
            bytes_sent: 0,
        };
        rig.apply_inputs();
        Ok(rig)
    }

    fn apply_inputs(&mut self) {
        let f = &self.frame;
        let truth = self.sim.simulator().truth();
        for (i, c) in wiring::encoder_counts(truth, &self.spec).iter().enumerate() {
            self.board.set_encoder(i, *c);
        }
        for (i, raw) in wiring::cell_counts(f).iter().enumerate() {
            self.board.set_cell(i, *raw, self.cells_alive[i]);
        }
        for (k, pressed) in wiring::switch_levels(f).iter().enumerate() {
            self.board.set_pin('C', 4 + k as u8, *pressed);
        }
        // The e-stop loop is closed (low) unless the button is pressed; no driver fault (high).
        self.board.set_pin('C', 2, self.estop_pressed);
        self.board.set_pin('C', 1, true);
        let mv = wiring::supply_adc_mv(f);
        self.board.set_adc_mv(0, mv);
    }

    /// One millisecond of AVR time, then one simulator step under the outputs it left.
    pub fn step_ms(&mut self) -> Result<(), RigError> {
        self.board.run_until((self.ms + 1) * CYCLES_PER_MS)?;
        let out = self.board.outputs();
        self.setpoints = wiring::setpoints(&out, self.sim.simulator().truth(), &self.spec);
        self.frame = self.sim.advance(&self.setpoints, 1e-3);
        self.holder_fixture();
        self.ms += 1;
        self.apply_inputs();
        Ok(())
    }

    fn holder_fixture(&mut self) {
        let held = self.sim.holder(None).is_some_and(|r| r.load_fraction > 0.0);
        let pressed = self.frame.leg_force_n.iter().all(|f| *f >= RELEASE_FORCE_N);
        let retracting = self.setpoints.leg_velocity_mps.iter().all(|v| *v < 0.0);
        if retracting && !held {
            self.sim.holder(Some(1.0));
        } else if pressed && held && !retracting {
            self.sim.holder(Some(0.0));
        }
    }

    /// Runs `ms` milliseconds.
    pub fn run_ms(&mut self, ms: u64) -> Result<(), RigError> {
        for _ in 0..ms {
            self.step_ms()?;
        }
        Ok(())
    }

    /// Bytes for the firmware's UART (fed as fast as its receiver takes them).
    pub fn send(&mut self, bytes: &[u8]) -> usize {
        let took = self.board.uart_push(bytes);
        self.bytes_sent += took as u64;
        took
    }

    /// Whether the firmware has read every byte sent so far.
    pub fn delivered(&self) -> bool {
        self.board.uart_rx_read().0 == self.bytes_sent
    }

    /// Bytes queued for the UART and not yet taken.
    pub fn send_pending(&self) -> usize {
        self.board.uart_pending()
    }

    /// Bytes the firmware has read from its UART, and when it read the last (AVR ms).
    pub fn uart_rx_read(&self) -> (u64, f64) {
        let (n, cycle) = self.board.uart_rx_read();
        (n, cycle as f64 / CYCLES_PER_MS as f64)
    }

    /// The board, for register-level checks.
    pub fn board(&self) -> &Board {
        &self.board
    }

    /// What the firmware sent since the last call.
    pub fn take(&mut self) -> Vec<u8> {
        self.board.uart_take()
    }

    /// The motor outputs now.
    pub fn outputs(&self) -> Outputs {
        self.board.outputs()
    }

    /// What the simulated robot's sensors read now (ground truth for tests).
    pub fn frame(&self) -> &SensorFrame {
        &self.frame
    }

    /// The robot's description.
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// AVR time since reset, ms.
    pub fn time_ms(&self) -> u64 {
        self.ms
    }

    /// AVR cycles since reset.
    pub fn cycle(&self) -> u64 {
        self.board.cycle()
    }

    /// Presses (or releases) the e-stop button.
    pub fn press_estop(&mut self, pressed: bool) {
        self.estop_pressed = pressed;
        self.apply_inputs();
    }

    /// Drives the test build's hang pin (PF7, `build/stinger-hang.elf` only: high hangs the
    /// firmware's main loop while an agent is connected; the flashing build ignores it).
    pub fn request_hang(&mut self, hang: bool) {
        self.board.set_pin('F', 7, hang);
    }

    /// Resets of the chip since boot (its hardware watchdog's).
    pub fn resets(&self) -> u32 {
        self.board.resets()
    }

    /// Makes load cell `i` stop answering (or answer again).
    pub fn set_cell_alive(&mut self, i: usize, alive: bool) {
        if let Some(c) = self.cells_alive.get_mut(i) {
            *c = alive;
        }
        self.apply_inputs();
    }

    /// The firmware's control-step timing.
    pub fn loop_stats(&self) -> LoopStats {
        self.board.loop_stats()
    }

    /// Bytes the firmware sent that the board's ring had to drop.
    pub fn uart_out_dropped(&self) -> u32 {
        self.board.uart_out_dropped()
    }

    /// The simulator, for the world's acts.
    pub fn sim_mut(&mut self) -> &mut SimBackend {
        &mut self.sim
    }
}
