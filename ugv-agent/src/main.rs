//! The `ugv-agent` process (see `ugv_agent::shell`).

use clap::Parser;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ugv-agent",
    version,
    about = "The UGV of a tether mission, as a Zenoh process"
)]
struct Cli {
    #[command(flatten)]
    args: protocol::cli::AgentArgs,
}

fn main() -> ExitCode {
    protocol::cli::init_tracing();
    ExitCode::from(protocol::cli::run_process(ugv_agent::shell::run_role(
        Cli::parse().args,
    )))
}
