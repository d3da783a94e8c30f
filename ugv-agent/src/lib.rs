//! ugv-agent: the UGV's controller as a sans-IO state machine (`UgvAgent`, arriving with the
//! Phase 2 issue) and its thin process shell (with the Zenoh issue). Its motion model is the one
//! planner-core's time-to-go owns, so it can never be slower than the planner assumed.

pub use planner_core::{UgvMotion, ugv_motion, ugv_time_to_go};
