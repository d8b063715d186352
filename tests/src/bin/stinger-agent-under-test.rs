//! The `stinger-agent` program, built as a binary of this crate so the end-to-end tests can
//! spawn it through `CARGO_BIN_EXE_*` (cargo builds a crate's own binaries before its tests,
//! but not other crates'). It is the same code, `stinger_agent::cli::main_with`, plus one thing
//! the shipped program does not have: the test-only fault injection
//! (`stinger_tests::fault_injection`, `--test-fault-slip LEG@DEPTH_MM`), refused in secure mode.

use std::process::ExitCode;

use stinger_tests::fault_injection::{split_command_line, SlipAtDepth};

fn main() -> ExitCode {
    let (args, slip) = match split_command_line(std::env::args_os().collect()) {
        Ok(split) => split,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let hook: Option<stinger_agent::cli::SimHook> = slip.map(|(spec, log)| {
        eprintln!(
            "TEST FAULT ARMED: the {} tip's rock crumbles at {:.1} mm of a hole (test program only)",
            spec.leg.name(),
            spec.at_depth_m * 1e3
        );
        Box::new(move |sim| {
            Box::new(SlipAtDepth::new(sim, spec, log)) as Box<dyn stinger_control::backend::Backend + Send>
        }) as stinger_agent::cli::SimHook
    });
    stinger_agent::cli::main_with(args, hook)
}
