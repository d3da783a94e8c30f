//! The lockstep messages the processes exchange around the per-tick types of `messages`.
//!
//! The barrier that makes a distributed run equal the in-process one: every agent command says
//! how many radio messages that agent has published so far (`sent`); the world forwards the
//! count to the other agent in its next observation (`peer_expected`); an agent does not step a
//! tick before it holds that many, and applies only those stamped with an earlier tick — exactly
//! the messages the in-process engine would have delivered.

use crate::messages::{UavCommand, UavObservation, UgvCommand, UgvObservation};
use planner_core::MissionParams;
use serde::{Deserialize, Serialize};

/// How the world advances time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "net", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// A tick waits for both agents' commands: deterministic, as fast as the network allows.
    Lockstep,
    /// Ticks follow the wall clock times a real-time factor; late commands are waited for only
    /// once a tank has flown the late ticks its raised reserve pays for.
    Realtime,
}

impl Mode {
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        }
    }
}

/// world -> agents, first: what the agents may know, and what they must agree on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpecMsg {
    pub spec: MissionParams,
    /// s per tick.
    pub dt: f64,
    /// Seeds the UAV's Phase 1 (the hidden costs never leave the world).
    pub seed: u64,
    /// Hash of the public spec, so both agents can tell they plan the same mission.
    pub spec_hash: u64,
    /// The world's build version; agents of another build refuse to fly.
    pub version: String,
    pub mode: Mode,
    /// The fault model every receiver applies (its seed resolved).
    pub faults: crate::faults::FaultProfile,
    /// The processes the world bound to the agents' roles (their instances; 0 in-process): an
    /// agent flies only a spec that names it, and takes radio only from the peer it names.
    pub agents: Agents,
}

/// The instance of the process holding each agent role.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Agents {
    pub uav: u64,
    pub ugv: u64,
}

impl Agents {
    /// The instance named for `role` (`None` for the world, which the header names).
    pub fn get(&self, role: crate::Role) -> Option<u64> {
        match role {
            crate::Role::Uav => Some(self.uav),
            crate::Role::Ugv => Some(self.ugv),
            crate::Role::World => None,
        }
    }
}

/// agent -> world, until the spec arrives: this process (the header's instance) asks for its
/// role. Re-sent, so one lost on the way, or sent before the world listened, costs nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Join;

/// world -> agents: the role `role` is held by another process, so the one with `instance`
/// must not start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Taken {
    pub role: crate::Role,
    pub instance: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ToUav {
    pub obs: UavObservation,
    /// UGV status messages published before this tick.
    pub peer_expected: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ToUgv {
    pub obs: UgvObservation,
    /// Site updates the UAV published before this tick.
    pub peer_expected: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FromUav {
    pub command: UavCommand,
    /// Site updates published so far, this tick's included.
    pub sent: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FromUgv {
    pub command: UgvCommand,
    /// Status messages published so far, this tick's included.
    pub sent: u64,
}

/// world -> agents: the mission is over; the exit code each process should end with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct End {
    pub status: String,
    pub exit_code: u8,
}

/// agent -> world: the end was received (so the world may close its session), with the frames
/// this agent rejected, for the summary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ack {
    pub rejected: crate::codec::RejectCounts,
}

/// agent -> world: this agent will not fly the mission the spec describes (it exits 2), and
/// why, naming the setting that differs and both values; the world ends the mission with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refusal {
    pub reason: String,
}

/// A stable 64-bit FNV-1a hash of the spec's encoding: the same spec hashes the same in every
/// process of the same build.
pub fn spec_hash(spec: &MissionParams) -> u64 {
    let bytes =
        bincode::serde::encode_to_vec(spec, bincode::config::standard()).expect("a spec encodes");
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}
