//! Every Zenoh key expression tether uses, in one place, all under `tether/<mission>/`.
//! docs/protocol.md lists them. Mission ids are checked so that one can never widen a key
//! into another mission's (no `/`, wildcards or Zenoh's reserved characters).

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("mission id {0:?} is not valid: use 1-64 characters from A-Z, a-z, 0-9, '-' and '_'")]
pub struct BadMissionId(pub String);

/// The keys of one mission.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    root: String,
}

impl Keys {
    pub fn new(mission: &str) -> Result<Self, BadMissionId> {
        let ok = (1..=64).contains(&mission.len())
            && mission
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !ok {
            return Err(BadMissionId(mission.to_string()));
        }
        Ok(Self {
            root: format!("tether/{mission}"),
        })
    }

    /// Everything of this mission (for a subscriber that wants it all).
    pub fn all(&self) -> String {
        format!("{}/**", self.root)
    }
    /// world -> agents: the public mission spec (also served to late joiners).
    pub fn spec(&self) -> String {
        format!("{}/world/spec", self.root)
    }
    /// world -> UAV: the observation of each tick.
    pub fn uav_observation(&self) -> String {
        format!("{}/world/obs/uav", self.root)
    }
    /// world -> UGV: the observation of each tick.
    pub fn ugv_observation(&self) -> String {
        format!("{}/world/obs/ugv", self.root)
    }
    /// UAV -> world: commands (with the planner's events).
    pub fn uav_command(&self) -> String {
        format!("{}/uav/cmd", self.root)
    }
    /// UGV -> world: commands.
    pub fn ugv_command(&self) -> String {
        format!("{}/ugv/cmd", self.root)
    }
    /// UAV -> UGV: refuel sites.
    pub fn site(&self) -> String {
        format!("{}/uav/site", self.root)
    }
    /// UGV -> UAV: status.
    pub fn ugv_status(&self) -> String {
        format!("{}/ugv/status", self.root)
    }
    /// world -> anyone: the event-log lines as JSON.
    pub fn telemetry(&self) -> String {
        format!("{}/telemetry/events", self.root)
    }
    /// world -> agents: the end of the mission.
    pub fn end(&self) -> String {
        format!("{}/world/end", self.root)
    }
    /// agent -> world: the end received.
    pub fn ack(&self, role: crate::Role) -> String {
        format!("{}/{}/ack", self.root, role.as_str())
    }
    /// agent -> world: the agent refuses the mission spec, and why.
    pub fn refusal(&self, role: crate::Role) -> String {
        format!("{}/{}/refusal", self.root, role.as_str())
    }
    /// agent -> world, until the spec arrives: a process asks for its role.
    pub fn join(&self, role: crate::Role) -> String {
        format!("{}/{}/join", self.root, role.as_str())
    }
    /// world -> agents: a role asked for is held by another process.
    pub fn taken(&self) -> String {
        format!("{}/world/taken", self.root)
    }
    /// All liveliness tokens of this mission.
    pub fn alive_all(&self) -> String {
        format!("{}/alive/*/*", self.root)
    }
    /// Benchmark: the pinger's pings.
    pub fn bench_ping(&self) -> String {
        format!("{}/bench/ping", self.root)
    }
    /// Benchmark: the ponger's replies.
    pub fn bench_pong(&self) -> String {
        format!("{}/bench/pong", self.root)
    }
    /// world -> the agent holding `role`: its observation of each tick.
    pub fn observation(&self, role: crate::Role) -> String {
        match role {
            crate::Role::Ugv => self.ugv_observation(),
            _ => self.uav_observation(),
        }
    }
    /// The agent holding `role` -> world: its command of each tick.
    pub fn command(&self, role: crate::Role) -> String {
        match role {
            crate::Role::Ugv => self.ugv_command(),
            _ => self.uav_command(),
        }
    }
    /// The radio messages the agent holding `role` sends the other one: sites from the UAV,
    /// status from the UGV.
    pub fn radio(&self, role: crate::Role) -> String {
        match role {
            crate::Role::Ugv => self.ugv_status(),
            _ => self.site(),
        }
    }
    /// Liveliness token of one process claiming `role`: the instance number tells two
    /// claimants of the same role apart (docs/protocol.md).
    pub fn alive(&self, role: crate::Role, instance: u64) -> String {
        format!("{}/alive/{}/{instance:016x}", self.root, role.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Role;

    #[test]
    fn keys_live_under_the_mission() {
        let k = Keys::new("run-7").unwrap();
        for key in [
            k.spec(),
            k.uav_observation(),
            k.ugv_observation(),
            k.uav_command(),
            k.ugv_command(),
            k.site(),
            k.ugv_status(),
            k.telemetry(),
            k.alive(Role::Ugv, 7),
        ] {
            assert!(key.starts_with("tether/run-7/"), "{key}");
        }
        assert_eq!(k.all(), "tether/run-7/**");
    }

    #[test]
    fn mission_ids_cannot_escape_their_subtree() {
        for bad in [
            "",
            "a/b",
            "*",
            "**",
            "a$b",
            "x?y",
            "a#b",
            "é",
            &"x".repeat(65),
        ] {
            assert!(Keys::new(bad).is_err(), "{bad:?}");
        }
        assert!(Keys::new("Mission_01-a").is_ok());
    }
}
