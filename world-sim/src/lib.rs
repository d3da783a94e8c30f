//! world-sim: the authoritative world of a tether mission.
//!
//! It owns what only the world may know: the scenario as written (including the hidden
//! processing-cost model and the costs drawn from it), and, with the Phase 2 issue, the clock,
//! the vehicles' physics, fuel, and the judging of a mission. Like planner-core it is sans-IO:
//! the scenario is parsed from text the caller read, never from a path.

mod rng;
mod scenario;

pub use rng::{Stream, stream_rng, unit_f64};
pub use scenario::{Area, OnAbandon, ProcessingModel, Scenario, ScenarioError, SimParams};
