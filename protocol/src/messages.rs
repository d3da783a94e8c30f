//! The messages of one tick.
//!
//! Timing (docs/events.md): at tick n the world sends each agent its observation of the state at
//! t_n; the agents answer with commands that the world applies over [t_n, t_(n+1)]. Radio
//! messages between the agents sent at tick n are delivered at tick n+1 at the earliest, so the
//! UAV's view of the UGV is always at least one tick old.

use nalgebra::Point2;
use planner_core::Pose;
use planner_core::online::{PlannerEvent, UavAction};
use serde::{Deserialize, Serialize};

/// World -> UAV: what the UAV's own sensors say at t_n. The planner's own input type, so the
/// message and what the planner sees cannot drift apart.
pub use planner_core::online::UavView as UavObservation;

/// World -> UGV: its own pose at t_n, and whether the UAV sits on it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UgvObservation {
    pub tick: u64,
    pub pose: Pose,
    pub uav_landed: bool,
}

/// UAV -> world: what to do over the next tick, and the planner's events for the log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UavCommand {
    pub tick: u64,
    pub action: UavAction,
    pub events: Vec<PlannerEvent>,
}

/// UGV -> world: one tick of differential-drive motion: rotate in place, then drive straight.
/// The world rejects what exceeds the limits (|rotate| <= turn_rate * dt, and
/// |drive| <= speed * (dt - |rotate| / turn_rate)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UgvCommand {
    pub tick: u64,
    /// rad, signed rotation applied first.
    pub rotate: f64,
    /// m, signed straight drive along the new heading (negative: reverse).
    pub drive: f64,
}

/// UAV -> UGV: the refuel site to drive to. Sequence numbers only grow; the latest wins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SiteUpdate {
    pub seq: u64,
    /// m
    pub site: Point2<f64>,
}

/// UGV -> UAV: the UGV's pose at `tick` and the latest site it has heard of.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UgvStatus {
    /// The tick whose pose this is.
    pub tick: u64,
    pub pose: Pose,
    /// m/s, signed: the speed it was commanded over the tick before this pose (0 at rest).
    pub speed: f64,
    /// Sequence number of the site it is driving to (0: none yet).
    pub site_seq: u64,
    /// m, the site it is driving to (or waiting at), if it has heard of one.
    pub goal: Option<Point2<f64>>,
}
