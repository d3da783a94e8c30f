//! world-sim: the authoritative world of a tether mission.
//!
//! It owns what only the world may know: the scenario as written, the hidden processing costs
//! drawn from it, the clock, the vehicles' physical state and fuel, and the judging of the
//! mission. [`World`] is a sans-IO state machine: each tick it hands out observations, takes the
//! agents' commands, advances physics by one fixed `dt`, and emits log events to an
//! [`EventSink`]. It never reads a clock, a file or a socket.
//!
//! Modules keep the jobs apart: `clock` (tick arithmetic), `physics` (kinematics and fuel),
//! `targets` (hidden costs and processing progress), `judge` (when a mission is over, and how),
//! `sink` (where events go), `stats` (the summary's counters), `world` (one tick's order of
//! business), `robot` (an external UGV's odometry, held to the UGV's limits).

mod clock;
mod driver;
#[cfg(feature = "net")]
pub mod fault_args;
mod judge;
#[cfg(feature = "net")]
pub mod limit_args;
#[cfg(feature = "net")]
mod mission_clock;
mod physics;
#[cfg(feature = "net")]
pub mod policy_args;
mod rng;
mod robot;
#[cfg(feature = "net")]
mod robot_io;
mod scenario;
#[cfg(feature = "net")]
pub mod shell;
mod sink;
mod stats;
mod targets;
mod world;

pub use clock::Clock;
pub use driver::{WorldDriver, WorldOut};
#[cfg(feature = "net")]
pub use fault_args::FaultArgs;
pub use judge::Verdict;
#[cfg(feature = "net")]
pub use limit_args::LimitArgs;
#[cfg(feature = "net")]
pub use policy_args::PolicyArgs;
pub use protocol::MissionStatus;
pub use rng::{Stream, stream_rng, unit_f64};
pub use robot::{ExternalUgv, Judged, OdometryCounts, UgvFault};
pub use scenario::{Area, OnAbandon, ProcessingModel, Scenario, ScenarioError, SimParams};
pub use sink::{EventSink, JsonlSink, NullSink, VecSink};
pub use stats::{RejectedBy, Summary, SummaryLine};
pub use world::World;
