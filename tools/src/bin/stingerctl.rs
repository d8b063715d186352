//! `stingerctl`: the Stinger's command-line tool. Each subcommand lives in its own module of the
//! `stinger_tools` library; this file only parses and dispatches.

use clap::{Parser, Subcommand};

/// Command-line tool for the Stinger self-bracing drilling robot.
#[derive(Parser, Debug)]
#[command(name = "stingerctl", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Reachable workspace of the body for three anchor points (paper Fig. 2).
    Workspace(stinger_tools::workspace_cmd::Args),
}

fn main() -> std::process::ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Workspace(args) => stinger_tools::workspace_cmd::run(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
