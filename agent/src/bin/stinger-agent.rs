//! `stinger-agent`: the mission agent binary (all of it lives in `stinger_agent::cli`).

fn main() -> std::process::ExitCode {
    stinger_agent::cli::main()
}
