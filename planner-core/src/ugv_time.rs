//! The UGV's time-to-go: the one place that says how long the ground robot needs to reach a
//! point. The planner's reachability checks, the segmentation and (later) the UGV's controller
//! all use it, and the controller must never be slower than this says.
//!
//! Model: differential drive, rotate in place at `turn_rate` until the body axis points at the
//! goal (either end may lead: forward or reverse, whichever needs the smaller rotation), then
//! drive straight at `speed`. Rotation and driving are not overlapped, so the figure is an upper
//! bound on what a controller that does overlap them would need. With a declared acceleration
//! (`ugv.accel`) the drive starts and ends at rest, speeding up and braking at that rate: a
//! drive of `d` metres then takes at most `d / speed + speed / accel` ([`UgvParams::ramp_s`]).

use crate::geometry::{Pose, normalize_angle};
use crate::params::UgvParams;
use nalgebra::Point2;
use std::f64::consts::PI;

/// How the UGV will get to a point: rotate, then drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UgvMotion {
    /// rad, signed rotation to apply before driving (within [-pi/2, pi/2]).
    pub rotation: f64,
    /// true when the robot drives backwards to the goal.
    pub reverse: bool,
    /// m, straight-line distance to drive.
    pub distance: f64,
    /// s, rotation time plus driving time.
    pub time: f64,
    /// rad, the heading on arrival.
    pub final_heading: f64,
}

/// Distances below this (m) need no rotation: the goal is where the robot stands.
const AT_GOAL_M: f64 = 1e-9;

/// The rotate-then-drive motion from `pose` to `goal`.
pub fn ugv_motion(ugv: &UgvParams, pose: Pose, goal: Point2<f64>) -> UgvMotion {
    let delta = goal - pose.position;
    let distance = delta.norm();
    if distance <= AT_GOAL_M {
        return UgvMotion {
            rotation: 0.0,
            reverse: false,
            distance,
            time: distance / ugv.speed,
            final_heading: pose.heading,
        };
    }
    let bearing = delta.y.atan2(delta.x);
    let forward = normalize_angle(bearing - pose.heading);
    let (rotation, reverse) = if forward.abs() <= PI / 2.0 {
        (forward, false)
    } else {
        (normalize_angle(forward - PI), true)
    };
    let final_heading = normalize_angle(pose.heading + rotation);
    UgvMotion {
        rotation,
        reverse,
        distance,
        time: rotation.abs() / ugv.turn_rate + distance / ugv.speed + ugv.ramp_s(),
        final_heading,
    }
}

/// s the UGV needs from `pose` to `goal` (see the module doc for the model).
pub fn ugv_time_to_go(ugv: &UgvParams, pose: Pose, goal: Point2<f64>) -> f64 {
    ugv_motion(ugv, pose, goal).time
}

/// rad: a heading error under which a moving UGV steers on toward its goal rather than braking
/// to turn in place (the controller's rule, and what [`ugv_time_moving`] credits).
pub const STEER_ON_RAD: f64 = 0.15;

/// s the UGV needs from `pose` to `goal` while it moves at `speed` m/s (signed: negative in
/// reverse), under a declared acceleration `a`: the fastest motion to the goal from that state,
/// which falls by a second a second along it. Moving the way it will drive, within
/// [`STEER_ON_RAD`], it speeds up from `u` to a peak `w = sqrt(a d + u^2 / 2)` (at most the
/// speed limit `v`, cruising there) and brakes onto the goal: `(2 w - u) / a`, or
/// `d / v + ((v - u)^2 + v^2) / (2 a v)` at the limit (at rest and far, the ramped
/// time-to-go); if it cannot stop in time, it brakes (`u / a` s) past the goal by `o` and comes
/// back from rest (`2 sqrt(o / a)` at most). Otherwise it brakes first, `|u| / a` s over
/// `u^2 / (2 a)` m, and drives from rest. `speed` is the mean over the last tick of `dt` s, as
/// the world's physics moves a ramped UGV: braking from it tick by tick takes `u dt / 2` m less
/// than `u^2 / (2 a)`, so the distance counts that much more. Without an acceleration it is
/// [`ugv_time_to_go`]: speed changes at once.
pub fn ugv_time_moving(
    ugv: &UgvParams,
    pose: Pose,
    (speed, dt): (f64, f64),
    goal: Point2<f64>,
) -> f64 {
    let Some(a) = ugv.accel else {
        return ugv_time_to_go(ugv, pose, goal);
    };
    let m = ugv_motion(ugv, pose, goal);
    let u = if m.reverse { -speed } else { speed };
    let v = ugv.speed;
    if m.distance > AT_GOAL_M && u >= 0.0 && m.rotation.abs() <= STEER_ON_RAD {
        let u = u.min(v);
        let turn = m.rotation.abs() / ugv.turn_rate;
        let d = m.distance + u * dt / 2.0;
        let over = u * u / (2.0 * a) - d;
        // A robot with a response lag brakes that much late, whatever it does.
        let turn = turn + ugv.lag_s();
        if over >= 0.0 {
            let back = (over / v + v / a).min(2.0 * (over / a).sqrt());
            return turn + u / a + back;
        }
        let peak = (a * d + u * u / 2.0).sqrt();
        if peak <= v {
            return turn + (2.0 * peak - u) / a;
        }
        return turn + d / v + ((v - u).powi(2) + v * v) / (2.0 * a * v);
    }
    let stopped = Pose::new(
        pose.position + pose.forward() * (speed * speed.abs() / (2.0 * a)),
        pose.heading,
    );
    ugv.lag_s() + speed.abs() / a + ugv_time_to_go(ugv, stopped, goal)
}

