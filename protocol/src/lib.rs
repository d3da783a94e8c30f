//! protocol: what crosses between tether's processes, the event-log schema, and the agent side
//! of every tick.
//!
//! `messages` are the typed messages of one tick: the world's observations to each agent, the
//! agents' commands back, and the UAV <-> UGV radio traffic (refuel sites one way, status the
//! other); `wire` wraps them with the lockstep barrier's counts. `events` is the JSON Lines log
//! schema (docs/events.md). `codec` is the one module that turns messages into bytes and
//! validates what comes back (bincode 2; docs/protocol.md), `keys` the one module of key
//! expressions. `faults` and `links` are the fault model and its wiring to a mission's links;
//! `driver` is the agent side of a tick, `peers` who holds each role and `admit` which frames
//! of theirs count, all sans-IO. `ros2` is the ROS 2 side: CDR and the message types tether
//! speaks to ROS 2 tools (docs/ros2.md).
//!
//! With the `net` feature (on by default) it also has the IO half: `bus` (a typed bus over a
//! Zenoh session), `ros2_bus` (the live ROS 2 side, `--ros2`), `shell` (what every process shell
//! shares), `cli` (the role flags) and `loopback` (ports for the processes `tether run` starts). It is
//! the only library crate that knows Zenoh, and only there.

pub mod admit;
pub mod codec;
pub mod driver;
pub mod events;
pub mod faults;
pub mod keys;
pub mod links;
#[cfg(feature = "net")]
pub mod loopback;
pub mod messages;
pub mod peers;
mod role;
pub mod ros2;
pub mod wire;

#[cfg(feature = "net")]
pub mod bus;
#[cfg(feature = "net")]
pub mod cli;
#[cfg(feature = "net")]
pub mod ros2_bus;
#[cfg(feature = "net")]
pub mod shell;
#[cfg(feature = "net")]
pub mod stop;

pub use events::{Event, LogLine, MissionStatus, PlanSegment, UavMode};
pub use messages::{SiteUpdate, UavCommand, UavObservation, UgvCommand, UgvObservation, UgvStatus};
pub use role::Role;

/// The public mission specification world-sim gives the agents: never the hidden costs.
pub use planner_core::MissionParams as MissionSpec;

/// Exit codes every process and `tether` share.
pub mod exit {
    /// The mission completed.
    pub const OK: u8 = 0;
    /// The mission ended partial or failed.
    pub const MISSION: u8 = 1;
    /// Bad usage or input.
    pub const USAGE: u8 = 2;
    /// Infrastructure: a peer lost, Zenoh could not start.
    pub const INFRA: u8 = 3;
}

/// The build's version, stamped into logs and summaries.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// `eprintln!` in one write: the processes of a mission share one stderr, and the standard
/// macro's several writes to the unbuffered stream can splice their lines together.
#[macro_export]
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = std::io::stderr().write_all(format!("{}\n", format_args!($($t)*)).as_bytes());
    }};
}
