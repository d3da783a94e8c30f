//! The UAV's process: [`UavCore`] behind the shared agent loop of `protocol::shell`.

use crate::as_agent::UavCore;

/// Runs the UAV process; returns the exit code.
pub async fn run_role(args: protocol::cli::AgentArgs) -> u8 {
    protocol::shell::run_agent::<UavCore>(args).await
}
