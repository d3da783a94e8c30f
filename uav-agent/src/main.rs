//! The `uav-agent` process (see `uav_agent::shell`).

use clap::Parser;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "uav-agent",
    version,
    about = "The UAV of a tether mission, as a Zenoh process"
)]
struct Cli {
    #[command(flatten)]
    args: protocol::cli::AgentArgs,
}

fn main() -> ExitCode {
    protocol::cli::init_tracing();
    ExitCode::from(protocol::cli::run_process(uav_agent::shell::run_role(
        Cli::parse().args,
    )))
}
