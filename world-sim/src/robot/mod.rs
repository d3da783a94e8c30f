//! An external UGV (`--ugv external`): a robot outside tether whose odometry is the UGV's pose.
//! The world still owns fuel, targets and judging, so it holds the robot to what the planner's
//! bounds assume (docs/ros2.md): a pose at every tick's time (from samples at the robot's own
//! rate, [`track`]), within the declared speed and turn rate plus the declared pose noise (still
//! while the UAV sits on it, but for braking). Sans-IO: the world shell feeds it decoded
//! samples with their stamps in mission time and asks it for each tick's pose.

pub mod track;

use planner_core::{MissionParams, Pose, UgvParams, normalize_angle};
use protocol::events::UgvFaultKind;
use track::{OdomFrame, Sample, Track};

/// Slack on the limits (m, rad) for a robot's float arithmetic: `tether check`'s tolerance.
const LIMIT_TOL: f64 = 1e-6;

/// s: a stamp this much farther from the tick awaited than the wait itself is on another clock.
const OFFSET_S: f64 = 10.0;

/// The odometry samples an external UGV sent, by fate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OdometryCounts {
    /// Decoded and filed in the track.
    pub received: u64,
    /// Stamped before the last tick judged (no tick needs them).
    pub stale: u64,
    /// Stamped more than a tick ahead of the tick awaited (filed all the same).
    pub future: u64,
    /// Not odometry in frame `map` or the odometry frame (undecodable, or another frame).
    pub rejected: u64,
    /// Stamped so far from the mission clock that they cannot be on it (dropped).
    #[serde(default)]
    pub offset: u64,
}

/// Where a sample's pose is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// The scenario's axes.
    Map,
    /// The robot's odometry frame: its first pose is the depot, facing the scenario's heading.
    Odom,
}

/// A breach of the contract: what kind, and what was seen.
#[derive(Debug, Clone, PartialEq)]
pub struct UgvFault {
    pub kind: UgvFaultKind,
    pub detail: String,
}

/// The robot's pose for a tick, as judged.
#[derive(Debug, Clone, PartialEq)]
pub enum Judged {
    /// Within the contract.
    Pose(Pose),
    /// Taken, but reported (`too_fast`, the first tick of an episode).
    Reported(Pose, UgvFault),
    /// Taken, not reported again (the same episode goes on).
    Repeated(Pose),
    /// The mission can no longer be judged safe.
    Fatal(UgvFault),
}

/// The world's view of an external UGV.
#[derive(Debug, Clone)]
pub struct ExternalUgv {
    limits: UgvParams,
    /// s
    dt: f64,
    /// m
    radius: f64,
    /// s: how long a tick's odometry may be awaited (the radio's bound, at least a tick).
    bound: f64,
    /// s: the oldest sample a tick's pose is extrapolated from.
    max_age: f64,
    track: Track,
    odom: OdomFrame,
    /// The last tick judged, the pose taken for it, and how far it moved and turned in that
    /// tick (m, rad).
    last: (u64, Pose, (f64, f64)),
    /// Whether the last tick judged was reported as too fast (one report per episode).
    in_episode: bool,
    judged_any: bool,
    counts: OdometryCounts,
    /// s: the stamp offset from the tick awaited of the last sample dropped as offset.
    offset_s: Option<f64>,
    /// m: what the UGV agent's commands asked it to drive, and how far it drove along the
    /// axis of each command (noise cancels out of that sum: it telescopes).
    promised_m: f64,
    driven_m: f64,
    /// m, signed: the drive asked for the tick being judged.
    asked_m: f64,
    /// rad: likewise, what the commands asked it to turn and how far it turned their way.
    promised_rad: f64,
    turned_rad: f64,
    asked_rad: f64,
}

impl ExternalUgv {
    /// The robot of a mission whose UGV starts at the scenario's depot and heading. A tick's
    /// odometry is awaited for the radio's bound (`comms.max_delay`, at least a tick) or
    /// `floor` s of mission time (the world's wall-clock floor at its real-time factor),
    /// whichever is longer; a tick's pose is extrapolated from samples at most `max_age` s old.
    pub fn new(params: &MissionParams, dt: f64, floor: f64, max_age: f64) -> Self {
        let start = Pose::new(params.depot, params.ugv.heading);
        Self {
            limits: params.ugv,
            dt,
            radius: params.rendezvous_radius,
            bound: params.comms.max_delay.max(dt).max(floor),
            max_age,
            track: Track::default(),
            odom: OdomFrame::new(start),
            last: (0, start, (0.0, 0.0)),
            in_episode: false,
            judged_any: false,
            counts: OdometryCounts::default(),
            offset_s: None,
            promised_m: 0.0,
            driven_m: 0.0,
            asked_m: 0.0,
            promised_rad: 0.0,
            turned_rad: 0.0,
            asked_rad: 0.0,
        }
    }

