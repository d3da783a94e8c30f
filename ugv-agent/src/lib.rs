//! ugv-agent: the UGV's side of a mission as a sans-IO state machine.
//!
//! [`UgvAgent`] hears refuel sites from the UAV (latest sequence number wins), drives to the
//! latest one with [`controller::drive_tick`], holds still while the UAV sits on it, and reports
//! its pose every tick. It never reads a clock or a socket; the agent driver feeds it, in the process
//! shell and in the in-process engine alike.

mod as_agent;
pub mod controller;
#[cfg(feature = "net")]
pub mod shell;

pub use as_agent::UgvCore;

use nalgebra::Point2;
use planner_core::UgvParams;
use protocol::{MissionSpec, SiteUpdate, UgvCommand, UgvObservation, UgvStatus};

/// The UGV's agent.
#[derive(Debug, Clone)]
pub struct UgvAgent {
    ugv: UgvParams,
    dt: f64,
    site: Option<SiteUpdate>,
}

impl UgvAgent {
    pub fn new(spec: &MissionSpec, dt: f64) -> Self {
        Self {
            ugv: spec.ugv,
            dt,
            site: None,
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
        let (rotate, drive) = match (self.site, obs.uav_landed) {
            (Some(s), false) => controller::drive_tick(&self.ugv, obs.pose, s.site, self.dt),
            _ => (0.0, 0.0),
        };
        (
            UgvCommand {
                tick: obs.tick,
                rotate,
                drive,
            },
            UgvStatus {
                tick: obs.tick,
                pose: obs.pose,
                site_seq: self.site.map_or(0, |s| s.seq),
                goal: self.goal(),
            },
        )
    }
}
