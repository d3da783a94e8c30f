//! The fault model wired to a mission's links, once for every engine: the in-process engine
//! and the process shells call exactly these, so they see the same faults in the same order.
//!
//! [`AgentLinks`] is an agent's receiving side: its own observations (world -> agent) and the
//! other agent's radio messages. [`WorldLinks`] is the world's: it receives the commands
//! (agent -> world), and it evaluates the same fates as the agents for what they receive — the
//! fault model is a pure function of numbers both sides know — so it can log every injected
//! fault and knows which agents step at a tick (and which commands to wait for).

use crate::faults::{Channel, Delivery, FaultProfile, Injected, Latest, Link};
use crate::messages::UgvCommand;
use planner_core::online::UavAction;

/// An agent's receiving side.
#[derive(Debug, Clone)]
pub struct AgentLinks<O, P> {
    obs: Channel,
    observed: Latest<O>,
    peer: Channel,
    heard: Delivery<P>,
}

impl<O: Clone, P: Clone> AgentLinks<O, P> {
    /// `obs`: the world's link to this agent; `peer`: the other agent's link to it.
    pub fn new(profile: &FaultProfile, dt: f64, obs: Link, peer: Link) -> Self {
        let seed = profile.seed.unwrap_or(0);
        Self {
            obs: Channel::new(profile, obs, seed, dt),
            observed: Latest::default(),
            peer: Channel::new(profile, peer, seed, dt),
            heard: Delivery::default(),
        }
    }

    /// The world's observation of tick `n` arrived: the observation to act on now, if any (a
    /// lost or late one leaves the agent with nothing new, and it does not step).
    pub fn observe(&mut self, n: u64, obs: O) -> Option<O> {
        let fate = self.obs.fate(n + 1, n);
        self.observed.push(&fate, n, obs);
        self.observed.take(n)
    }

    /// Message `seq` (from 1, in the sender's order) from the other agent arrived, sent at tick
    /// `sent`. Call once per message, in order.
    pub fn hear(&mut self, seq: u64, sent: u64, msg: P) {
        let fate = self.peer.fate(seq, sent);
        self.heard.push(&fate, sent, msg);
    }

    /// The next radio message delivered by tick `n`.
    pub fn heard(&mut self, n: u64) -> Option<P> {
        self.heard.pop_due(n).map(|(_, m)| m)
    }
}

/// Which agents act at a tick: those whose observation was delivered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stepping {
    pub uav: bool,
    pub ugv: bool,
}

/// The world's side of the links.
#[derive(Debug, Clone)]
pub struct WorldLinks {
    obs_uav: Channel,
    obs_ugv: Channel,
    seen_uav: Latest<()>,
    seen_ugv: Latest<()>,
    cmd_uav: Channel,
    cmd_ugv: Channel,
    uav_cmds: Latest<UavAction>,
    ugv_cmds: Latest<UgvCommand>,
    uav_cmd_seq: u64,
    ugv_cmd_seq: u64,
    site: Channel,
    status: Channel,
    sites_sent: u64,
    statuses_sent: u64,
    /// This tick's faults in log order: observations, the UAV's command, the UGV's, radio
    /// (whatever order the commands arrived in).
    faults: [Vec<Injected>; 4],
    ordered: Vec<Injected>,
}

impl WorldLinks {
    pub fn new(profile: &FaultProfile, dt: f64) -> Self {
        let seed = profile.seed.unwrap_or(0);
        let ch = |l| Channel::new(profile, l, seed, dt);
        Self {
            obs_uav: ch(Link::WorldToUav),
            obs_ugv: ch(Link::WorldToUgv),
            seen_uav: Latest::default(),
            seen_ugv: Latest::default(),
            cmd_uav: ch(Link::UavToWorld),
            cmd_ugv: ch(Link::UgvToWorld),
            uav_cmds: Latest::default(),
            ugv_cmds: Latest::default(),
            uav_cmd_seq: 0,
            ugv_cmd_seq: 0,
            site: ch(Link::UavToUgv),
            status: ch(Link::UgvToUav),
            sites_sent: 0,
            statuses_sent: 0,
            faults: Default::default(),
            ordered: Vec::new(),
        }
    }

