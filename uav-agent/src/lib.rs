//! uav-agent: the UAV's decision-making as a sans-IO state machine (`UavAgent`, arriving with
//! the Phase 2 issue) and its thin process shell (with the Zenoh issue). It runs Phase 1 at
//! start through planner-core; this crate adds no planning of its own.

pub use planner_core::{Plan, SegmentOptions, plan_mission};
