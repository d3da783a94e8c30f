//! An external UGV (`--ugv external`): a robot outside tether whose odometry is the UGV's pose.
//! The world still owns fuel, targets and judging, so it holds the robot to the contract the
//! planner's bounds assume (docs/ros2.md): one pose per tick, stamped with the tick, within the
//! declared speed and turn rate (still while the UAV sits on it). Sans-IO: the world shell
//! feeds it decoded samples and asks it for each tick's pose.

use planner_core::{MissionParams, Pose, UgvParams, normalize_angle};
use protocol::events::UgvFaultKind;

/// Slack on the limits (m, rad) for a robot's float arithmetic: `tether check`'s tolerance.
const LIMIT_TOL: f64 = 1e-6;

/// The odometry samples an external UGV sent, by fate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OdometryCounts {
    /// Decoded and filed for the tick they were stamped with.
    pub received: u64,
    /// Stamped with a tick already judged.
    pub stale: u64,
    /// Stamped with a tick not yet begun.
    pub future: u64,
    /// Not an odometry message in frame `map` (undecodable, or another frame).
    pub rejected: u64,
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
    /// The last tick judged and the pose taken for it.
    last: (u64, Pose),
    /// The newest sample for the tick awaited (latest wins).
    inbox: Option<(u64, Pose)>,
    /// Whether the last tick judged was reported as too fast (one report per episode).
    in_episode: bool,
    judged_any: bool,
    counts: OdometryCounts,
}

impl ExternalUgv {
    /// The robot of a mission whose UGV starts at the scenario's depot and heading. A tick's
    /// odometry is awaited for the radio's bound (`comms.max_delay`, at least a tick) or
    /// `floor` s of mission time (the world's wall-clock floor at its real-time factor),
    /// whichever is longer.
    pub fn new(params: &MissionParams, dt: f64, floor: f64) -> Self {
        Self {
            limits: params.ugv,
            dt,
            radius: params.rendezvous_radius,
            bound: params.comms.max_delay.max(dt).max(floor),
            last: (0, Pose::new(params.depot, params.ugv.heading)),
            inbox: None,
            in_episode: false,
            judged_any: false,
            counts: OdometryCounts::default(),
        }
    }

    /// s of mission time the world waits for a tick's odometry before the robot is silent.
    pub fn bound(&self) -> f64 {
        self.bound
    }

    pub fn counts(&self) -> OdometryCounts {
        self.counts
    }

    /// The tick whose odometry the world awaits: 0 before the first, then the one after the
    /// last judged.
    pub fn awaiting(&self) -> u64 {
        if self.judged_any { self.last.0 + 1 } else { 0 }
    }

    /// A decoded sample stamped `stamp` (s of mission time).
    pub fn odometry(&mut self, stamp: f64, pose: Pose) {
        let awaiting = self.awaiting();
        let tick = (stamp / self.dt).round();
        let tick = if tick.is_finite() && tick >= 0.0 {
            tick as u64
        } else {
            u64::MAX
        };
        if tick < awaiting {
            self.counts.stale += 1;
        } else if tick > awaiting {
            self.counts.future += 1;
        } else {
            self.counts.received += 1;
            self.inbox = Some((tick, pose));
        }
    }

    /// A sample that was not an odometry message in frame `map`.
    pub fn rejected(&mut self) {
        self.counts.rejected += 1;
    }

    /// Whether tick `tick`'s odometry is in.
    pub fn has(&self, tick: u64) -> bool {
        self.inbox.is_some_and(|(t, _)| t == tick)
    }

