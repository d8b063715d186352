//! The Stinger's firmware (`firmware/`, C for the ATmega2560) in simavr, in the loop with the
//! simulator, bridged to a pseudo-terminal so the unchanged agent runs against it.
//!
//! - [`board`]: the ATmega2560 in simavr and the board's parts around it (csrc/board.c): UART
//!   rings fed on XON, HX711 cells, quadrature encoders, switches, motor outputs.
//! - [`wiring`]: the pure mapping between the simulator's SI world and the board's signals.
//! - [`rig`]: firmware and simulator closed in a loop, one millisecond of AVR time a step.
//! - [`link`]: the agent's protocol spoken straight to a rig in AVR time (a controller backend).
//! - [`bridge`]: the rig on a pseudo-terminal, paced to wall time.
//! - [`cli`]: the `stinger-hil` program.
//! - [`elf`]: building and finding the firmware; the skip-or-fail rule for tests.

pub mod board;
pub mod bridge;
pub mod cli;
pub mod elf;
pub mod link;
pub mod rig;
pub mod wiring;

pub use board::{Board, BoardError, LoopStats, Outputs};
pub use rig::{Rig, RigError};
