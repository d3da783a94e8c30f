//! The mission summary's counters, kept as the world sees events happen.

use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionStatus {
    /// Every serviceable target processed and both vehicles back at the depot.
    Completed,
    /// Back at the depot with targets declared unserviceable.
    Partial,
    /// A crash, a timeout, an abort.
    Failed,
}

impl MissionStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            MissionStatus::Completed => "completed",
            MissionStatus::Partial => "partial",
            MissionStatus::Failed => "failed",
        }
    }
}

/// The summary `tether sim` prints (docs/cli.md lists the keys). `wall_ms` and `version` are
/// added by the caller: the world has no clock.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub status: MissionStatus,
    pub reason: String,
    pub targets: usize,
    pub processed: usize,
    pub unserviceable: usize,
    /// m
    pub uav_distance: f64,
    /// m
    pub ugv_distance: f64,
    /// s
    pub mission_time: f64,
    /// Landings on the UGV to refuel (the final landing at the depot not counted).
    pub rendezvous: u64,
    /// Refuel-site messages the UAV published.
    pub site_updates: u64,
    /// Backtracking episodes: a maximal run of ticks in which the site moves back counts once.
    pub backtracks: u64,
    pub deferred: u64,
    pub abandoned: u64,
    /// fuel units, the lowest the UAV's tank went.
    pub min_fuel: f64,
    pub fuel_depletions: u64,
    pub ticks: u64,
    /// Commands the world had to clamp or ignore (an agent asked for the impossible).
    pub rejected_commands: u64,
    /// Faults the fault model injected into messages (docs/faults.md).
    pub faults_injected: u64,
}

impl Summary {
    /// A mission the UAV refused to start (Phase 1 found no plan): failed, nothing flown.
    pub fn unplannable(targets: usize, why: String) -> Summary {
        Summary {
            status: MissionStatus::Failed,
            reason: format!("no plan: {why}"),
            targets,
            processed: 0,
            unserviceable: 0,
            uav_distance: 0.0,
            ugv_distance: 0.0,
            mission_time: 0.0,
            rendezvous: 0,
            site_updates: 0,
            backtracks: 0,
            deferred: 0,
            abandoned: 0,
            min_fuel: 0.0,
            fuel_depletions: 0,
            ticks: 0,
            rejected_commands: 0,
            faults_injected: 0,
        }
    }
}

#[derive(Debug, Clone, Default)]
pub struct Counters {
    pub uav_distance: f64,
    pub ugv_distance: f64,
    pub rendezvous: u64,
    pub site_updates: u64,
    pub backtracks: u64,
    pub last_backtrack_tick: Option<u64>,
    pub deferred: u64,
    pub abandoned: u64,
    pub min_fuel: f64,
    pub fuel_depletions: u64,
    pub rejected_commands: u64,
    pub faults_injected: u64,
}

impl Counters {
    /// A backtracking site update at `tick`; consecutive ticks form one episode.
    pub fn backtrack(&mut self, tick: u64) {
        if self.last_backtrack_tick.is_none_or(|t| t + 1 != tick) {
            self.backtracks += 1;
        }
        self.last_backtrack_tick = Some(tick);
    }
}

/// The summary object (docs/cli.md lists every key).
/// `rejected`: frames dropped off the network, by reason (all zero in-process).
pub fn summary_json(
    s: &Summary,
    wall_ms: f64,
    rejected: protocol::codec::RejectCounts,
) -> serde_json::Value {
    let mut v = serde_json::to_value(s).expect("a summary serializes");
    let map = v.as_object_mut().expect("an object");
    map.insert(
        "wall_ms".into(),
        serde_json::json!((wall_ms * 1000.0).round() / 1000.0),
    );
    map.insert("version".into(), serde_json::json!(protocol::VERSION));
    map.insert(
        "rejected".into(),
        serde_json::to_value(rejected).expect("counts serialize"),
    );
    v
}
