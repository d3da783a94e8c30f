//! Vehicle kinematics and fuel: the limits of the scenario, enforced.
//!
//! The UAV moves at most `speed * dt` per tick and snaps onto its waypoint when it is that close
//! (within `planner_core::online::SNAP_M`), which is what the planner's tick counting assumes.
//! The UGV's command is one tick of rotate-then-drive; anything beyond the limits is clamped and
//! counted as a rejected command. With a declared acceleration (`ugv.accel`) a tick's mean speed
//! (drive / dt) differs from the last tick's by at most `accel * dt` (the robot brakes and speeds
//! up over ticks), and it may turn while it drives.

use nalgebra::Point2;
use planner_core::online::SNAP_M;
use planner_core::{Pose, UavParams, UgvParams, normalize_angle};

/// Relative slack on the limits that absorbs float rounding in the agents' arithmetic.
const LIMIT_TOL: f64 = 1e-9;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavBody {
    pub position: Point2<f64>,
    /// fuel units
    pub fuel: f64,
    pub landed: bool,
}

impl UavBody {
    /// Moves toward `to` by at most one tick of flight. Returns the distance flown (m).
    pub fn fly_toward(&mut self, uav: &UavParams, to: Point2<f64>, dt: f64) -> f64 {
        let step = uav.speed * dt;
        let delta = to - self.position;
        let dist = delta.norm();
        if dist <= step + SNAP_M {
            self.position = to;
            dist
        } else {
            self.position += delta * (step / dist);
            step
        }
    }

    /// Burns one airborne tick. Returns false when the tank is empty: a crash.
    pub fn burn(&mut self, uav: &UavParams, dt: f64) -> bool {
        self.fuel -= uav.burn_rate() * dt;
        self.fuel > 0.0
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UgvBody {
    pub pose: Pose,
    /// m/s, signed (negative in reverse): the last tick's mean speed, drive / dt.
    pub speed: f64,
}

impl UgvBody {
    /// Applies one tick of (rotation, drive), clamped to the limits. Returns the distance driven
    /// (m) and whether the command had to be clamped.
    pub fn apply(&mut self, ugv: &UgvParams, rotate: f64, drive: f64, dt: f64) -> (f64, bool) {
        let (r, d, clamped) = clamp_ugv(ugv, rotate, drive, dt, Some(self.speed));
        let heading = normalize_angle(self.pose.heading + r);
        let p = Pose::new(self.pose.position, heading);
        self.pose = Pose::new(p.position + p.forward() * d, heading);
        self.speed = d / dt;
        (d.abs(), clamped)
    }
}

/// One tick's (rotation rad, drive m) within the UGV's limits (|rotate| <= turn_rate * dt, then
/// |drive| <= speed * (dt - |rotate| / turn_rate)), and whether it had to be clamped (a
/// non-finite value counts as zero, clamped). A UGV with a declared acceleration turns while it
/// drives, as a differential drive on the move does (|rotate| <= turn_rate * dt and
/// |drive| <= speed * dt, each), and with `speed_before` (m/s, the last tick's) its drive is
/// held within `accel * dt * dt` of `speed_before * dt`.
pub fn clamp_ugv(
    ugv: &UgvParams,
    rotate: f64,
    drive: f64,
    dt: f64,
    speed_before: Option<f64>,
) -> (f64, f64, bool) {
    let max_turn = ugv.turn_rate * dt;
    let mut clamped = !(rotate.is_finite() && drive.is_finite());
    let rotate = if rotate.is_finite() { rotate } else { 0.0 };
    let drive = if drive.is_finite() { drive } else { 0.0 };
    let r = rotate.clamp(-max_turn, max_turn);
    clamped |= (rotate - r).abs() > max_turn * LIMIT_TOL;
    let max_drive = match ugv.accel {
        Some(_) => ugv.speed * dt,
        None => (ugv.speed * (dt - r.abs() / ugv.turn_rate)).max(0.0),
    };
    let mut d = drive.clamp(-max_drive, max_drive);
    if let (Some(a), Some(v)) = (ugv.accel, speed_before) {
        let (lo, hi) = ((v - a * dt) * dt, (v + a * dt) * dt);
        d = d.clamp(lo.max(-max_drive), hi.min(max_drive));
    }
    clamped |= (drive - d).abs() > ugv.speed * dt * LIMIT_TOL;
    (r, d, clamped)
}
