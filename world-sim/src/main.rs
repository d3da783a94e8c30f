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
    let cli = Cli::parse();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("a tokio runtime");
    ExitCode::from(rt.block_on(world_sim::shell::run_role(cli.args)))
}
