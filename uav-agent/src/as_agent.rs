//! [`UavAgent`] as the agent driver sees it (`protocol::driver::Agent`): the world's
//! observations in, site updates to the UGV and the command to the world out.

use crate::agent::UavAgent;
use planner_core::online::UavAction;
use planner_core::policy::Oracle;
use planner_core::{Plan, PlanError};
use protocol::driver::Agent;
use protocol::faults::Link;
use protocol::wire::{FromUav, SpecMsg, ToUav};
use protocol::{Role, SiteUpdate, UavCommand, UgvStatus};

/// The state machine and its last command.
pub struct UavCore {
    agent: UavAgent,
    command: UavCommand,
}

impl UavCore {
    /// As [`Agent::from_spec`], handed the true processing costs for the `clairvoyant` policy:
    /// only the in-process engine has them to give.
    pub fn with_oracle(spec: &SpecMsg, oracle: Option<Oracle>) -> Result<Self, PlanError> {
        Self::with_tour(spec, oracle, None)
    }

    /// As [`UavCore::with_oracle`], on a TSP tour the caller already solved for this spec's
    /// seed (a study's in-process engine; see `UavAgent::with_tour`).
    pub fn with_tour(
        spec: &SpecMsg,
        oracle: Option<Oracle>,
        tour: Option<&[usize]>,
    ) -> Result<Self, PlanError> {
        let agent = UavAgent::with_tour(spec.spec.clone(), spec.dt, spec.seed, oracle, tour)?;
        Ok(Self {
            agent,
            command: UavCommand {
                tick: 0,
                action: UavAction::Land,
                events: Vec::with_capacity(16),
            },
        })
    }

    /// The Phase 1 plan the UAV started from.
    pub fn phase1(&self) -> &Plan {
        self.agent.phase1()
    }
}

impl Agent for UavCore {
    type Obs = ToUav;
    type PeerIn = UgvStatus;
    type PeerOut = SiteUpdate;
    type Cmd = FromUav;
    const ROLE: Role = Role::Uav;
    const PEER: Role = Role::Ugv;
    const OBS_LINK: Link = Link::WorldToUav;
    const PEER_LINK: Link = Link::UgvToUav;

    fn from_spec(spec: &SpecMsg) -> Result<Self, String> {
        Self::with_oracle(spec, None).map_err(|e| e.to_string())
    }
    fn tick(obs: &ToUav) -> u64 {
        obs.obs.tick
    }
    fn peer_expected(obs: &ToUav) -> u64 {
        obs.peer_expected
    }
    fn handle_peer(&mut self, m: UgvStatus) {
        self.agent.handle_status(m);
    }
    fn step(&mut self, obs: &ToUav) -> Option<SiteUpdate> {
        self.agent.step(&obs.obs, &mut self.command)
    }
    fn command(&self, sent: u64) -> FromUav {
        FromUav {
            command: self.command.clone(),
            sent,
        }
    }
}
