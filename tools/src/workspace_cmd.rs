//! `stingerctl workspace` (in progress).
/// Arguments of `stingerctl workspace`.
#[derive(clap::Args, Debug)]
pub struct Args {}
/// Runs the subcommand.
pub fn run(_args: Args) -> anyhow::Result<std::process::ExitCode> {
    Ok(std::process::ExitCode::SUCCESS)
}