#[cfg(test)]
mod tests {
    use super::*;

    const UGV: UgvParams = crate::fixtures::PAPER_UGV;

    #[test]
    fn straight_ahead_needs_no_turn() {
        let m = ugv_motion(
            &UGV,
            Pose::new(Point2::origin(), 0.0),
            Point2::new(10.0, 0.0),
        );
        assert_eq!(m.rotation, 0.0);
        assert!(!m.reverse);
        assert!((m.time - 10.0).abs() < 1e-12);
    }

    #[test]
    fn goal_behind_is_reached_in_reverse_without_turning() {
        let m = ugv_motion(
            &UGV,
            Pose::new(Point2::origin(), 0.0),
            Point2::new(-4.0, 0.0),
        );
        assert!(m.reverse);
        assert!(m.rotation.abs() < 1e-12);
        assert!((m.time - 4.0).abs() < 1e-12);
        assert!(m.final_heading.abs() < 1e-12);
    }

    #[test]
    fn sideways_goal_costs_a_quarter_turn() {
        let m = ugv_motion(
            &UGV,
            Pose::new(Point2::origin(), 0.0),
            Point2::new(0.0, 3.0),
        );
        assert!((m.rotation.abs() - PI / 2.0).abs() < 1e-12);
        assert!((m.time - (PI / 2.0 / 0.4 + 3.0)).abs() < 1e-9);
    }

    #[test]
    fn a_declared_acceleration_costs_speed_over_accel_per_drive() {
        let ugv = UgvParams {
            accel: Some(0.5),
            ..UGV
        };
        let from = Pose::new(Point2::origin(), 0.0);
        let m = ugv_motion(&ugv, from, Point2::new(10.0, 0.0));
        assert!((m.time - (10.0 + 2.0)).abs() < 1e-12);
        // Standing on the goal needs no drive, hence no ramp.
        assert_eq!(ugv_motion(&ugv, from, Point2::origin()).time, 0.0);
    }

    #[test]
    fn a_moving_ugv_is_credited_its_speed_toward_the_goal() {
        let ugv = UgvParams {
            accel: Some(0.5),
            ..UGV
        };
        let from = Pose::new(Point2::origin(), 0.0);
        let goal = Point2::new(10.0, 0.0);
        // At rest: the ramped time-to-go; at full speed toward it: only the braking half.
        let rest = ugv_time_to_go(&ugv, from, goal);
        assert_eq!(ugv_time_moving(&ugv, from, (0.0, 0.1), goal), rest);
        assert!((ugv_time_moving(&ugv, from, (1.0, 0.0), goal) - (10.0 + 1.0)).abs() < 1e-12);
        // On its braking curve it only brakes: 1 m/s stops in 1 m at 0.5 m/s².
        let on_curve = ugv_time_moving(&ugv, from, (1.0, 0.0), Point2::new(1.0, 0.0));
        assert!((on_curve - 2.0).abs() < 1e-12, "{on_curve}");
        // Never more than from rest, for a short hop either (a triangle, not a trapezoid).
        let hop = Point2::new(0.2, 0.0);
        assert!(ugv_time_moving(&ugv, from, (0.0, 0.1), hop) <= ugv_time_to_go(&ugv, from, hop));
        // Driving away at full speed: brake (2 s, 1 m on), then 11 m from rest.
        let away = ugv_time_moving(&ugv, from, (-1.0, 0.1), goal);
        assert!(away > rest, "{away}");
        // Too fast to stop on it: past it and back, never less than the braking.
        let near = Point2::new(0.5, 0.0);
        let t = ugv_time_moving(&ugv, from, (1.0, 0.1), near);
        assert!(
            t >= 2.0 && t < 2.0 + 2.0 * (0.5f64 / 0.5).sqrt() + 1e-12,
            "{t}"
        );
        // Without an acceleration the speed does not matter.
        let instant = ugv_time_moving(&UGV, from, (1.0, 0.1), goal);
        assert_eq!(instant, ugv_time_to_go(&UGV, from, goal));
    }

    #[test]
    fn rotation_never_exceeds_a_quarter_turn() {
        for k in 0..64 {
            let h = k as f64 * 0.1;
            for j in 0..64 {
                let a = j as f64 * 0.1;
                let goal = Point2::new(a.cos(), a.sin());
                let m = ugv_motion(&UGV, Pose::new(Point2::origin(), h), goal);
                assert!(m.rotation.abs() <= PI / 2.0 + 1e-12);
            }
        }
    }
}
