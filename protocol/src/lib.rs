//! protocol: the messages that cross between tether's processes, their codec and (with the
//! Zenoh issue) the typed bus and key expressions. It is the only library crate that will know
//! Zenoh.
//!
//! Today it carries the one message every process agrees on from the start: the public mission
//! specification world-sim will publish to the agents (targets and vehicle limits, never the
//! hidden processing costs).

pub use planner_core::MissionParams as MissionSpec;