    /// The pose for tick `tick`; `still` when the UGV was to stand still since the last one
    /// (the UAV sat on it, or it had no agent). Tick 0 is judged against the scenario's start:
    /// within the rendezvous radius and one tick of turning.
    pub fn judge(&mut self, tick: u64, still: bool) -> Judged {
        let Some((_, pose)) = self.inbox.take().filter(|&(t, _)| t == tick) else {
            return Judged::Fatal(self.silent(tick));
        };
        let first = !self.judged_any;
        self.judged_any = true;
        let prev = self.last.1;
        self.last = (tick, pose);
        let moved = (pose.position - prev.position).norm();
        let turned = normalize_angle(pose.heading - prev.heading).abs();
        let (reach, turn) = if first {
            (self.radius, self.limits.turn_rate * self.dt)
        } else if still {
            (0.0, 0.0)
        } else {
            (self.limits.speed * self.dt, self.limits.turn_rate * self.dt)
        };
        let at = tick as f64 * self.dt;
        if moved <= reach + LIMIT_TOL && turned <= turn + LIMIT_TOL {
            self.in_episode = false;
            return Judged::Pose(pose);
        }
        let what = if first {
            format!(
                "at t = {at:.3} s the external UGV is {moved:.3} m and {turned:.3} rad from the scenario's start (limits {reach:.3} m, {turn:.3} rad)"
            )
        } else {
            format!(
                "from t = {:.3} s to {at:.3} s the external UGV moved {moved:.4} m and turned {turned:.4} rad (limits {reach:.4} m, {turn:.4} rad{})",
                at - self.dt,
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

    fn silent(&self, tick: u64) -> UgvFault {
        let c = self.counts;
        UgvFault {
            kind: UgvFaultKind::Silent,
            detail: format!(
                "no odometry stamped t = {:.3} s arrived on /tether/ugv/odom within {} s of mission time (the longer of the radio's bound, comms.max_delay or a tick, and the world's wall-clock floor); the last was for t = {:.3} s ({} samples taken, {} stale, {} stamped ahead, {} rejected: undecodable or not in frame map)",
                tick as f64 * self.dt,
                self.bound,
                self.last.0 as f64 * self.dt,
                c.received,
                c.stale,
                c.future,
                c.rejected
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
        ExternalUgv::new(&s.params, 0.1, 0.0)
    }

    fn ahead(r: &ExternalUgv, m: f64) -> Pose {
        let p = r.last.1;
        Pose::new(p.position + p.forward() * m, p.heading)
    }

    #[test]
    fn a_robot_within_its_limits_is_taken_tick_by_tick() {
        let mut r = robot();
        let start = r.last.1;
        r.odometry(0.0, start);
        assert_eq!(r.judge(0, false), Judged::Pose(start));
        let step = r.limits.speed * r.dt;
        let p = ahead(&r, step);
        r.odometry(0.1000000001, p);
        assert!(r.has(1));
        assert_eq!(r.judge(1, false), Judged::Pose(p));
        r.odometry(0.1, p);
        r.odometry(0.3, p);
        assert_eq!((r.counts().stale, r.counts().future), (1, 1));
        assert!(matches!(
            r.judge(2, false),
            Judged::Fatal(UgvFault {
                kind: UgvFaultKind::Silent,
                ..
            })
        ));
    }

    #[test]
    fn too_fast_is_reported_once_a_teleport_ends_it() {
        let mut r = robot();
        let start = r.last.1;
        r.odometry(0.0, start);
        r.judge(0, false);
        let fast = r.limits.speed * r.dt * 1.5;
        for (n, want_report) in [(1, true), (2, false)] {
            let p = ahead(&r, fast);
            r.odometry(n as f64 * 0.1, p);
            let j = r.judge(n, false);
            assert_eq!(matches!(j, Judged::Reported(..)), want_report, "{j:?}");
            assert!(!matches!(j, Judged::Fatal(_)));
        }
        let p = ahead(&r, r.limits.speed * r.dt + r.radius + 0.1);
        r.odometry(0.3, p);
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
        r.odometry(0.0, off);
        assert!(matches!(
            r.judge(0, false),
            Judged::Fatal(UgvFault {
                kind: UgvFaultKind::Teleport,
                ..
            })
        ));
        let mut r = robot();
        let start = r.last.1;
        r.odometry(0.0, start);
        r.judge(0, false);
        let p = ahead(&r, 0.01);
        r.odometry(0.1, p);
        assert!(matches!(r.judge(1, true), Judged::Reported(..)));
    }
}