    /// s of mission time the world waits for a tick's odometry before the robot is silent.
    pub fn bound(&self) -> f64 {
        self.bound
    }

    /// s: how old a sample may be to extrapolate a tick's pose from.
    pub fn max_age(&self) -> f64 {
        self.max_age
    }

    pub fn counts(&self) -> OdometryCounts {
        self.counts
    }

    /// The tick whose odometry the world awaits: 0 before the first, then the one after the
    /// last judged.
    pub fn awaiting(&self) -> u64 {
        if self.judged_any { self.last.0 + 1 } else { 0 }
    }

    fn at(&self, tick: u64) -> f64 {
        tick as f64 * self.dt
    }

    /// A decoded sample stamped `stamp` (s of mission time) with the robot's `pose` in `frame`
    /// and its twist (m/s, rad/s).
    pub fn odometry(&mut self, stamp: f64, frame: Frame, pose: Pose, twist: (f64, f64)) {
        let awaited = self.at(self.awaiting());
        let off = stamp - awaited;
        if !off.is_finite() || off.abs() > OFFSET_S + self.bound {
            self.counts.offset += 1;
            self.offset_s = Some(off);
            return;
        }
        if self.judged_any && stamp < self.at(self.last.0) - LIMIT_TOL {
            self.counts.stale += 1;
            return;
        }
        self.counts.future += u64::from(off > self.dt + LIMIT_TOL);
        self.counts.received += 1;
        let pose = match frame {
            Frame::Map => pose,
            Frame::Odom => self.odom.put_on_map(pose),
        };
        self.track.insert(Sample {
            t: stamp,
            pose,
            twist,
        });
    }

    /// A sample that was not odometry in a frame tether reads.
    pub fn rejected(&mut self) {
        self.counts.rejected += 1;
    }

    /// Whether tick `tick`'s pose is in: a sample at or after its time, and a pose for it.
    pub fn has(&self, tick: u64) -> bool {
        let t = self.at(tick);
        self.track.reached(t) && self.track.pose_at(t, self.max_age).is_some()
    }

    /// Whether tick `tick`'s pose can be had now, if only by extrapolation.
    pub fn can_extrapolate(&self, tick: u64) -> bool {
        self.track.pose_at(self.at(tick), self.max_age).is_some()
    }

    /// The UGV agent's command asked for `m` metres (signed: negative in reverse) of driving
    /// and `rad` of turning (counter-clockwise) this tick.
    pub fn promise(&mut self, m: f64, rad: f64) {
        self.promised_m += m.abs();
        self.asked_m = m;
        self.promised_rad += rad.abs();
        self.asked_rad = rad;
    }

    /// m/s: the robot's forward speed at the last tick judged, by its own twist.
    pub fn speed(&self) -> f64 {
        self.track.speed_at(self.at(self.last.0))
    }

    /// (m, rad) the robot has driven and turned short of what its commands asked (never
    /// negative).
    pub fn behind(&self) -> (f64, f64) {
        (
            (self.promised_m - self.driven_m).max(0.0),
            (self.promised_rad - self.turned_rad).max(0.0),
        )
    }

    /// The pose for tick `tick`; `still` when the UGV was to stand still since the last one
    /// (the UAV sat on it, or it had no agent). Tick 0 is judged against the scenario's start:
    /// within the rendezvous radius and one tick of turning.
    pub fn judge(&mut self, tick: u64, still: bool) -> Judged {
        let t = self.at(tick);
        let Some(pose) = self.track.pose_at(t, self.max_age) else {
            return Judged::Fatal(self.silent(tick));
        };
        self.track.forget_before(t);
        let first = !self.judged_any;
        self.judged_any = true;
        let (_, prev, prev_motion) = self.last;
        let moved = (pose.position - prev.position).norm();
        let turned = normalize_angle(pose.heading - prev.heading).abs();
        self.last = (tick, pose, (moved, turned));
        if !first {
            let along = (pose.position - prev.position).dot(&prev.forward());
            self.driven_m += along * std::mem::take(&mut self.asked_m).signum();
            let turn = normalize_angle(pose.heading - prev.heading);
            self.turned_rad += turn * std::mem::take(&mut self.asked_rad).signum();
        }
        let (reach, turn) = self.limits_for(first, still, prev_motion);
        if moved <= reach + LIMIT_TOL && turned <= turn + LIMIT_TOL {
            self.in_episode = false;
            return Judged::Pose(pose);
        }
        let what = if first {
            format!(
                "at t = {t:.3} s the external UGV is {moved:.3} m and {turned:.3} rad from the scenario's start (limits {reach:.3} m, {turn:.3} rad)"
            )
        } else {
            format!(
                "from t = {:.3} s to {t:.3} s the external UGV moved {moved:.4} m and turned {turned:.4} rad (limits {reach:.4} m, {turn:.4} rad{})",
                t - self.dt,
                if still { ": the UAV sat on it" } else { "" }
            )
        };
        if first || moved > reach + self.radius {
            return Judged::Fatal(UgvFault {
                kind: UgvFaultKind::Teleport,
                detail: what,
            });
        }
        if std::mem::replace(&mut self.in_episode, true) {
            return Judged::Repeated(pose);
        }
        Judged::Reported(
            pose,
            UgvFault {
                kind: UgvFaultKind::TooFast,
                detail: what,
            },
        )
    }

