//! The event log: one JSON object per line with `t` (sim seconds) and `kind`
//! (docs/events.md documents every field). The same schema is what `tether check` reads, so it
//! must stay readable from the log alone: no field refers to state kept elsewhere.

use crate::faults::{FaultKind, Link};
use planner_core::AbandonRule;
use planner_core::online::SiteReason;
use serde::{Deserialize, Serialize};

/// One line of the log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogLine {
    /// s since the mission started.
    pub t: f64,
    #[serde(flatten)]
    pub event: Event,
}

/// The UAV's physical mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UavMode {
    /// Airborne, flying or hovering.
    Flying,
    /// Airborne and processing a target.
    Processing,
    /// Landed on the UGV (or the depot at the end), burning nothing.
    Landed,
}

/// How a mission ended (`mission_end`'s `status`, the summary's `status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionStatus {
    /// Every serviceable target processed and both vehicles back at the depot.
    Completed,
    /// Back at the depot with targets declared unserviceable.
    Partial,
    /// A crash, a timeout, an abort, a lost process.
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

/// A segment as logged in `plan` events.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanSegment {
    /// 1-based segment number.
    pub segment: u32,
    pub start: [f64; 2],
    pub end: [f64; 2],
    pub targets: Vec<usize>,
}

/// UAV parameters as logged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UavSpecLog {
    pub speed: f64,
    pub fuel_capacity: f64,
    pub fuel_per_metre: f64,
    pub reserve: f64,
    pub refuel_time: f64,
}

/// UGV parameters as logged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UgvSpecLog {
    pub speed: f64,
    pub turn_rate: f64,
    pub heading: f64,
    /// m/s², `ugv.accel` when declared.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel: Option<f64>,
    /// m, `ugv.pose_noise` when declared.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose_noise: Option<f64>,
    /// s, `ugv.lag` when declared.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lag: Option<f64>,
}

// `mission_start` is one line per log, so its size costs nothing where it matters (the
// per-tick lines are small); boxing its fields would only complicate every reader.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    MissionStart {
        version: String,
        scenario: String,
        seed: u64,
        dt: f64,
        max_time: f64,
        depot: [f64; 2],
        targets: Vec<[f64; 2]>,
        /// Boxed: this line is written once, and every other event is as small as the largest.
        uav: Box<UavSpecLog>,
        ugv: UgvSpecLog,
        rendezvous_radius: f64,
        on_abandon: AbandonRule,
        /// s, the radio's declared bound (`comms.max_delay`).
        #[serde(default)]
        max_delay: f64,
        /// s between re-sends of unacknowledged sites.
        #[serde(default = "default_resend")]
        resend_period: f64,
        /// The injected faults' profile, when there is one.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        faults: Option<Box<crate::faults::FaultProfile>>,
        /// The UAV's planning policy (docs/policies.md); logs from before policies say none.
        #[serde(default)]
        policy: planner_core::Policy,
        /// Fuel units: the declared prior on a target's processing cost, if any.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        expected_cost: Option<f64>,
        /// Fuel units Phase 1 sets aside per target under `reserve`, if declared.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reserve_per_target: Option<f64>,
        /// `tether`'s cut margin, if declared.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tether_margin: Option<f64>,
        /// `tether`'s budget multiple for moving the site on, if declared.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tether_extend: Option<f64>,
        /// `tether`'s budget multiple for moving the site back early, if declared.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tether_shorten: Option<f64>,
        /// s: `tether`'s patience for the UGV when the site moves on, if declared.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tether_patience: Option<f64>,
        /// s: the gain `tether`'s look ahead needs to move the site on less far, if declared.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tether_lookahead: Option<f64>,
        /// Observed targets `tether` counts its declared prior as, if declared.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tether_prior_weight: Option<f64>,
        /// Abandonments `tether` retries inside an ordinary segment, if declared.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tether_inline_retries: Option<f64>,
        /// Targets `tether` must see finish before the largest seen caps its budget, if declared.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tether_bound_after: Option<f64>,
        /// The UGV is a robot outside tether (`--ugv external`): its poses are its odometry.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        external_ugv: bool,
    },
    Plan {
        segments: Vec<PlanSegment>,
    },
    Uav {
        x: f64,
        y: f64,
        fuel: f64,
        mode: UavMode,
    },
    Ugv {
        x: f64,
        y: f64,
        heading: f64,
        /// m/s, an external UGV's forward speed by its own odometry (`--ugv external` only):
        /// what the world's lag failsafe and `tether check` count it as moving at.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        speed: Option<f64>,
    },
    ProcessingStart {
        target: usize,
    },
    ProcessingDone {
        target: usize,
        cost: f64,
    },
    ProcessingAbandoned {
        target: usize,
    },
    ProcessingSkipped {
        target: usize,
    },
    SiteUpdate {
        segment: u32,
        x: f64,
        y: f64,
        reason: SiteReason,
    },
    TargetDeferred {
        target: usize,
        from_segment: u32,
        to_segment: u32,
    },
    TargetUnserviceable {
        target: usize,
        attempts: u32,
    },
    RefuelStart {
        x: f64,
        y: f64,
    },
    RefuelDone,
    /// A fault the fault model injected into message `seq` on `link` (docs/faults.md).
    Fault {
        fault: FaultKind,
        link: Link,
        seq: u64,
        /// s the message (or its copy) arrives later than it would have.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        delay: Option<f64>,
    },
    /// Real time: the world landed the UAV where it was because the process holding `role` fell
    /// silent, or a tick held for its command (the tank's late ticks spent, or the tank about
    /// to run dry) waited in vain; the mission ends failed.
    Failsafe {
        role: crate::Role,
        reason: String,
    },
    /// `--ugv external`: the robot's odometry broke the contract (docs/ros2.md): it fell
    /// silent, or moved beyond the UGV's declared limits. `silent` and `teleport` end the
    /// mission (a `failsafe` line follows); `too_fast` is reported once per episode.
    UgvFault {
        fault: UgvFaultKind,
        detail: String,
    },
    MissionEnd {
        status: MissionStatus,
        reason: String,
        costs: Vec<f64>,
    },
}

