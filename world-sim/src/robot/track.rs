//! An external UGV's odometry as it comes: at the robot's own rate, stamped with its own clock
//! (converted to mission time by the shell), in frame `map` or an odometry frame. The world asks
//! for the pose at each tick's time; the robot never has to publish on the tick.
//!
//! A tick's pose is interpolated between the samples either side of its time, or extrapolated
//! by the twist of the nearest sample within `max_age` s; with neither, there is no pose (the
//! robot is silent for that tick). Sans-IO and bounded: at most [`TRACK_SAMPLES`] are kept.

use nalgebra::{Point2, Rotation2};
use planner_core::{Pose, normalize_angle};
use std::collections::VecDeque;

/// Samples kept: 2.5 s of a 100 Hz odometry, far more than a tick's pose needs.
pub const TRACK_SAMPLES: usize = 256;

/// s: stamps closer than this are the same instant.
const SAME_S: f64 = 1e-6;

/// One odometry sample, in the scenario's axes and mission time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// s of mission time.
    pub t: f64,
    pub pose: Pose,
    /// (m/s forward, rad/s counter-clockwise), the robot's own twist.
    pub twist: (f64, f64),
}

impl Sample {
    /// The pose `dt` s later (earlier when negative) on the arc its twist drives.
    fn extrapolate(&self, dt: f64) -> Pose {
        let (v, w) = self.twist;
        let half = w * dt / 2.0;
        let chord = if half.abs() < 1e-9 {
            v * dt
        } else {
            2.0 * v * half.sin() / w
        };
        let th = self.pose.heading;
        let p = self.pose.position
            + nalgebra::Vector2::new((th + half).cos(), (th + half).sin()) * chord;
        Pose::new(p, normalize_angle(th + w * dt))
    }
}

/// The samples received, in stamp order.
#[derive(Debug, Clone, Default)]
pub struct Track {
    samples: VecDeque<Sample>,
}

impl Track {
    /// Files `s` in stamp order (a sample with the stamp of one held replaces it); the oldest
    /// goes when the track is full.
    pub fn insert(&mut self, s: Sample) {
        let at = self.samples.partition_point(|x| x.t < s.t - SAME_S);
        match self.samples.get_mut(at) {
            Some(x) if (x.t - s.t).abs() <= SAME_S => *x = s,
            _ => self.samples.insert(at, s),
        }
        if self.samples.len() > TRACK_SAMPLES {
            self.samples.pop_front();
        }
    }

    /// Forgets what no tick from `t` on needs: every sample before the last one at or before
    /// `t`.
    pub fn forget_before(&mut self, t: f64) {
        let keep = self.samples.partition_point(|x| x.t <= t + SAME_S);
        for _ in 0..keep.saturating_sub(1) {
            self.samples.pop_front();
        }
    }

    /// s: the newest stamp held.
    pub fn newest(&self) -> Option<f64> {
        self.samples.back().map(|s| s.t)
    }

    /// Whether a sample at or after `t` is in, so that the pose at `t` is not a guess ahead.
    pub fn reached(&self, t: f64) -> bool {
        self.newest().is_some_and(|n| n >= t - SAME_S)
    }

    /// m/s: the robot's own forward speed in the sample nearest `t` (0 without one).
    pub fn speed_at(&self, t: f64) -> f64 {
        self.samples
            .iter()
            .min_by(|x, y| (x.t - t).abs().total_cmp(&(y.t - t).abs()))
            .map_or(0.0, |s| s.twist.0)
    }

    /// The pose at `t`: interpolated between the samples either side (when one of them is
    /// within `max_age` s of `t`), else the nearest sample within `max_age` s extrapolated by its
    /// twist, else none.
    pub fn pose_at(&self, t: f64, max_age: f64) -> Option<Pose> {
        let i = self.samples.partition_point(|x| x.t < t - SAME_S);
        let after = self.samples.get(i);
        if let Some(a) = after
            && (a.t - t).abs() <= SAME_S
        {
            return Some(a.pose);
        }
        let before = i.checked_sub(1).and_then(|j| self.samples.get(j));
        match (before, after) {
            (Some(b), Some(a)) if (t - b.t).min(a.t - t) <= max_age => Some(interpolate(b, a, t)),
            _ => [before, after]
                .into_iter()
                .flatten()
                .filter(|s| (s.t - t).abs() <= max_age)
                .min_by(|x, y| (x.t - t).abs().total_cmp(&(y.t - t).abs()))
                .map(|s| s.extrapolate(t - s.t)),
        }
    }
}

