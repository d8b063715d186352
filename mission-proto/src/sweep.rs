//! Tunnel-size sweep (in progress).
