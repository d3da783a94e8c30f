//! The Phase 1 output: the UAV's tour cut into segments between refuel sites.

use nalgebra::Point2;
use serde::Serialize;

/// One segment P_k = [d_(k-1), targets..., d_k]: flown on one tank, while the UGV drives the
/// hop d_(k-1) -> d_k.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Segment {
    /// m, d_(k-1): where the UAV takes off (the depot for the first segment).
    pub start: Point2<f64>,
    /// m, d_k: where it lands on the UGV (the depot for the last segment).
    pub end: Point2<f64>,
    /// Indices into the scenario's target list, in visiting order.
    pub targets: Vec<usize>,
    /// m, U_k: flight length start -> targets -> end.
    pub length: f64,
    /// m, z_k = U - U_k: flight range left over for processing.
    pub slack: f64,
    /// m, straight-line UGV drive start -> end.
    pub ugv_hop: f64,
    /// s, the UGV's time-to-go for the hop (rotation included).
    pub ugv_time: f64,
    /// m, arc length along the whole tour where the segment starts.
    pub start_arc: f64,
    /// m, arc length along the whole tour where the segment ends.
    pub end_arc: f64,
}

/// A complete offline plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    /// m, the closed UAV tour.
    pub tour_length: f64,
    /// m, sum of the UGV hops.
    pub ugv_length: f64,
    /// Target indices in visiting order (the segments' targets, concatenated).
    pub order: Vec<usize>,
    pub segments: Vec<Segment>,
    /// m, U: the UAV's range on a full tank (reserve excluded) the plan was cut for.
    pub uav_range: f64,
    /// s, the UAV's endurance on a full tank (reserve excluded): the UGV's limit per hop.
    pub uav_endurance: f64,
}

impl Plan {
    /// Refuel stops between depot departure and return (segments minus one).
    pub fn refuel_stops(&self) -> usize {
        self.segments.len().saturating_sub(1)
    }
}
