//! The UAV's process: [`UavAgent`] behind the shared agent loop of `protocol::shell`.

use crate::UavAgent;
use planner_core::online::UavAction;
use protocol::codec::Role;
use protocol::faults::Link;
use protocol::keys::Keys;
use protocol::shell::AgentCore;
use protocol::wire::{FromUav, SpecMsg, ToUav};
use protocol::{SiteUpdate, UavCommand, UgvStatus};

/// The state machine and its last command.
pub struct UavCore {
    agent: UavAgent,
    command: UavCommand,
}

impl AgentCore for UavCore {
    type Obs = ToUav;
    type PeerIn = UgvStatus;
    type PeerOut = SiteUpdate;
    type Cmd = FromUav;
    const ROLE: Role = Role::Uav;
    const OBS_LINK: Link = Link::WorldToUav;
    const PEER_LINK: Link = Link::UgvToUav;
    const PEER: Role = Role::Ugv;

    fn obs_key(k: &Keys) -> String {
        k.uav_observation()
    }
    fn cmd_key(k: &Keys) -> String {
        k.uav_command()
    }
    fn peer_in_key(k: &Keys) -> String {
        k.ugv_status()
    }
    fn peer_out_key(k: &Keys) -> String {
        k.site()
    }
    fn from_spec(spec: &SpecMsg) -> Result<Self, String> {
        let agent =
            UavAgent::new(spec.spec.clone(), spec.dt, spec.seed).map_err(|e| e.to_string())?;
        Ok(Self {
            agent,
            command: UavCommand {
                tick: 0,
                action: UavAction::Land,
                events: Vec::new(),
            },
        })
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

/// Runs the UAV process; returns the exit code.
pub async fn run_role(args: protocol::cli::AgentArgs) -> u8 {
    protocol::shell::run_agent::<UavCore>(args).await
}
