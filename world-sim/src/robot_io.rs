//! The world process's side of an external UGV (`--ugv external`, docs/ros2.md): it hands each
//! tick's twist to the ROS 2 session and awaits the robot's pose at the next tick's time. On
//! tether's clock it publishes that time on `/clock` when it is due, and again on a fixed
//! schedule while it waits (a clock lost under congestion does not make a robot silent); on
//! another clock it waits for that clock to pass it. A pose is in when a sample at or after the
//! tick's time has come (interpolated), or once the tick's time plus `--odom-max-age` has passed
//! with a sample that recent (extrapolated). What arrives is decoded here, its stamp put on
//! mission time, and judged by the driver (`robot::ExternalUgv`); what is not odometry in frame
//! `map` or the odometry frame is counted and named once.

use crate::driver::WorldDriver;
use crate::mission_clock::MissionClock;
use crate::robot::Frame;
use nalgebra::Point2;
use planner_core::Pose;
use protocol::ros2::FRAME;
use protocol::ros2::ugv::decode_odometry;
use protocol::ros2_bus::{ClockKind, OdometrySample, Ros2Bus};
use std::time::{Duration, Instant};

/// Wall clock between repeated clocks while the first odometry is awaited.
const FIRST_RECLOCK: Duration = Duration::from_millis(100);

/// Wall clock: the shortest spacing of repeated clocks within a tick.
const MIN_RECLOCK: Duration = Duration::from_millis(5);

/// Why samples were dropped, each named once on stderr.
#[derive(Debug, Clone, Copy)]
enum Drop {
    Undecodable,
    Frame,
    Type,
}

#[derive(Debug)]
pub(crate) struct RobotIo {
    said: [bool; 3],
    /// The odometry frame taken besides `map` (`--odom-frame`).
    odom_frame: String,
    /// Wall clock: the least a tick's odometry is awaited (the shell's silence floor).
    floor: Duration,
}

/// What one wait for a tick's pose may do: its time, when it gives up, and on tether's clock
/// how often it repeats the clock.
struct Wait {
    t: f64,
    give_up: Instant,
    reclock: Option<Duration>,
}

impl RobotIo {
    pub(crate) fn new(odom_frame: &str, floor: Duration) -> Self {
        Self {
            said: [false; 3],
            odom_frame: odom_frame.to_string(),
            floor,
        }
    }

    /// Before the mission: the robot's pose at t = 0, at most `timeout_s` (the join timeout).
    /// On tether's clock /clock = 0 is published every 100 ms meanwhile. Without an answer the
    /// driver's start ends the mission as silent.
    pub(crate) async fn first_pose(
        &mut self,
        ros2: &mut Option<Ros2Bus>,
        driver: &mut WorldDriver,
        clock: &MissionClock,
        timeout_s: f64,
    ) {
        let own = clock.kind() == ClockKind::Tether;
        if own && let Some(r) = ros2 {
            r.clock(0.0).await;
        }
        let wait = Wait {
            t: 0.0,
            give_up: Instant::now() + Duration::from_secs_f64(timeout_s),
            reclock: own.then_some(FIRST_RECLOCK),
        };
        if !self.await_tick(ros2, driver, clock, wait).await {
            let asked = if own {
                "answered /clock at t = 0"
            } else {
                "arrived"
            };
            protocol::say!(
                "world-sim: no odometry on /tether/ugv/odom {asked} within {timeout_s} s (--join-timeout): is the robot running, on this ROS domain, and connected to the router --ros2-connect names?"
            );
        }
    }

