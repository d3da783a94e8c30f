//! The UGV's motion controller: the rotate-then-drive motion of planner-core's time-to-go,
//! executed exactly, one tick at a time.
//!
//! Each tick applies the first `dt` seconds of that motion: rotate toward the goal's axis (at
//! most `turn_rate * dt`), and with whatever time is left, drive straight (forward or reverse).
//! So the time-to-go from the new pose is the old one minus `dt`, and the UGV arrives within
//! `ceil(time_to_go / dt)` ticks: never slower than the planner assumed.
//!
//! With a declared acceleration (`ugv.accel`) a tick's mean speed may change by at most
//! `accel * dt` ([`drive_tick_ramped`]): the UGV speeds up, cruises, and brakes on the largest
//! speed from which it still stops on the goal, so it never overshoots a site; it turns in place
//! only at rest, and steers gently on the move.

use nalgebra::Point2;
use planner_core::{Pose, STEER_ON_RAD, UgvParams, ugv_motion};

/// m: closer than this the UGV is at its goal.
pub const AT_GOAL_M: f64 = 1e-9;

/// (rotation in rad, signed drive in m) for one tick from `pose` toward `goal`, moving at
/// `speed` m/s (signed) over the last tick.
pub fn drive_tick(
    ugv: &UgvParams,
    pose: Pose,
    goal: Point2<f64>,
    dt: f64,
    speed: f64,
) -> (f64, f64) {
    if let Some(a) = ugv.accel {
        return drive_tick_ramped(ugv, a, pose, goal, dt, speed);
    }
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

/// m/s: the largest speed over the next tick from which braking at `accel` (a tick's speed
/// `accel * dt` below the last's) still stops within `distance` m. That tick drives `v dt`, the
/// braking after it `v^2 / (2 accel) - v dt / 2`: so `v dt / 2 + v^2 / (2 accel) <= distance`.
fn braking_speed(distance: f64, accel: f64, dt: f64) -> f64 {
    accel * ((dt * dt / 4.0 + 2.0 * distance / accel).sqrt() - dt / 2.0)
}

/// s: the time constant of steering on the move. Slower than a tick, so that a robot whose
/// turn lags its command (a few tenths of a second) does not oscillate about the bearing.
const STEER_S: f64 = 0.5;

/// [`drive_tick`] under an acceleration bound `accel` (m/s²): at rest it turns in place
/// (exactly, as the time-to-go counts) until it faces the goal's axis, and sets off on the tick
/// its last turn fits in; then it speeds up,
/// cruises and brakes on [`braking_speed`], steering gently; a heading error past
/// [`STEER_ON_RAD`] brakes it to turn in place again. Within twice the declared pose noise it
/// is at the goal.
fn drive_tick_ramped(
    ugv: &UgvParams,
    accel: f64,
    pose: Pose,
    goal: Point2<f64>,
    dt: f64,
    speed: f64,
) -> (f64, f64) {
    let dv = accel * dt;
    let max_turn = ugv.turn_rate * dt;
    let slowest = (speed.abs() - dv).max(0.0).copysign(speed) * dt;
    let m = ugv_motion(ugv, pose, goal);
    let dir = if m.reverse { -1.0 } else { 1.0 };
    let turn = m.rotation.clamp(-max_turn, max_turn);
    if m.distance <= AT_GOAL_M.max(2.0 * ugv.noise_m()) || speed * dir < 0.0 {
        return (0.0, slowest);
    }
    let moving = speed != 0.0;
    if m.rotation.abs() > STEER_ON_RAD || (!moving && m.rotation.abs() > max_turn) {
        return (turn, slowest);
    }
    let steer = if moving {
        (m.rotation * (dt / STEER_S).min(1.0)).clamp(-max_turn, max_turn)
    } else {
        turn
    };
    let fastest = (speed.abs() + dv)
        .min(ugv.speed)
        .min(braking_speed(m.distance, accel, dt))
        * dt;
    let drive = fastest.min(m.distance).max(slowest.abs());
    (steer, dir * drive)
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

    const UGV: UgvParams = UgvParams::instant(1.0, 0.4, 0.0);

    proptest! {
        // Never slower than the time-to-go: from any pose, to any goal, at any tick length.
        #[test]
        fn arrives_within_time_to_go(
            x in -30.0..30.0f64, y in -30.0..30.0f64, h in -4.0..4.0f64,
            gx in -30.0..30.0f64, gy in -30.0..30.0f64, dt in 0.01..0.5f64,
            speed in 0.2..3.0f64, turn in 0.05..2.0f64,
        ) {
            let ugv = UgvParams::instant(speed, turn, 0.0);
            let goal = Point2::new(gx, gy);
            let mut pose = Pose::new(Point2::new(x, y), h);
            let budget = ugv_time_to_go(&ugv, pose, goal);
            let allowed = planner_core::ticks_covering(budget, dt) as usize;
            let mut ticks = 0;
            while (pose.position - goal).norm() > 1e-6 {
                let before = ugv_time_to_go(&ugv, pose, goal);
                let (r, d) = drive_tick(&ugv, pose, goal, dt, 0.0);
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

    proptest! {
        // Under an acceleration bound, from rest: every tick's speed within accel * dt of the
        // last, no overshoot past the goal, and arrival within the ramped time-to-go plus one
        // more ramp (a tick's mean speed lags the continuous profile in the tick a turn ends
        // and the ticks a speed-up starts): the planner's bound from a report adds two more.
        #[test]
        fn ramped_arrives_within_time_to_go_and_stops_on_the_goal(
            x in -30.0..30.0f64, y in -30.0..30.0f64, h in -4.0..4.0f64,
            gx in -30.0..30.0f64, gy in -30.0..30.0f64, dt in 0.02..0.5f64,
            speed in 0.2..3.0f64, turn in 0.05..2.0f64, accel in 0.1..4.0f64,
        ) {
            let ugv = UgvParams { accel: Some(accel), ..UgvParams::instant(speed, turn, 0.0) };
            let goal = Point2::new(gx, gy);
            let mut pose = Pose::new(Point2::new(x, y), h);
            let budget = ugv_time_to_go(&ugv, pose, goal);
            let allowed = planner_core::ticks_covering(budget + ugv.ramp_s(), dt) as usize + 1;
            let (mut v, mut ticks, mut closest) = (0.0f64, 0, f64::INFINITY);
            while (pose.position - goal).norm() > 1e-6 {
                let (r, d) = drive_tick(&ugv, pose, goal, dt, v);
                let (_, _, clamped) = clamp(&ugv, r, d, dt, v);
                prop_assert!(!clamped, "tick {ticks}: ({r}, {d}) at {v} m/s");
                pose = apply(pose, r, d);
                v = d / dt;
                ticks += 1;
                let gap = (pose.position - goal).norm();
                closest = closest.min(gap);
                prop_assert!(gap <= closest + 1e-6, "moved away from the goal: {gap} > {closest}");
                prop_assert!(ticks <= allowed, "took {ticks}, allowed {allowed}");
            }
            // On the goal it comes to rest within a tick or two: it arrived braking.
            prop_assert!(v.abs() <= 2.0 * accel * dt, "{v} m/s on arrival");
        }
    }

    /// The world's clamp (world-sim's physics), restated: accel window, turn, drive.
    fn clamp(ugv: &UgvParams, r: f64, d: f64, dt: f64, v: f64) -> ((), (), bool) {
        let a = ugv.accel.unwrap();
        let tol = 1e-9 * ugv.speed * dt;
        let in_window = (d / dt - v).abs() <= a * dt + tol / dt;
        let in_turn = r.abs() <= ugv.turn_rate * dt * (1.0 + 1e-12);
        let in_drive = d.abs() <= ugv.speed * dt + tol;
        ((), (), !(in_window && in_turn && in_drive))
    }

    #[test]
    fn holds_at_the_goal() {
        let p = Pose::new(Point2::new(1.0, 1.0), 0.5);
        assert_eq!(
            drive_tick(&UGV, p, Point2::new(1.0, 1.0), 0.05, 0.0),
            (0.0, 0.0)
        );
    }
}
