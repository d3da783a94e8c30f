//! The agent side of a tick, once for every engine: what an agent does with its observation and
//! the other agent's radio messages, and what it sends back. The in-process engine and the agent
//! process shells both feed an [`AgentDriver`] and forward what it returns; neither knows the
//! tick order, the fault model or the lockstep barrier (docs/protocol.md).
//!
//! Lockstep barrier: each observation carries how many radio messages the other agent had sent
//! before this tick (`peer_expected`); the driver does not step until it has heard that many,
//! and then applies only those the fault model delivers by this tick — exactly the messages the
//! in-process engine delivers. In real time it steps on whatever has arrived.

use crate::faults::{FaultProfile, Link};
use crate::links::AgentLinks;
use crate::role::Role;
use crate::wire::{Mode, SpecMsg};

/// A vehicle's decision-making as the driver sees it: a sans-IO state machine with typed
/// messages in and out.
pub trait Agent: Sized {
    /// The world's per-tick message to this agent.
    type Obs: Clone;
    /// What the other agent sends this one.
    type PeerIn: Clone;
    /// What this agent sends the other one.
    type PeerOut;
    /// The command sent back to the world.
    type Cmd;
    const ROLE: Role;
    const PEER: Role;
    /// The fault model's links into this agent: the world's, and the other agent's.
    const OBS_LINK: Link;
    const PEER_LINK: Link;
    /// Builds the state machine from the world's spec (an error refuses to fly: exit 2).
    fn from_spec(spec: &SpecMsg) -> Result<Self, String>;
    fn tick(obs: &Self::Obs) -> u64;
    /// Radio messages the other agent had sent before this observation's tick.
    fn peer_expected(obs: &Self::Obs) -> u64;
    fn handle_peer(&mut self, m: Self::PeerIn);
    /// One tick: returns the message for the other agent, if any.
    fn step(&mut self, obs: &Self::Obs) -> Option<Self::PeerOut>;
    /// The command of the last step, reporting `sent` radio messages so far.
    fn command(&self, sent: u64) -> Self::Cmd;
}

/// What one step produced: the radio message (with its sequence number, from 1) and the command.
pub struct AgentStep<A: Agent> {
    pub tick: u64,
    pub radio: Option<(u64, A::PeerOut)>,
    pub command: A::Cmd,
}

/// One agent's side of every tick.
pub struct AgentDriver<A: Agent> {
    agent: A,
    mode: Mode,
    links: AgentLinks<A::Obs, A::PeerIn>,
    /// Radio messages heard from the other agent (before faults).
    received: u64,
    /// Radio messages this agent has sent.
    sent: u64,
    /// The observation delivered and not yet acted on: (tick, observation).
    pending: Option<(u64, A::Obs)>,
}

impl<A: Agent> AgentDriver<A> {
    pub fn new(agent: A, faults: &FaultProfile, dt: f64, mode: Mode) -> Self {
        Self {
            agent,
            mode,
            links: AgentLinks::new(faults, dt, A::OBS_LINK, A::PEER_LINK),
            received: 0,
            sent: 0,
            pending: None,
        }
    }

    /// The state machine it drives.
    pub fn agent(&self) -> &A {
        &self.agent
    }

    /// The world's observation arrived. The fault model may lose or delay it: then there is
    /// nothing new to act on, and the agent sends nothing this tick (the world knows).
    pub fn observation(&mut self, obs: A::Obs) {
        let n = A::tick(&obs);
        if let Some(o) = self.links.observe(n, obs) {
            self.pending = Some((n, o));
        }
    }

    /// Radio message `seq` (from 1, in the sender's order) arrived, sent at tick `sent`.
    pub fn peer_message(&mut self, seq: u64, sent: u64, msg: A::PeerIn) {
        self.received += 1;
        self.links.hear(seq, sent, msg);
    }

    /// Steps the agent once its observation is in and, in lockstep, the barrier is met.
    pub fn poll_step(&mut self) -> Option<AgentStep<A>> {
        let (_, obs) = self.pending.as_ref()?;
        if self.mode == Mode::Lockstep && self.received < A::peer_expected(obs) {
            return None;
        }
        let (n, obs) = self.pending.take()?;
        while let Some(m) = self.links.heard(n) {
            self.agent.handle_peer(m);
        }
        let radio = self.agent.step(&obs).map(|m| {
            self.sent += 1;
            (self.sent, m)
        });
        Some(AgentStep {
            tick: n,
            radio,
            command: self.agent.command(self.sent),
        })
    }
}
