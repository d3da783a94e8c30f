//! The UGV's motion controller: the rotate-then-drive motion of planner-core's time-to-go,
//! executed exactly, one tick at a time.
//!
//! Each tick applies the first `dt` seconds of that motion: rotate toward the goal's axis (at
//! most `turn_rate * dt`), and with whatever time is left, drive straight (forward or reverse).
//! So the time-to-go from the new pose is the old one minus `dt`, and the UGV arrives within
//! `ceil(time_to_go / dt)` ticks: never slower than the planner assumed.

use nalgebra::Point2;
use planner_core::{Pose, UgvParams, ugv_motion};

/// m: closer than this the UGV is at its goal.
pub const AT_GOAL_M: f64 = 1e-9;

/// (rotation in rad, signed drive in m) for one tick from `pose` toward `goal`.
pub fn drive_tick(ugv: &UgvParams, pose: Pose, goal: Point2<f64>, dt: f64) -> (f64, f64) {
    let m = ugv_motion(ugv, pose, goal);
    if m.distance <= AT_GOAL_M {
        return (0.0, 0.0);
    }
    let turn_time = m.rotation.abs() / ugv.turn_rate;
    if turn_time >= dt {
        return (m.rotation.signum() * ugv.turn_rate * dt, 0.0);
    }
    let drive = m.distance.min(ugv.speed * (dt - turn_time));
    (m.rotation, if m.reverse { -drive } else { drive })
}

/// The pose after applying one tick's (rotation, drive): the world's kinematics, shared so the
/// tests below check the controller against the same integration the world uses.
pub fn apply(pose: Pose, rotate: f64, drive: f64) -> Pose {
    let heading = planner_core::normalize_angle(pose.heading + rotate);
    let p = Pose::new(pose.position, heading);
    Pose::new(p.position + p.forward() * drive, heading)
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner_core::ugv_time_to_go;
    use proptest::prelude::*;

    const UGV: UgvParams = UgvParams {
        speed: 1.0,
        turn_rate: 0.4,
        heading: 0.0,
    };

    proptest! {
        // Never slower than the time-to-go: from any pose, to any goal, at any tick length.
        #[test]
        fn arrives_within_time_to_go(
            x in -30.0..30.0f64, y in -30.0..30.0f64, h in -4.0..4.0f64,
            gx in -30.0..30.0f64, gy in -30.0..30.0f64, dt in 0.01..0.5f64,
            speed in 0.2..3.0f64, turn in 0.05..2.0f64,
        ) {
            let ugv = UgvParams { speed, turn_rate: turn, heading: 0.0 };
            let goal = Point2::new(gx, gy);
            let mut pose = Pose::new(Point2::new(x, y), h);
            let budget = ugv_time_to_go(&ugv, pose, goal);
            let allowed = planner_core::ticks_covering(budget, dt) as usize;
            let mut ticks = 0;
            while (pose.position - goal).norm() > 1e-6 {
                let before = ugv_time_to_go(&ugv, pose, goal);
                let (r, d) = drive_tick(&ugv, pose, goal, dt);
                prop_assert!(r.abs() <= ugv.turn_rate * dt * (1.0 + 1e-12));
                prop_assert!(d.abs() <= ugv.speed * (dt - r.abs() / ugv.turn_rate) + 1e-12);
                pose = apply(pose, r, d);
                ticks += 1;
                // Each tick takes exactly one tick off the time-to-go (or arrives).
                let after = ugv_time_to_go(&ugv, pose, goal);
                prop_assert!(after <= (before - dt).max(0.0) + 1e-6, "{before} -> {after}");
                prop_assert!(ticks <= allowed + 1, "took {ticks}, allowed {allowed}");
            }
            prop_assert!(ticks <= allowed.max(1), "took {ticks}, allowed {allowed}");
        }
    }

    #[test]
    fn holds_at_the_goal() {
        let p = Pose::new(Point2::new(1.0, 1.0), 0.5);
        assert_eq!(drive_tick(&UGV, p, Point2::new(1.0, 1.0), 0.05), (0.0, 0.0));
    }
}
