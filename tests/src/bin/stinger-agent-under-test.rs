//! The `stinger-agent` program, built as a binary of this crate so the end-to-end tests can
//! spawn it through `CARGO_BIN_EXE_*` (cargo builds a crate's own binaries before its tests,
//! but not other crates'). It is the same code: `stinger_agent::cli::main`.

fn main() -> std::process::ExitCode {
    stinger_agent::cli::main()
}
