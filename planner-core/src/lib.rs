//! planner-core: the planning half of tether, as a pure library.
//!
//! It is fed mission parameters (target positions, vehicle limits) and returns plans; it never
//! reads a clock, a file or a socket, and it never sees the hidden processing costs. Everything
//! that runs a mission (the world simulator, the agents' processes, the CLI) is built around it.
//! Budgets are counted in iterations, so the same inputs give the same plan on any machine load;
//! callers that want a wall-clock budget pass a stop callback ([`tsp::StopRule`]).
//!
//! Units: metres, seconds, fuel units, radians.

#[cfg(test)]
mod fixtures;
mod geometry;
pub mod online;
pub mod optimum;
mod params;
mod path;
mod plan;
mod planner_params;
pub mod policy;
mod rng;
mod segment;
mod take_off;
mod tick_grid;
mod ticks;
pub mod tsp;
pub mod tsplib;
mod ugv_bound;
mod ugv_time;
mod validate;

pub use geometry::{Pose, normalize_angle};
pub use params::{
    AbandonRule, CommsParams, DEFAULT_RESEND_PERIOD, MissionParams, ParamsError, UavParams,
    UgvParams,
};
pub use path::TourPath;
pub use plan::{Plan, Segment};
pub use policy::{PlannerParams, Policy};
pub use rng::SplitMix64;
pub use segment::{
    HopLimit, PlanError, SegmentOptions, plan_mission, plan_mission_budgeted, segment_from,
    segment_to, segment_tour, segment_tour_budgeted, segment_tour_limited, tsp_order,
};
pub use tick_grid::ticks_covering;
pub use ugv_time::{STEER_ON_RAD, UgvMotion, ugv_motion, ugv_time_moving, ugv_time_to_go};
pub use validate::{PlanViolation, validate_plan};

/// Re-exported so users of the crate name the same point type.
pub use nalgebra::{Point2, Vector2};
