//! uav-agent: the UAV's side of a mission as a sans-IO state machine.
//!
//! [`UavAgent`] runs Phase 1 once at start, then the online planner (planner-core) every tick:
//! fed its own observation and the UGV's status messages, it returns the command for the world
//! (with the planner's events for the log) and, when the refuel site moves, the site update for
//! the UGV. It adds no planning of its own. It re-sends the current site every
//! `comms.resend_period` until the UGV's status acknowledges it, since a radio may lose it.

mod agent;
mod as_agent;
#[cfg(feature = "net")]
pub mod shell;
pub use agent::UavAgent;
pub use as_agent::UavCore;