    /// The tick's twist out at once; when the next tick is due (`due`, on the wall clock),
    /// on tether's clock that time on /clock; then the robot's pose for it awaited for the
    /// radio's bound (scaled to the wall clock by the clock's rate). Topics are not ordered
    /// against each other on the way (a ROS 2 executor, like rmw_zenoh's Python stand-ins, may
    /// hand a robot the clock first), so the twist gets the rest of the tick's wall time to
    /// arrive before the robot integrates it.
    pub(crate) async fn drive(
        &mut self,
        ros2: &mut Option<Ros2Bus>,
        driver: &mut WorldDriver,
        clock: &MissionClock,
        due: Option<Instant>,
    ) {
        let Some(twist) = driver.ugv_twist() else {
            return;
        };
        let Some((tick, bound)) = driver.awaiting_odometry() else {
            return;
        };
        let t = driver.clock().at(tick);
        let own = clock.kind() == ClockKind::Tether;
        if let Some(r) = ros2.as_mut() {
            r.twist(twist).await;
            match (own, due) {
                (true, Some(due)) => tokio::time::sleep_until(due.into()).await,
                (false, _) => clock.wait_until(t).await,
                _ => {}
            }
            r.clock(t).await;
        }
        let wall = Duration::from_secs_f64(bound / clock.rate()).max(self.floor);
        let wait = Wait {
            t,
            give_up: Instant::now() + wall,
            reclock: own.then_some((wall / 4).max(MIN_RECLOCK)),
        };
        self.await_tick(ros2, driver, clock, wait).await;
    }

    /// Feeds samples to the driver until the awaited tick's pose is in (true) or the wait
    /// gives up, republishing the clock on tether's schedule.
    async fn await_tick(
        &mut self,
        ros2: &mut Option<Ros2Bus>,
        driver: &mut WorldDriver,
        clock: &MissionClock,
        w: Wait,
    ) -> bool {
        let Some(ros2) = ros2.as_mut() else {
            return false;
        };
        // Extrapolation is taken once the tick's time plus the max age has come.
        let max_age = driver.odometry_max_age();
        let extrapolate_at = clock
            .due(w.t + max_age)
            .unwrap_or_else(Instant::now)
            .min(w.give_up);
        let mut next_clock = w.reclock.map(|e| Instant::now() + e);
        while driver.awaiting_odometry().is_some() {
            let now = Instant::now();
            if now >= extrapolate_at && driver.odometry_extrapolable() {
                return true;
            }
            if now >= w.give_up {
                return false;
            }
            let mut wake = w.give_up;
            if now < extrapolate_at {
                wake = wake.min(extrapolate_at);
            }
            if let Some(c) = next_clock {
                wake = wake.min(c);
            }
            tokio::select! {
                s = ros2.odometry() => self.feed(driver, clock, s),
                _ = tokio::time::sleep_until(wake.into()) => {
                    if let (Some(c), Some(every)) = (next_clock, w.reclock)
                        && Instant::now() >= c
                    {
                        ros2.clock(w.t).await;
                        next_clock = Some(c + every);
                    }
                }
            }
        }
        true
    }

    fn feed(&mut self, driver: &mut WorldDriver, clock: &MissionClock, sample: OdometrySample) {
        let bytes = match sample {
            OdometrySample::Payload(b) => b,
            OdometrySample::WrongType(key) => {
                let msg = format!(
                    "a sample on {key} dropped: not nav_msgs/msg/Odometry with its ROS 2 Jazzy type hash"
                );
                return self.drop(driver, Drop::Type, msg);
            }
        };
        match decode_odometry(&bytes) {
            Ok(o) => {
                let frame = if o.frame_id == FRAME {
                    Frame::Map
                } else if o.frame_id == self.odom_frame {
                    Frame::Odom
                } else {
                    let msg = format!(
                        "odometry in frame {:?} dropped: the world takes poses in {FRAME:?} (the scenario's axes) or in {:?} (--odom-frame: its first pose is the depot)",
                        o.frame_id, self.odom_frame
                    );
                    return self.drop(driver, Drop::Frame, msg);
                };
                let pose = Pose::new(Point2::new(o.x, o.y), o.yaw);
                driver.odometry(clock.to_mission(o.stamp()), frame, pose, o.twist);
            }
            Err(e) => self.drop(
                driver,
                Drop::Undecodable,
                format!("an odometry sample dropped: {e}"),
            ),
        }
    }

    fn drop(&mut self, driver: &mut WorldDriver, why: Drop, msg: String) {
        driver.odometry_rejected();
        if !std::mem::replace(&mut self.said[why as usize], true) {
            protocol::say!(
                "world-sim: {msg} (further ones are counted in the summary's odometry.rejected)"
            );
        }
    }
}