    /// (m, rad) the robot may move and turn in one tick ([`UgvParams::tick_allowance`]); the
    /// first pose, within the rendezvous radius of the start and a tick of turning.
    fn limits_for(&self, first: bool, still: bool, prev: (f64, f64)) -> (f64, f64) {
        if first {
            let noise = 2.0 * self.limits.noise_m();
            return (self.radius + noise, self.limits.turn_rate * self.dt);
        }
        self.limits.tick_allowance(self.dt, still, prev)
    }

    fn silent(&self, tick: u64) -> UgvFault {
        let c = self.counts;
        let t = self.at(tick);
        if let Some(off) = self.offset_s
            && !self.track.reached(t)
        {
            return UgvFault {
                kind: UgvFaultKind::Offset,
                detail: format!(
                    "odometry is stamped {off:+.3} s from the mission clock at t = {t:.3} s ({} samples that far off dropped, {} taken): a robot stamping with the wall clock (ROS time = UNIX time) needs --clock system, one on a simulator's /clock --clock external",
                    c.offset, c.received
                ),
            };
        }
        UgvFault {
            kind: UgvFaultKind::Silent,
            detail: format!(
                "no odometry for t = {t:.3} s arrived on /tether/ugv/odom within {} s of mission time (the longer of the radio's bound, comms.max_delay or a tick, and the world's wall-clock floor), none within --odom-max-age {} s to extrapolate from; the last tick judged was t = {:.3} s ({} samples taken, {} stale, {} stamped ahead, {} rejected: undecodable or not in frame map or the odometry frame, {} offset)",
                self.bound,
                self.max_age,
                self.at(self.last.0),
                c.received,
                c.stale,
                c.future,
                c.rejected,
                c.offset
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    fn robot() -> ExternalUgv {
        let s = Scenario::from_toml_str(crate::scenario::tests::EXAMPLE, "s.toml").unwrap();
        ExternalUgv::new(&s.params, 0.1, 0.0, 0.1)
    }

    fn ahead(r: &ExternalUgv, m: f64) -> Pose {
        let p = r.last.1;
        Pose::new(p.position + p.forward() * m, p.heading)
    }

    #[test]
    fn a_robot_within_its_limits_is_taken_tick_by_tick() {
        let mut r = robot();
        let start = r.last.1;
        r.odometry(0.0, Frame::Map, start, (0.0, 0.0));
        assert_eq!(r.judge(0, false), Judged::Pose(start));
        let step = r.limits.speed * r.dt;
        let p = ahead(&r, step);
        r.odometry(0.1000000001, Frame::Map, p, (0.0, 0.0));
        assert!(r.has(1));
        assert_eq!(r.judge(1, false), Judged::Pose(p));
        r.odometry(0.05, Frame::Map, p, (0.0, 0.0));
        assert_eq!(r.counts().stale, 1);
        // Nothing newer: tick 2 is extrapolated from t = 0.1 (within the max age), tick 3 not.
        assert!(!r.has(2) && r.can_extrapolate(2));
        assert_eq!(r.judge(2, false), Judged::Pose(p));
        assert!(matches!(
            r.judge(3, false),
            Judged::Fatal(UgvFault {
                kind: UgvFaultKind::Silent,
                ..
            })
        ));
    }

    #[test]
    fn samples_off_the_tick_give_the_pose_at_the_tick() {
        let mut r = robot();
        let start = r.last.1;
        let v = 0.5 * r.limits.speed;
        // 50 Hz, starting 7 ms after the mission's t = 0, driving straight at v.
        for k in 0..20 {
            let t = 0.007 + 0.02 * k as f64;
            let at = Pose::new(start.position + start.forward() * (v * t), start.heading);
            r.odometry(t, Frame::Map, at, (v, 0.0));
        }
        for tick in 0..4 {
            assert!(r.has(tick));
            let want = v * tick as f64 * r.dt;
            let Judged::Pose(p) = r.judge(tick, false) else {
                panic!("tick {tick}")
            };
            assert!(((p.position - start.position).norm() - want).abs() < 1e-9);
        }
    }

    #[test]
    fn a_robot_on_another_clock_is_named_with_its_offset() {
        let mut r = robot();
        let start = r.last.1;
        r.odometry(1.8e9, Frame::Map, start, (0.0, 0.0));
        assert_eq!(r.counts().offset, 1);
        let Judged::Fatal(f) = r.judge(0, false) else {
            panic!()
        };
        assert_eq!(f.kind, UgvFaultKind::Offset);
        assert!(f.detail.contains("+1800000000.000 s"), "{}", f.detail);
        assert!(f.detail.contains("--clock system"), "{}", f.detail);
    }

    #[test]
    fn odometry_in_the_odom_frame_starts_at_the_depot() {
        let mut r = robot();
        let start = r.last.1;
        let odom = |x: f64| Pose::new(nalgebra::Point2::new(x, -7.0), 1.0);
        r.odometry(0.0, Frame::Odom, odom(3.0), (0.0, 0.0));
        assert_eq!(r.judge(0, false), Judged::Pose(start));
        r.odometry(0.1, Frame::Odom, odom(3.05), (0.0, 0.0));
        let Judged::Pose(p) = r.judge(1, false) else {
            panic!()
        };
        assert!(((p.position - start.position).norm() - 0.05).abs() < 1e-9);
    }

    #[test]
    fn declared_noise_and_braking_are_allowed() {
        let text = crate::scenario::tests::EXAMPLE.replacen(
            "[ugv]\n",
            "[ugv]\naccel = 0.5\npose_noise = 0.02\n",
            1,
        );
        let s = Scenario::from_toml_str(&text, "s.toml").unwrap();
        let mut r = ExternalUgv::new(&s.params, 0.1, 0.0, 0.1);
        let start = r.last.1;
        r.odometry(0.0, Frame::Map, start, (0.0, 0.0));
        r.judge(0, false);
        // A full tick plus 3 cm of noise (under twice the declared 2 cm).
        let p = ahead(&r, r.limits.speed * r.dt + 0.03);
        r.odometry(0.1, Frame::Map, p, (0.0, 0.0));
        assert_eq!(r.judge(1, false), Judged::Pose(p));
        // Held still, it may coast as far as a tick at full speed (measured with noise), but
        // no farther.
        let coast = r.limits.speed * r.dt + 0.03;
        let p = ahead(&r, coast);
        r.odometry(0.2, Frame::Map, p, (0.0, 0.0));
        assert_eq!(r.judge(2, true), Judged::Pose(p));
        let p = ahead(&r, r.last.2.0 + 0.09);
        r.odometry(0.3, Frame::Map, p, (0.0, 0.0));
        assert!(matches!(r.judge(3, true), Judged::Reported(..)));
    }

    #[test]
    fn too_fast_is_reported_once_a_teleport_ends_it() {
        let mut r = robot();
        let start = r.last.1;
        r.odometry(0.0, Frame::Map, start, (0.0, 0.0));
        r.judge(0, false);
        let fast = r.limits.speed * r.dt * 1.5;
        for (n, want_report) in [(1, true), (2, false)] {
            let p = ahead(&r, fast);
            r.odometry(n as f64 * 0.1, Frame::Map, p, (0.0, 0.0));
            let j = r.judge(n, false);
            assert_eq!(matches!(j, Judged::Reported(..)), want_report, "{j:?}");
            assert!(!matches!(j, Judged::Fatal(_)));
        }
        let p = ahead(&r, r.limits.speed * r.dt + r.radius + 0.1);
        r.odometry(0.3, Frame::Map, p, (0.0, 0.0));
        assert!(matches!(
            r.judge(3, false),
            Judged::Fatal(UgvFault {
                kind: UgvFaultKind::Teleport,
                ..
            })
        ));
    }

    #[test]
    fn still_means_still_and_the_start_is_the_depot() {
        let mut r = robot();
        let off = Pose::new(
            r.last.1.position + nalgebra::Vector2::new(r.radius + 0.5, 0.0),
            0.0,
        );
        r.odometry(0.0, Frame::Map, off, (0.0, 0.0));
        assert!(matches!(
            r.judge(0, false),
            Judged::Fatal(UgvFault {
                kind: UgvFaultKind::Teleport,
                ..
            })
        ));
        let mut r = robot();
        let start = r.last.1;
        r.odometry(0.0, Frame::Map, start, (0.0, 0.0));
        r.judge(0, false);
        let p = ahead(&r, 0.01);
        r.odometry(0.1, Frame::Map, p, (0.0, 0.0));
        assert!(matches!(r.judge(1, true), Judged::Reported(..)));
    }
}
