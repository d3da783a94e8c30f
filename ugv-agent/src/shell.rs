//! The UGV's process: [`UgvCore`] behind the shared agent loop of `protocol::shell`.

use crate::as_agent::UgvCore;

/// Runs the UGV process; returns the exit code.
pub async fn run_role(args: protocol::cli::AgentArgs) -> u8 {
    protocol::shell::run_agent::<UgvCore>(args).await
}
