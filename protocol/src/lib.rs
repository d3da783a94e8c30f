//! protocol: what crosses between tether's processes, and the event-log schema.
//!
//! `messages` are the typed messages of one tick: the world's observations to each agent, the
//! agents' commands back, and the UAV <-> UGV radio traffic (refuel sites one way, status the
//! other). `events` is the JSON Lines log schema (docs/events.md). `codec` is the one module that
//! turns messages into bytes and validates what comes back (bincode 2; docs/protocol.md), `keys`
//! the one module of key expressions. With the Zenoh issue it gains the typed bus; it is the only
//! library crate that will know Zenoh.

pub mod bus;
pub mod cli;
pub mod codec;
pub mod events;
pub mod faults;
pub mod keys;
pub mod links;
pub mod messages;
pub mod shell;
pub mod wire;

pub use events::{Event, LogLine, PlanSegment, UavMode};
pub use messages::{SiteUpdate, UavCommand, UavObservation, UgvCommand, UgvObservation, UgvStatus};

/// The public mission specification world-sim gives the agents: never the hidden costs.
pub use planner_core::MissionParams as MissionSpec;

/// Exit codes every process and `tether` share.
pub mod exit {
    /// The mission completed.
    pub const OK: u8 = 0;
    /// The mission ended partial or failed.
    pub const MISSION: u8 = 1;
    /// Bad usage or input.
    pub const USAGE: u8 = 2;
    /// Infrastructure: a peer lost, Zenoh could not start.
    pub const INFRA: u8 = 3;
}

/// The build's version, stamped into logs and summaries.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
