//! The mission summary's counters, kept as the world sees events happen.

use protocol::MissionStatus;
use protocol::codec::RejectCounts;
use protocol::wire::Mode;
use serde::Serialize;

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
    /// `target_deferred` events: a target deferred three times counts three times.
    pub deferred: u64,
    /// Distinct targets deferred at least once.
    pub deferred_targets: u64,
    pub abandoned: u64,
    /// Case 4 at arrival: attempts ended before their first tick (`processing_skipped`).
    pub skipped: u64,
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
            deferred_targets: 0,
            abandoned: 0,
            skipped: 0,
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
    /// Targets deferred at least once (bounded by the target count).
    pub deferred_set: std::collections::BTreeSet<usize>,
    pub abandoned: u64,
    pub skipped: u64,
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

/// The summary line every mission command prints last (docs/cli.md lists every key): the
/// world's summary, then what only the caller knows (the wall clock, the frames rejected off
/// the network), then what only a process run has.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryLine {
    #[serde(flatten)]
    pub summary: Summary,
    /// ms of wall time, to the microsecond.
    pub wall_ms: f64,
    pub version: &'static str,
    /// Frames dropped off the network, by reason (all zero in-process).
    pub rejected: RejectCounts,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rejected_by: Option<RejectedBy>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mode: Option<Mode>,
    /// Sim seconds per wall second.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rtf: Option<f64>,
    /// `--ugv external`: the robot's odometry samples, by fate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub odometry: Option<crate::robot::OdometryCounts>,
    /// Real time on a ROS 2 graph (`--ros2`, `--ugv external`): whose clock it ran on
    /// (`tether`, `external`, `system`); `rtf` is the rate that clock implied.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub clock: Option<&'static str>,
}

/// Rejected frames per process (an agent that never acknowledged the end reports none).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RejectedBy {
    pub world: RejectCounts,
    pub uav: Option<RejectCounts>,
    pub ugv: Option<RejectCounts>,
}

impl SummaryLine {
    /// The line of an in-process mission: `rejected` all zero, nothing process-specific.
    pub fn new(summary: Summary, wall_ms: f64) -> Self {
        Self {
            summary,
            wall_ms: (wall_ms * 1000.0).round() / 1000.0,
            version: protocol::VERSION,
            rejected: RejectCounts::default(),
            rejected_by: None,
            mode: None,
            rtf: None,
            odometry: None,
            clock: None,
        }
    }
}

impl std::fmt::Display for SummaryLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = serde_json::to_string(self).map_err(|_| std::fmt::Error)?;
        f.write_str(&s)
    }
}
