//! Writing the event log: the JSON Lines sink lives with the world (its process writes logs
//! too); re-exported here for the CLI.

pub use world_sim::JsonlSink;
