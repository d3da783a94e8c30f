//! The three roles of a mission. Every frame names its sender's role, every process holds one,
//! and the world's driver is told which role a command or a loss is about.

use serde::{Deserialize, Serialize};

/// Who sent a frame, or which process something is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    World,
    Uav,
    Ugv,
}

impl Role {
    pub const ALL: [Role; 3] = [Role::World, Role::Uav, Role::Ugv];

    pub fn as_str(self) -> &'static str {
        match self {
            Role::World => "world",
            Role::Uav => "uav",
            Role::Ugv => "ugv",
        }
    }

    /// The process name users see (`world-sim`, `uav-agent`, `ugv-agent`).
    pub fn process_name(self) -> &'static str {
        match self {
            Role::World => "world-sim",
            Role::Uav => "uav-agent",
            Role::Ugv => "ugv-agent",
        }
    }

    /// A stable index 0..3, for per-role tables.
    pub fn index(self) -> usize {
        self as usize
    }
}
