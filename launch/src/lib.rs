//! The `tether` command line as a library, so tests can drive it in-process and the binary
//! stays a two-line `main`.
//!
//! Exit codes: 0 success, 1 a result that is not a success (a check that failed), 2 usage or
//! input errors. Errors name what is wrong; nothing here panics on bad input.

mod bench;
mod bench_online;
mod bench_transport;
pub mod check;
mod cli;
mod compare_cmd;
mod drawn;
pub mod engine;
pub mod events_out;
mod exit;
mod export;
pub mod faults_cmd;
mod input;
mod mcap;
mod optimum_cmd;
mod plan_cmd;
pub mod render;
pub mod replay;
mod run_cmd;
mod sim_cmd;
pub mod sweep;
pub mod trace;
mod tsp_cmd;

pub use cli::{Cli, Command};
pub use exit::{CliError, EXIT_FAILURE, EXIT_OK, EXIT_USAGE};

use clap::Parser;
use std::ffi::OsString;
use std::process::ExitCode;

/// Logs go to stderr, filtered by RUST_LOG (the same set-up as every role process).
pub use protocol::cli::init_tracing;

/// Parses the arguments, runs the command, and maps the outcome to an exit code.
pub fn run<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        // Help and version go to stdout with exit 0.
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::from(EXIT_OK);
        }
        // A usage error reads like every other error: `tether: ...` on stderr, exit 2.
        Err(e) => {
            let text = e.render().to_string();
            let text = text.strip_prefix("error: ").unwrap_or(&text);
            eprint!("tether: {text}");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    let mut out = std::io::stdout().lock();
    match dispatch(cli, &mut out) {
        Ok(code) => ExitCode::from(code),
        // The reader went away (`tether plan | head`): nothing left to say to anyone.
        Err(CliError::Output(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            ExitCode::from(EXIT_OK)
        }
        Err(e) => {
            eprintln!("tether: {e:#}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// Runs one parsed command, writing its output to `out`. Returns the exit code.
pub fn dispatch(cli: Cli, out: &mut dyn std::io::Write) -> Result<u8, CliError> {
    match cli.command {
        Command::Plan(a) => plan_cmd::run(&a, out),
        Command::Sim(a) => sim_cmd::run(&a, out),
        Command::Run(a) => run_cmd::run(&a, out),
        Command::World(a) => Ok(protocol::cli::run_process(world_sim::shell::run_role(a))),
        Command::Agent(cli::AgentKind::Uav(a)) => {
            Ok(protocol::cli::run_process(uav_agent::shell::run_role(a)))
        }
        Command::Agent(cli::AgentKind::Ugv(a)) => {
            Ok(protocol::cli::run_process(ugv_agent::shell::run_role(a)))
        }
        Command::Check(a) => check::run(&a, out),
        Command::Sweep(a) => sweep::run(&a, out),
        Command::SweepDiff(a) => sweep::diff::run(&a, out),
        Command::Compare(a) => compare_cmd::run(&a, out),
        Command::Render(a) => render::run(&a, out),
        Command::Replay(a) => replay::run(&a, out),
        Command::Export(a) => export::run(&a, out),
        Command::Faults(a) => faults_cmd::run(&a, out),
        Command::Optimum(a) => optimum_cmd::run(&a, out),
        Command::Tsp(a) => tsp_cmd::run(&a, out),
        Command::Bench(b) => bench::run(&b, out),
    }
}