    /// Tick `n`'s observations go out: which agents will act on a new one.
    pub fn send_observations(&mut self, n: u64) -> Stepping {
        let see = |ch: &mut Channel, seen: &mut Latest<()>, faults: &mut Vec<Injected>| {
            let fate = ch.fate(n + 1, n);
            faults.extend(fate.faults());
            seen.push(&fate, n, ());
            seen.take(n).is_some()
        };
        Stepping {
            uav: see(&mut self.obs_uav, &mut self.seen_uav, &mut self.faults[0]),
            ugv: see(&mut self.obs_ugv, &mut self.seen_ugv, &mut self.faults[0]),
        }
    }

    /// The UAV's command decided at tick `sent` arrived.
    pub fn uav_command(&mut self, sent: u64, action: UavAction) {
        self.uav_cmd_seq += 1;
        let fate = self.cmd_uav.fate(self.uav_cmd_seq, sent);
        self.faults[1].extend(fate.faults());
        self.uav_cmds.push(&fate, sent, action);
    }

    /// The UGV's command decided at tick `sent` arrived.
    pub fn ugv_command(&mut self, sent: u64, cmd: UgvCommand) {
        self.ugv_cmd_seq += 1;
        let fate = self.cmd_ugv.fate(self.ugv_cmd_seq, sent);
        self.faults[2].extend(fate.faults());
        self.ugv_cmds.push(&fate, sent, cmd);
    }

    /// The agents report having sent `sites` site updates and `statuses` status messages so
    /// far, the new ones at tick `sent`: their fates at the receivers, for the log.
    pub fn radio_sent(&mut self, sent: u64, sites: u64, statuses: u64) {
        while self.sites_sent < sites {
            self.sites_sent += 1;
            let f = self.site.fate(self.sites_sent, sent);
            self.faults[3].extend(f.faults());
        }
        while self.statuses_sent < statuses {
            self.statuses_sent += 1;
            let f = self.status.fate(self.statuses_sent, sent);
            self.faults[3].extend(f.faults());
        }
    }

    /// A restarted ugv-agent (the one role that can be restarted) counts its status messages
    /// from zero again.
    pub fn ugv_restarted(&mut self) {
        self.statuses_sent = 0;
    }

    /// The commands that take effect at tick `n`, if new ones were delivered (otherwise each
    /// vehicle keeps its last).
    pub fn commands(&mut self, n: u64) -> (Option<UavAction>, Option<UgvCommand>) {
        (self.uav_cmds.take(n), self.ugv_cmds.take(n))
    }

    /// The faults gathered since the last call, in log order.
    pub fn take_faults(&mut self) -> &[Injected] {
        self.ordered.clear();
        for f in &mut self.faults {
            self.ordered.append(f);
        }
        &self.ordered
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_and_agent_agree_on_what_is_delivered() {
        let profile = FaultProfile {
            links: Link::ALL.to_vec(),
            delay_max: 0.2,
            drop: 0.3,
            burst: Some(2),
            duplicate: 0.2,
            seed: Some(9),
            ..FaultProfile::default()
        };
        let mut world = WorldLinks::new(&profile, 0.05);
        let mut uav: AgentLinks<u64, u64> =
            AgentLinks::new(&profile, 0.05, Link::WorldToUav, Link::UgvToUav);
        let mut dropped = 0;
        for n in 0..2000 {
            let s = world.send_observations(n);
            let got = uav.observe(n, n);
            assert_eq!(s.uav, got.is_some(), "tick {n}");
            dropped += (!s.uav) as u32;
            if let Some(m) = got {
                assert!(m <= n);
            }
        }
        assert!(dropped > 100, "faults were injected: {dropped}");
        assert!(!world.take_faults().is_empty());
    }
}
