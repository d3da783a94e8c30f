//! The UGV agent's state machine: see the crate documentation.

use crate::controller;
use nalgebra::Point2;
use planner_core::UgvParams;
use protocol::{MissionSpec, SiteUpdate, UgvCommand, UgvObservation, UgvStatus};

/// The UGV's agent.
#[derive(Debug, Clone)]
pub struct UgvAgent {
    ugv: UgvParams,
    dt: f64,
    site: Option<SiteUpdate>,
    /// m/s, signed: the mean speed the last command asked for (0 under a landed UAV).
    speed: f64,
}

impl UgvAgent {
    pub fn new(spec: &MissionSpec, dt: f64) -> Self {
        Self {
            ugv: spec.ugv,
            dt,
            site: None,
            speed: 0.0,
        }
    }

    /// A site update from the UAV; stale or repeated ones change nothing.
    pub fn handle_site(&mut self, update: SiteUpdate) {
        if self.site.is_none_or(|s| update.seq > s.seq) {
            self.site = Some(update);
        }
    }

    /// The site it is driving to, if any.
    pub fn goal(&self) -> Option<Point2<f64>> {
        self.site.map(|s| s.site)
    }

    /// One tick: the motion to apply and the status to send to the UAV.
    pub fn step(&mut self, obs: &UgvObservation) -> (UgvCommand, UgvStatus) {
        let speed_before = self.speed;
        let (rotate, drive) = match (self.site, obs.uav_landed) {
            (Some(s), false) => {
                controller::drive_tick(&self.ugv, obs.pose, s.site, self.dt, self.speed)
            }
            _ => (0.0, 0.0),
        };
        self.speed = drive / self.dt;
        (
            UgvCommand {
                tick: obs.tick,
                rotate,
                drive,
            },
            UgvStatus {
                tick: obs.tick,
                pose: obs.pose,
                speed: speed_before,
                site_seq: self.site.map_or(0, |s| s.seq),
                goal: self.goal(),
            },
        )
    }
}
