//! ugv-agent: the UGV's side of a mission as a sans-IO state machine.
//!
//! [`UgvAgent`] hears refuel sites from the UAV (latest sequence number wins), drives to the
//! latest one with [`controller::drive_tick`], holds still while the UAV sits on it, and reports
//! its pose every tick. It never reads a clock or a socket; the agent driver feeds it, in the process
//! shell and in the in-process engine alike.

mod agent;
mod as_agent;
pub mod controller;
#[cfg(feature = "net")]
pub mod shell;
pub use agent::UgvAgent;
pub use as_agent::UgvCore;
