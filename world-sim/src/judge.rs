//! Judging a mission: when it is over, and with what status and reason. Pure functions of the
//! world's state, so the rules are in one place and testable on their own.

use crate::targets::{TargetBook, TargetState};
use nalgebra::Point2;
use planner_core::MissionParams;
use protocol::MissionStatus;

/// How a mission ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub status: MissionStatus,
    pub reason: String,
}

/// A landing ends the mission when both vehicles are home and every target is processed or
/// given up: completed, or partial when some were given up.
pub fn on_landing(
    params: &MissionParams,
    uav: Point2<f64>,
    ugv: Point2<f64>,
    targets: &TargetBook,
) -> Option<Verdict> {
    let near = |p: Point2<f64>| (p - params.depot).norm() <= params.rendezvous_radius;
    if !(near(uav) && near(ugv) && targets.all_accounted()) {
        return None;
    }
    let given_up = targets.count(TargetState::Unserviceable);
    Some(if given_up == 0 {
        Verdict {
            status: MissionStatus::Completed,
            reason: "every target processed; both vehicles at the depot".into(),
        }
    } else {
        Verdict {
            status: MissionStatus::Partial,
            reason: format!(
                "{given_up} target(s) declared unserviceable; both vehicles at the depot"
            ),
        }
    })
}

/// The UAV ran dry in the air: a crash.
pub fn depletion(at: Point2<f64>) -> Verdict {
    Verdict {
        status: MissionStatus::Failed,
        reason: format!(
            "fuel depletion: the UAV ran dry in the air at ({:.2}, {:.2})",
            at.x, at.y
        ),
    }
}

/// Past the scenario's time limit (s).
pub fn timeout(now: f64, max_time: f64) -> Option<Verdict> {
    (now > max_time + 1e-9).then(|| Verdict {
        status: MissionStatus::Failed,
        reason: format!("time limit: still running at sim.max_time = {max_time} s"),
    })
}

/// A process the mission needs is gone (its shell saw it die).
pub fn lost(what: &str) -> Verdict {
    Verdict {
        status: MissionStatus::Failed,
        reason: what.to_string(),
    }
}

/// The UAV's planner found no safe way on.
pub fn abort(reason: &str) -> Verdict {
    Verdict {
        status: MissionStatus::Failed,
        reason: format!("the UAV aborted: {reason}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner_core::{AbandonRule, UavParams, UgvParams};

    fn params() -> MissionParams {
        MissionParams {
            depot: Point2::new(0.0, 0.0),
            targets: vec![Point2::new(1.0, 0.0)],
            uav: UavParams {
                speed: 1.0,
                fuel_capacity: 10.0,
                fuel_per_metre: 1.0,
                refuel_time: 1.0,
                reserve: 0.0,
            },
            ugv: UgvParams::instant(1.0, 1.0, 0.0),
            rendezvous_radius: 0.5,
            on_abandon: AbandonRule::Restart,
            comms: Default::default(),
            planner: Default::default(),
        }
    }

    #[test]
    fn home_needs_both_vehicles_and_every_target() {
        let p = params();
        let mut book = TargetBook::new(vec![1.0], AbandonRule::Restart);
        let home = Point2::new(0.1, 0.0);
        assert!(
            on_landing(&p, home, home, &book).is_none(),
            "a target is left"
        );
        book.begin(0);
        book.work(0, 2.0);
        assert!(
            on_landing(&p, home, Point2::new(0.7, 0.0), &book).is_none(),
            "the UGV is away"
        );
        assert_eq!(
            on_landing(&p, home, home, &book).unwrap().status,
            MissionStatus::Completed
        );
        let mut given_up = TargetBook::new(vec![1.0], AbandonRule::Restart);
        given_up.declare_unserviceable(0);
        assert_eq!(
            on_landing(&p, home, home, &given_up).unwrap().status,
            MissionStatus::Partial
        );
    }

    #[test]
    fn time_limit() {
        assert!(timeout(10.0, 10.0).is_none());
        assert!(timeout(10.05, 10.0).is_some());
    }
}