/// How an external UGV's odometry broke the contract.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UgvFaultKind {
    /// No odometry for a tick within the radio's bound.
    Silent,
    /// Moved or turned beyond the declared limits, by less than the rendezvous radius.
    TooFast,
    /// Moved beyond the declared limits by more than the rendezvous radius: its pose cannot be
    /// trusted for judging a landing.
    Teleport,
    /// Stamped so far from the mission clock that no pose can be had for a tick (another
    /// clock: `--clock` names the robot's).
    Offset,
    /// Fallen so far behind its commands that it can no longer reach the site before the UAV's
    /// fuel above its reserve runs out.
    Lag,
}

impl UgvFaultKind {
    /// Whether the mission can no longer be judged safe.
    pub fn fatal(self) -> bool {
        !matches!(self, UgvFaultKind::TooFast)
    }

    pub fn as_str(self) -> &'static str {
        match self {
            UgvFaultKind::Silent => "silent",
            UgvFaultKind::TooFast => "too_fast",
            UgvFaultKind::Teleport => "teleport",
            UgvFaultKind::Offset => "offset",
            UgvFaultKind::Lag => "lag",
        }
    }
}

fn default_resend() -> f64 {
    planner_core::DEFAULT_RESEND_PERIOD
}

impl From<crate::faults::Injected> for Event {
    fn from(i: crate::faults::Injected) -> Self {
        Event::Fault {
            fault: i.kind,
            link: i.link,
            seq: i.seq,
            delay: i.delay,
        }
    }
}

impl Event {
    /// The `kind` string of this event, as it appears in the log.
    pub fn kind(&self) -> &'static str {
        match self {
            Event::MissionStart { .. } => "mission_start",
            Event::Plan { .. } => "plan",
            Event::Uav { .. } => "uav",
            Event::Ugv { .. } => "ugv",
            Event::ProcessingStart { .. } => "processing_start",
            Event::ProcessingDone { .. } => "processing_done",
            Event::ProcessingAbandoned { .. } => "processing_abandoned",
            Event::ProcessingSkipped { .. } => "processing_skipped",
            Event::SiteUpdate { .. } => "site_update",
            Event::TargetDeferred { .. } => "target_deferred",
            Event::TargetUnserviceable { .. } => "target_unserviceable",
            Event::RefuelStart { .. } => "refuel_start",
            Event::RefuelDone => "refuel_done",
            Event::Fault { .. } => "fault",
            Event::Failsafe { .. } => "failsafe",
            Event::UgvFault { .. } => "ugv_fault",
            Event::MissionEnd { .. } => "mission_end",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_flat_objects_with_t_and_kind() {
        let line = LogLine {
            t: 1.5,
            event: Event::Uav {
                x: 1.0,
                y: 2.0,
                fuel: 3.0,
                mode: UavMode::Processing,
            },
        };
        let s = serde_json::to_string(&line).unwrap();
        assert_eq!(
            s,
            r#"{"t":1.5,"kind":"uav","x":1.0,"y":2.0,"fuel":3.0,"mode":"processing"}"#
        );
        let back: LogLine = serde_json::from_str(&s).unwrap();
        assert_eq!(back, line);
        let done = serde_json::to_string(&LogLine {
            t: 0.0,
            event: Event::RefuelDone,
        })
        .unwrap();
        assert_eq!(done, r#"{"t":0.0,"kind":"refuel_done"}"#);
        assert_eq!(Event::RefuelDone.kind(), "refuel_done");
    }
}
