//! The tether CLI, built inside the tests package (see Cargo.toml for why).

use std::process::ExitCode;

fn main() -> ExitCode {
    launch::init_tracing();
    launch::run(std::env::args_os())
}
