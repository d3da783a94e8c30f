//! [`UgvAgent`] as the agent driver sees it (`protocol::driver::Agent`): the world's
//! observations and the UAV's sites in, status reports and the command out.

use crate::agent::UgvAgent;
use protocol::driver::Agent;
use protocol::faults::Link;
use protocol::wire::{FromUgv, SpecMsg, ToUgv};
use protocol::{Role, SiteUpdate, UgvCommand, UgvStatus};

/// The state machine and its last command.
pub struct UgvCore {
    agent: UgvAgent,
    command: UgvCommand,
}

impl Agent for UgvCore {
    type Obs = ToUgv;
    type PeerIn = SiteUpdate;
    type PeerOut = UgvStatus;
    type Cmd = FromUgv;
    const ROLE: Role = Role::Ugv;
    const PEER: Role = Role::Uav;
    const OBS_LINK: Link = Link::WorldToUgv;
    const PEER_LINK: Link = Link::UavToUgv;

    fn from_spec(spec: &SpecMsg) -> Result<Self, String> {
        Ok(Self {
            agent: UgvAgent::new(&spec.spec, spec.dt),
            command: UgvCommand {
                tick: 0,
                rotate: 0.0,
                drive: 0.0,
            },
        })
    }
    fn tick(obs: &ToUgv) -> u64 {
        obs.obs.tick
    }
    fn peer_expected(obs: &ToUgv) -> u64 {
        obs.peer_expected
    }
    fn handle_peer(&mut self, m: SiteUpdate) {
        self.agent.handle_site(m);
    }
    fn step(&mut self, obs: &ToUgv) -> Option<UgvStatus> {
        let (cmd, status) = self.agent.step(&obs.obs);
        self.command = cmd;
        Some(status)
    }
    fn command(&self, sent: u64) -> FromUgv {
        FromUgv {
            command: self.command,
            sent,
        }
    }
}
