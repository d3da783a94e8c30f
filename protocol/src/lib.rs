//! protocol: what crosses between tether's processes, and the event-log schema.
//!
//! `messages` are the typed messages of one tick: the world's observations to each agent, the
//! agents' commands back, and the UAV <-> UGV radio traffic (refuel sites one way, status the
//! other). `events` is the JSON Lines log schema (docs/events.md). With the Zenoh issue this
//! crate gains the codec, the key expressions and the typed bus; it is the only library crate
//! that will know Zenoh.

pub mod events;
pub mod messages;

pub use events::{Event, LogLine, PlanSegment, UavMode};
pub use messages::{SiteUpdate, UavCommand, UavObservation, UgvCommand, UgvObservation, UgvStatus};

/// The public mission specification world-sim gives the agents: never the hidden costs.
pub use planner_core::MissionParams as MissionSpec;

/// The build's version, stamped into logs and summaries.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
