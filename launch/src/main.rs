//! `tether`: the one command users run. Argument handling and output only; the work is in the
//! library crates.

use std::process::ExitCode;

fn main() -> ExitCode {
    launch::init_tracing();
    launch::run(std::env::args_os())
}
