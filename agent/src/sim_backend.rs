//! The simulator behind the `Backend` trait (in progress: waits for the simulator).
