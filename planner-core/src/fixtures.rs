//! Test fixtures shared by the unit tests: the paper's vehicles (Scout 2.0 UGV, 2 m/s UAV with
//! 50 fuel units at 1 unit/m) around a depot at (25, 25).

use crate::params::{AbandonRule, MissionParams, UavParams, UgvParams};
use nalgebra::Point2;

/// The paper's UGV: 1 m/s, 0.4 rad/s, heading 0.
pub const PAPER_UGV: UgvParams = UgvParams::instant(1.0, 0.4, 0.0);

/// The paper's mission parameters with the given targets.
pub fn paper_like(targets: Vec<Point2<f64>>) -> MissionParams {
    MissionParams {
        depot: Point2::new(25.0, 25.0),
        targets,
        uav: UavParams {
            speed: 2.0,
            fuel_capacity: 50.0,
            fuel_per_metre: 1.0,
            refuel_time: 10.0,
            reserve: 0.0,
        },
        ugv: PAPER_UGV,
        rendezvous_radius: 0.5,
        on_abandon: AbandonRule::Restart,
        comms: Default::default(),
        planner: Default::default(),
    }
}
