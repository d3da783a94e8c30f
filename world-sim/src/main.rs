//! The `world-sim` process (see `world_sim::shell`).

use clap::Parser;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "world-sim",
    version,
    about = "The world of a tether mission, as a Zenoh process"
)]
struct Cli {
    #[command(flatten)]
    args: world_sim::shell::WorldArgs,
}

fn main() -> ExitCode {
    protocol::cli::init_tracing();
    ExitCode::from(protocol::cli::run_process(world_sim::shell::run_role(
        Cli::parse().args,
    )))
}