fn interpolate(b: &Sample, a: &Sample, t: f64) -> Pose {
    let f = (t - b.t) / (a.t - b.t);
    let p = b.pose.position + (a.pose.position - b.pose.position) * f;
    let turn = normalize_angle(a.pose.heading - b.pose.heading);
    Pose::new(p, normalize_angle(b.pose.heading + turn * f))
}

/// Poses in an odometry frame (`odom`: where the robot started is its origin) put on the
/// scenario's axes: the first pose is the depot, facing the scenario's heading.
#[derive(Debug, Clone, Copy)]
pub struct OdomFrame {
    depot: Pose,
    /// The first pose in the odometry frame, once seen.
    origin: Option<Pose>,
}

impl OdomFrame {
    pub fn new(depot: Pose) -> Self {
        Self {
            depot,
            origin: None,
        }
    }

    /// `pose` (in the odometry frame) on the scenario's axes; the first one fixes the frame.
    pub fn put_on_map(&mut self, pose: Pose) -> Pose {
        let o = *self.origin.get_or_insert(pose);
        let turn = normalize_angle(self.depot.heading - o.heading);
        let rel = Rotation2::new(turn) * (pose.position - o.position);
        Pose::new(
            Point2::from(self.depot.position.coords + rel),
            normalize_angle(pose.heading + turn),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(t: f64, x: f64, v: f64) -> Sample {
        Sample {
            t,
            pose: Pose::new(Point2::new(x, 0.0), 0.0),
            twist: (v, 0.0),
        }
    }

    #[test]
    fn a_tick_between_samples_is_interpolated_and_one_past_them_extrapolated() {
        let mut tr = Track::default();
        tr.insert(s(0.02, 0.02, 1.0));
        tr.insert(s(0.04, 0.04, 1.0));
        let p = tr.pose_at(0.03, 0.1).unwrap();
        assert!((p.position.x - 0.03).abs() < 1e-12);
        assert!(!tr.reached(0.05));
        let p = tr.pose_at(0.05, 0.1).unwrap();
        assert!((p.position.x - 0.05).abs() < 1e-12, "{p:?}");
        assert_eq!(tr.pose_at(0.2, 0.1), None, "older than the max age");
    }

    #[test]
    fn out_of_order_and_repeated_samples_keep_the_track_sorted() {
        let mut tr = Track::default();
        for t in [0.3, 0.1, 0.2, 0.2] {
            tr.insert(s(t, t, 0.0));
        }
        assert_eq!(tr.samples.len(), 3);
        tr.forget_before(0.25);
        assert_eq!(tr.samples.front().unwrap().t, 0.2);
        for k in 0..(2 * TRACK_SAMPLES) {
            tr.insert(s(1.0 + k as f64, 0.0, 0.0));
        }
        assert_eq!(tr.samples.len(), TRACK_SAMPLES);
    }

    #[test]
    fn an_arc_is_extrapolated_on_the_arc() {
        let a = Sample {
            t: 0.0,
            pose: Pose::new(Point2::origin(), 0.0),
            twist: (1.0, std::f64::consts::FRAC_PI_2),
        };
        // A quarter circle of radius 2/pi in one second.
        let p = a.extrapolate(1.0);
        let r = 2.0 / std::f64::consts::PI;
        assert!((p.position - Point2::new(r, r)).norm() < 1e-12, "{p:?}");
    }

    #[test]
    fn the_odom_frame_starts_at_the_depot_facing_the_scenario() {
        let mut f = OdomFrame::new(Pose::new(Point2::new(25.0, 25.0), 0.0));
        let start = Pose::new(Point2::new(3.0, 4.0), std::f64::consts::FRAC_PI_2);
        assert!((f.put_on_map(start).position - Point2::new(25.0, 25.0)).norm() < 1e-12);
        // One metre ahead in the robot's frame is one metre along the scenario's heading.
        let p = f.put_on_map(Pose::new(
            Point2::new(3.0, 5.0),
            std::f64::consts::FRAC_PI_2,
        ));
        assert!(
            (p.position - Point2::new(26.0, 25.0)).norm() < 1e-12,
            "{p:?}"
        );
        assert!(p.heading.abs() < 1e-12);
    }
}
