//! `support-robot`: a fleet robot of docs/fleet.md (all of it lives in `stinger_agent::fleet_robot`).

fn main() -> std::process::ExitCode {
    stinger_agent::fleet_robot::cli::support_main()
}
