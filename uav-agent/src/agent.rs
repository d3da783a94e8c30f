//! The UAV agent's state machine: see the crate documentation.

use planner_core::online::{OnlinePlanner, UgvReport};
use planner_core::policy::Oracle;
use planner_core::{Plan, PlanError, SegmentOptions};
use protocol::{MissionSpec, SiteUpdate, UavCommand, UavObservation, UgvStatus};

/// The UAV's agent.
#[derive(Debug, Clone)]
pub struct UavAgent {
    planner: OnlinePlanner,
    phase1: Plan,
    /// Tick of the last send of the current site.
    last_send: Option<u64>,
}

impl UavAgent {
    /// Plans Phase 1 for `spec` (seeded by `seed`) with the spec's policy and gets ready for
    /// tick 0. The `clairvoyant` policy is refused: it needs [`UavAgent::with_oracle`].
    pub fn new(spec: MissionSpec, dt: f64, seed: u64) -> Result<Self, PlanError> {
        Self::with_oracle(spec, dt, seed, None)
    }

    /// As [`UavAgent::new`], handed the true processing costs for the `clairvoyant` policy
    /// (every other policy ignores them). Only the in-process engine has them to give.
    pub fn with_oracle(
        spec: MissionSpec,
        dt: f64,
        seed: u64,
        oracle: Option<Oracle>,
    ) -> Result<Self, PlanError> {
        Self::with_tour(spec, dt, seed, oracle, None)
    }

    /// As [`UavAgent::with_oracle`], on the TSP tour its seed gives when the caller has already
    /// solved it (`planner_core::online::flyable_phase1`): the in-process engine of a study.
    pub fn with_tour(
        spec: MissionSpec,
        dt: f64,
        seed: u64,
        oracle: Option<Oracle>,
        tour: Option<&[usize]>,
    ) -> Result<Self, PlanError> {
        let options = SegmentOptions {
            seed,
            tsp_kicks: None,
        };
        let phase1 = planner_core::online::flyable_phase1(&spec, options, dt, oracle, tour)?;
        Ok(Self {
            planner: OnlinePlanner::new(spec, phase1.clone(), dt),
            phase1,
            last_send: None,
        })
    }

    /// The Phase 1 plan it started from.
    pub fn phase1(&self) -> &Plan {
        &self.phase1
    }

    /// A status message from the UGV.
    pub fn handle_status(&mut self, status: UgvStatus) {
        self.planner.observe_ugv(UgvReport {
            tick: status.tick,
            pose: status.pose,
            speed: status.speed,
            site_seq: status.site_seq,
            goal: status.goal,
        });
    }

    /// One tick. Fills `command` (its event list is reused, so a tick allocates nothing once it
    /// has grown) and returns the site update to send to the UGV: a new site, or the current one
    /// again when the UGV has not acknowledged it for a re-send period.
    pub fn step(&mut self, obs: &UavObservation, command: &mut UavCommand) -> Option<SiteUpdate> {
        command.events.clear();
        let d = self.planner.decide(obs, &mut command.events);
        command.tick = obs.tick;
        command.action = d.action;
        let resend = self.planner.resend_ticks() as u64;
        let due = !self.planner.acked()
            && self
                .last_send
                .is_none_or(|t| obs.tick >= t.saturating_add(resend));
        let m = d.new_site.or(due.then(|| self.planner.site()))?;
        self.last_send = Some(obs.tick);
        Some(SiteUpdate {
            seq: m.seq,
            site: m.site,
        })
    }
}
