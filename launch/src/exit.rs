//! Errors at the binary's edge and the exit codes they map to.

use thiserror::Error;

pub const EXIT_OK: u8 = 0;
/// The command ran but its result is not a success.
pub const EXIT_FAILURE: u8 = 1;
/// Bad usage or bad input (a file that cannot be read or does not validate).
pub const EXIT_USAGE: u8 = 2;

#[derive(Debug, Error)]
pub enum CliError {
    /// Input the user must fix: exit 2.
    #[error("{0}")]
    Input(String),
    /// Writing output failed (a closed pipe, a full disk): exit 1.
    #[error("cannot write output: {0}")]
    Output(#[from] std::io::Error),
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => EXIT_USAGE,
            CliError::Output(_) => EXIT_FAILURE,
        }
    }
}

/// Reads a file the user named, with an error that says which and why.
pub fn read_input(path: &std::path::Path, what: &str) -> Result<String, CliError> {
    std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("cannot read {what} {}: {e}", path.display())))
}
