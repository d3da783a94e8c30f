//! The UGV's process: [`UgvAgent`] behind the shared agent loop of `protocol::shell`.

use crate::UgvAgent;
use protocol::codec::Role;
use protocol::faults::Link;
use protocol::keys::Keys;
use protocol::shell::AgentCore;
use protocol::wire::{FromUgv, SpecMsg, ToUgv};
use protocol::{SiteUpdate, UgvCommand, UgvStatus};

/// The state machine and its last command.
pub struct UgvCore {
    agent: UgvAgent,
    command: UgvCommand,
}

impl AgentCore for UgvCore {
    type Obs = ToUgv;
    type PeerIn = SiteUpdate;
    type PeerOut = UgvStatus;
    type Cmd = FromUgv;
    const ROLE: Role = Role::Ugv;
    const OBS_LINK: Link = Link::WorldToUgv;
    const PEER_LINK: Link = Link::UavToUgv;
    const PEER: Role = Role::Uav;

    fn obs_key(k: &Keys) -> String {
        k.ugv_observation()
    }
    fn cmd_key(k: &Keys) -> String {
        k.ugv_command()
    }
    fn peer_in_key(k: &Keys) -> String {
        k.site()
    }
    fn peer_out_key(k: &Keys) -> String {
        k.ugv_status()
    }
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

/// Runs the UGV process; returns the exit code.
pub async fn run_role(args: protocol::cli::AgentArgs) -> u8 {
    protocol::shell::run_agent::<UgvCore>(args).await
}
