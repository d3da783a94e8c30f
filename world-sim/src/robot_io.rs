//! The world process's side of an external UGV (`--ugv external`, docs/ros2.md): it hands each
//! tick's twist and clock to the ROS 2 session, and awaits the robot's odometry for the tick,
//! at most the radio's bound, republishing the clock meanwhile (a clock lost under congestion
//! does not make a robot silent). What arrives is decoded here and judged by the driver
//! (`robot::ExternalUgv`); what is not odometry in frame `map` is counted and named once.

use crate::driver::WorldDriver;
use nalgebra::Point2;
use planner_core::Pose;
use protocol::ros2::FRAME;
use protocol::ros2::ugv::decode_odometry;
use protocol::ros2_bus::OdometrySample;
use protocol::ros2_bus::Ros2Bus;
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

#[derive(Debug, Default)]
pub(crate) struct RobotIo {
    said: [bool; 3],
}

impl RobotIo {
    /// Before the mission: the clock at t = 0 until the robot answers, at most `timeout_s`
    /// (the join timeout). Without an answer the driver's start ends the mission as silent.
    pub(crate) async fn first_pose(
        &mut self,
        ros2: &mut Option<Ros2Bus>,
        driver: &mut WorldDriver,
        timeout_s: f64,
    ) {
        if let Some(r) = ros2 {
            r.clock(0.0).await;
        }
        let wall = Duration::from_secs_f64(timeout_s);
        if !self
            .await_tick(ros2, driver, 0.0, wall, FIRST_RECLOCK)
            .await
        {
            protocol::say!(
                "world-sim: no odometry on /tether/ugv/odom answered /clock at t = 0 within {timeout_s} s (--join-timeout): is the robot running, on this ROS domain, and connected to the router --ros2-connect names?"
            );
        }
    }

    /// The tick's twist out at once, the next clock when the next tick is due (`due`, on the
    /// wall clock), then the robot's odometry for it awaited for the radio's bound (scaled to
    /// the wall clock by `rtf`). Topics are not ordered against each other on the way (a ROS 2
    /// executor, like rmw_zenoh's Python stand-ins, may hand a robot the clock first), so the
    /// twist gets the rest of the tick's wall time to arrive before the robot integrates it.
    pub(crate) async fn drive(
        &mut self,
        ros2: &mut Option<Ros2Bus>,
        driver: &mut WorldDriver,
        rtf: f64,
        due: Option<Instant>,
    ) {
        let Some(twist) = driver.ugv_twist() else {
            return;
        };
        let Some((tick, bound)) = driver.awaiting_odometry() else {
            return;
        };
        let t = driver.clock().at(tick);
        if let Some(r) = ros2.as_mut() {
            r.twist(twist).await;
            if let Some(due) = due {
                tokio::time::sleep_until(due.into()).await;
            }
            r.clock(t).await;
        }
        let wall = Duration::from_secs_f64(bound / rtf);
        let every = (wall / 4).max(MIN_RECLOCK);
        self.await_tick(ros2, driver, t, wall, every).await;
    }

    /// Feeds samples to the driver until the awaited tick's odometry is in (true) or `wall`
    /// has passed, republishing the clock at `t` every `every`.
    async fn await_tick(
        &mut self,
        ros2: &mut Option<Ros2Bus>,
        driver: &mut WorldDriver,
        t: f64,
        wall: Duration,
        every: Duration,
    ) -> bool {
        let deadline = Instant::now() + wall;
        let Some(ros2) = ros2.as_mut() else {
            return false;
        };
        while driver.awaiting_odometry().is_some() {
            let reclock = (Instant::now() + every).min(deadline);
            let got = tokio::select! {
                s = ros2.odometry() => Some(s),
                _ = tokio::time::sleep_until(reclock.into()) => None,
            };
            match got {
                Some(s) => self.feed(driver, s),
                None if Instant::now() >= deadline => return false,
                None => ros2.clock(t).await,
            }
        }
        true
    }

    fn feed(&mut self, driver: &mut WorldDriver, sample: OdometrySample) {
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
            Ok(o) if o.frame_id == FRAME => {
                let pose = Pose::new(Point2::new(o.x, o.y), o.yaw);
                driver.odometry(o.stamp(), pose);
            }
            Ok(o) => {
                let msg = format!(
                    "odometry in frame {:?} dropped: the world needs poses in {FRAME:?} (the scenario's axes)",
                    o.frame_id
                );
                self.drop(driver, Drop::Frame, msg);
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
