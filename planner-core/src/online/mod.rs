//! Phase 2: the paper's online string model (Section II-B), as a sans-IO state machine.
//!
//! Fed each tick with what a real UAV knows — its position and fuel, whether it is landed and
//! refuelled, that a target's processing just finished, and the UGV's (stale) reports — it
//! returns what to do for the next tick and, when the refuel site moves, the new site to send to
//! the UGV. It never sees a processing cost.
//!
//! It keeps the Phase 1 target order and maintains the paper's invariant: during segment P_k the
//! site d_k stays reachable by the UAV (path along P_k within the fuel left) and by the UGV
//! (worst-case time from its last report within the UAV's endurance), both counted in whole ticks
//! one tick ahead (see `ticks`), so the invariant cannot break between two decisions.
//! docs/phase2.md walks through the cases.

mod ticks;
mod ugv_bound;

pub use ticks::{FUEL_MARGIN, SNAP_M, TickModel};
pub use ugv_bound::ugv_worst_time;

use crate::geometry::Pose;
use crate::params::{AbandonRule, MissionParams};
use crate::plan::Plan;
use crate::policy::{CostEstimate, Policy, RECUT_CHANGE, TETHER_MARGIN, cap_budget};
use crate::segment::segment_from;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Failed dedicated attempts (full tank, refuel site at the target, UGV waiting there) after
/// which a target is declared unserviceable under `restart`. Costs are fixed, so a dedicated
/// attempt that ends in abandonment proves the cost exceeds what a tank gives; repeating it
/// could only repeat the outcome.
pub const MAX_DEDICATED_ATTEMPTS: u32 = 1;

/// Ticks beyond a quarter turn that one tank must leave the UGV (see [`check_online`]).
pub const TURN_MARGIN_TICKS: u32 = 20;

/// Whether the online planner can always make progress: after a refuel the UGV may face any
/// way, and the next site must be reachable at worst after a quarter turn, a short hop, and the
/// stale-report slack. Missions that fail this are refused up front instead of aborting later.
/// The radio's declared delay bound counts against the same tank, since a new site may reach the
/// UGV that much later.
pub fn check_online(params: &MissionParams, dt: f64) -> Result<(), crate::segment::PlanError> {
    let quarter_turn = std::f64::consts::FRAC_PI_2 / params.ugv.turn_rate;
    let endurance = params.uav.endurance_s();
    let margin = TURN_MARGIN_TICKS as f64 * dt;
    let max_delay = params.comms.max_delay;
    if quarter_turn + margin + max_delay > endurance {
        return Err(crate::segment::PlanError::TooSlowToTurn {
            quarter_turn,
            endurance,
            ticks: TURN_MARGIN_TICKS,
            margin,
            max_delay,
        });
    }
    Ok(())
}

/// Unacknowledged sites remembered for measuring the link (the oldest are forgotten first).
const MAX_IN_FLIGHT: usize = 1024;

/// m: the UAV counts as at a point this close (the world snaps it onto waypoints).
const AT_POINT_M: f64 = 1e-7;

/// What the UAV does over the next tick.
// Externally tagged (serde's default): the wire codec (bincode) cannot read internally tagged
// enums.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UavAction {
    /// Fly straight toward `to` at full speed (stopping on it).
    Fly { to: Point2<f64> },
    /// Process `target` (the UAV must be on it).
    Process { target: usize },
    /// Land on the UGV as soon as it is within the rendezvous radius; hover until then. Landed,
    /// stay landed.
    Land,
}

/// Why a refuel site was (re)placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SiteReason {
    /// A segment starts with its Phase 1 site.
    Planned,
    /// Case 5: the segment's Phase 1 site was out of reach from where it starts, so it was moved
    /// back along the path.
    Case5,
    /// Cases 2 and 3: processing used up the slack, so the site follows the UAV back.
    Backtrack,
    /// A previously abandoned target is retried with the site on it.
    Retry,
    /// The UGV never acknowledged the current site within the radio's bound: the site goes back
    /// to the last one the UGV acknowledged (docs/faults.md).
    Fallback,
}

impl SiteReason {
    pub fn as_str(self) -> &'static str {
        match self {
            SiteReason::Planned => "planned",
            SiteReason::Case5 => "case5",
            SiteReason::Backtrack => "backtrack",
            SiteReason::Retry => "retry",
            SiteReason::Fallback => "fallback",
        }
    }
}

/// A segment as the planner currently sees it (for the log's `plan` events).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedSegment {
    pub segment: u32,
    pub start: Point2<f64>,
    pub end: Point2<f64>,
    pub targets: Vec<usize>,
}

/// Something the planner decided that the log must show.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlannerEvent {
    /// The segmentation from the current segment on.
    Plan { segments: Vec<PlannedSegment> },
    /// The refuel site of `segment` is now `site`.
    SiteUpdate {
        segment: u32,
        site: Point2<f64>,
        reason: SiteReason,
    },
    /// `target` moved from `from_segment` to the front of `to_segment`.
    TargetDeferred {
        target: usize,
        from_segment: u32,
        to_segment: u32,
    },
    /// `target` is given up after `attempts` abandoned attempts.
    TargetUnserviceable { target: usize, attempts: u32 },
    /// No safe way on exists; the mission cannot continue.
    Abort { reason: String },
}

/// What the UAV knows about itself at a tick (what the world's observation carries: protocol
/// re-exports it as `UavObservation`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UavView {
    pub tick: u64,
    /// m
    pub position: Point2<f64>,
    /// fuel units
    pub fuel: f64,
    pub landed: bool,
    pub refuelled: bool,
    /// Target whose processing finished during the last tick.
    pub processing_done: Option<usize>,
}

/// A UGV status report: the pose it had at `tick`, and the site it was driving to then.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UgvReport {
    pub tick: u64,
    pub pose: Pose,
    /// Sequence number of the latest site it had heard of (0: none): the acknowledgement.
    pub site_seq: u64,
    /// m, that site, if any.
    pub goal: Option<Point2<f64>>,
}

/// A refuel site to send to the UGV.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiteMessage {
    pub seq: u64,
    pub site: Point2<f64>,
}

/// The planner's answer for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    pub action: UavAction,
    pub new_site: Option<SiteMessage>,
}

/// The online planner of the paper (the `paper` policy), with the variations of the other
/// policies (`crate::policy`): `offline` never replans, `tether` re-cuts the remaining tour at a
/// take-off once the plan ahead is stale, with the processing costs it expects.
#[derive(Debug, Clone)]
pub struct OnlinePlanner {
    params: MissionParams,
    policy: Policy,
    /// `tether`: what a target is expected to cost, from the prior and the costs seen.
    estimate: CostEstimate,
    /// Ticks spent processing each target in its current attempt (restart) or in all (resume).
    processing_ticks: Vec<u32>,
    /// `tether`: the estimate the current plan was cut with.
    cut_estimate: f64,
    /// The site moved off the plan since the last take-off (so the plan ahead is stale).
    deviated: bool,
    ticks: TickModel,
    phase1: Plan,
    /// Target -> its position in the Phase 1 order.
    tour_pos: Vec<usize>,
    /// Targets in Phase 1 segments 0..=p, for each p.
    plan_counts: Vec<usize>,
    /// The Phase 1 segment whose end is the next segment's planned site.
    next_plan: usize,
    /// Targets not yet processed or given up, in tour order.
    remaining: VecDeque<usize>,
    /// How many of `remaining` (from the front) the current segment holds.
    after: usize,
    /// `prefix[a]`: flight ticks from remaining[0] to remaining[a - 1] (a >= 1).
    prefix: Vec<i64>,
    site: Point2<f64>,
    site_seq: u64,
    segment: u32,
    abandoned: Vec<u32>,
    dedicated_failures: Vec<u32>,
    /// The current attempt on remaining[0] is a dedicated one.
    dedicated: bool,
    /// The current segment has been started for this landing.
    segment_open: bool,
    /// The last view said landed.
    was_landed: bool,
    ugv: UgvReport,
    finished: bool,
    /// The tick being decided.
    now: u64,
    /// The worst delays seen so far, ticks beyond the nominal one: of a site until the UGV
    /// reported it (upper bound), and of a report until it was read. Never below the ticks
    /// covering the radio's `max_delay`, so within the bound they change nothing; beyond it the planner plans
    /// with what the link has shown it can do.
    site_ticks: i64,
    status_ticks: i64,
    /// Published sites not yet acknowledged: (sequence number, tick published).
    in_flight: VecDeque<(u64, u64)>,
    /// The held report arrived since the last decision.
    report_fresh: bool,
    /// Ticks between re-sends of an unacknowledged site.
    resend_ticks: i64,
    /// The latest site the UGV has acknowledged (by the latest report), and its number.
    acked_seq: u64,
    acked_site: Point2<f64>,
    /// Since when the current site has been waiting for its acknowledgement.
    unacked_since: Option<u64>,
}

impl OnlinePlanner {
    /// Starts from a Phase 1 plan. The UAV is landed at the depot with a full tank.
    pub fn new(params: MissionParams, phase1: Plan, dt: f64) -> Self {
        let n = params.targets.len();
        let mut tour_pos = vec![usize::MAX; n];
        let mut plan_counts = Vec::with_capacity(phase1.segments.len());
        index_plan(&phase1, &mut tour_pos, &mut plan_counts);
        let ticks = TickModel::new(&params.uav, dt);
        let ugv = UgvReport {
            tick: 0,
            pose: Pose::new(params.depot, params.ugv.heading),
            site_seq: 0,
            goal: None,
        };
        let comms_ticks = ticks.covering(params.comms.max_delay);
        let resend_ticks = ticks.covering(params.comms.resend_period).max(1);
        Self {
            policy: params.planner.policy,
            estimate: CostEstimate::new(params.planner.expected_cost),
            processing_ticks: vec![0; n],
            cut_estimate: params.planner.expected_cost.unwrap_or(0.0),
            deviated: false,
            now: 0,
            site_ticks: comms_ticks,
            status_ticks: comms_ticks,
            in_flight: VecDeque::new(),
            report_fresh: false,
            resend_ticks,
            acked_seq: 0,
            acked_site: params.depot,
            unacked_since: None,
            remaining: phase1.order.iter().copied().collect(),
            site: params.depot,
            abandoned: vec![0; n],
            dedicated_failures: vec![0; n],
            params,
            ticks,
            phase1,
            tour_pos,
            plan_counts,
            next_plan: 0,
            after: 0,
            prefix: vec![0, 0],
            site_seq: 0,
            segment: 0,
            dedicated: false,
            segment_open: false,
            was_landed: false,
            ugv,
            finished: false,
        }
    }

    /// A UGV status arrived. Older reports than the one held are ignored; the latest one says
    /// which site the UGV has acknowledged (a restarted UGV may know none again).
    pub fn observe_ugv(&mut self, report: UgvReport) {
        if report.tick < self.ugv.tick {
            return;
        }
        self.ugv = report;
        self.report_fresh = true;
        while let Some(&(seq, published)) = self.in_flight.front() {
            if seq > report.site_seq {
                break;
            }
            self.in_flight.pop_front();
            let heard = report.tick as i64 - published as i64 - 1;
            self.site_ticks = self.site_ticks.max(heard);
        }
        self.acked_seq = report.site_seq;
        self.acked_site = report.goal.unwrap_or(report.pose.position);
        if self.acked() {
            self.unacked_since = None;
        } else if self.unacked_since.is_none() {
            self.unacked_since = Some(report.tick);
        }
    }

    /// Whether the UGV has acknowledged the current site.
    pub fn acked(&self) -> bool {
        self.acked_seq >= self.site_seq
    }

    /// Ticks between re-sends of an unacknowledged site.
    pub fn resend_ticks(&self) -> i64 {
        self.resend_ticks
    }

    /// Within the radio's bound a site reaches the UGV within `max_delay` of its first send
    /// (re-sends included) and the status acknowledging it comes back within `max_delay` more;
    /// one re-send period of slack covers a UGV that forgot its site. Past this tick without
    /// an acknowledgement the link is beyond its bound.
    fn contact_lost(&self) -> bool {
        self.unacked_since.is_some_and(|since| {
            self.now as i64
                > since as i64 + self.resend_ticks + self.site_ticks + self.status_ticks + 2
        })
    }

    /// The latest report is older than the radio's bound allows: the link looks down.
    fn report_stale(&self) -> bool {
        self.now as i64 > self.ugv.tick as i64 + self.status_ticks + 1
    }

    /// The current refuel site and its sequence number.
    pub fn site(&self) -> SiteMessage {
        SiteMessage {
            seq: self.site_seq,
            site: self.site,
        }
    }

    /// Decides the next tick. Events for the log are appended to `events`.
    pub fn decide(&mut self, view: &UavView, events: &mut Vec<PlannerEvent>) -> Decision {
        self.now = view.tick;
        if std::mem::take(&mut self.report_fresh) {
            let read = view.tick as i64 - self.ugv.tick as i64 - 1;
            self.status_ticks = self.status_ticks.max(read);
        }
        let mut new_site = None;
        if let Some(done) = view.processing_done {
            if self.remaining.front() == Some(&done) && self.after >= 1 {
                let ticks = std::mem::take(&mut self.processing_ticks[done]);
                self.estimate.observe(ticks as f64 * self.ticks.burn);
                self.remaining.pop_front();
                self.after -= 1;
                self.dedicated = false;
                self.rebuild_prefix();
            }
        }
        if self.finished {
            return self.hold(new_site);
        }
        // A new landing closes the segment (also when refuelling takes no time at all).
        if view.landed && !self.was_landed {
            self.segment_open = false;
        }
        self.was_landed = view.landed;
        if self.policy.replans()
            && !view.landed
            && self.contact_lost()
            && (self.site - self.acked_site).norm() > AT_POINT_M
        {
            self.fall_back(events, &mut new_site);
        }
        if view.landed {
            if !view.refuelled {
                return self.hold(new_site);
            }
            if !self.segment_open {
                if self.remaining.is_empty() && self.at_depot(view.position) {
                    self.finished = true;
                    return self.hold(new_site);
                }
                // Never take off on a link that is down beyond its bound: the UGV could not
                // hear where to meet.
                if self.report_stale() {
                    return self.hold(new_site);
                }
                match self.start_segment(view, events) {
                    Some(m) => new_site = Some(m),
                    None => {
                        self.finished = true;
                        return self.hold(new_site);
                    }
                }
                self.segment_open = true;
            }
        }
        let action = self.act(view, events, &mut new_site);
        Decision { action, new_site }
    }

    fn hold(&self, new_site: Option<SiteMessage>) -> Decision {
        Decision {
            action: UavAction::Land,
            new_site,
        }
    }

    /// Home means on the depot itself: the last segment always ends there, so the world sees
    /// both vehicles at the depot when the UAV lands.
    fn at_depot(&self, x: Point2<f64>) -> bool {
        (x - self.params.depot).norm() <= AT_POINT_M
    }

    fn target_pos(&self, i: usize) -> Point2<f64> {
        self.params.targets[self.remaining[i]]
    }

    fn rebuild_prefix(&mut self) {
        self.prefix.clear();
        self.prefix.push(0);
        self.prefix.push(0);
        for a in 1..self.after {
            let leg = (self.target_pos(a) - self.target_pos(a - 1)).norm();
            let next = self.prefix[a] + self.ticks.flight(leg);
            self.prefix.push(next);
        }
    }

    /// Flight ticks from `x` to the site along the current segment.
    fn path_ticks(&self, x: Point2<f64>) -> i64 {
        self.path_ticks_to(x, self.site)
    }

    /// Worst-case ticks from the next tick until the UGV is at `site`, published now: it hears
    /// of it at the latest `max_delay` after the next tick, and may wander until then.
    fn ugv_arrival(&self, site: Point2<f64>) -> i64 {
        self.site_ticks + self.ugv_ticks(site, self.now + 1 + self.site_ticks as u64)
    }

    /// Worst-case ticks until the UGV is at `site`, if it hears of it at tick `act_tick`.
    fn ugv_ticks(&self, site: Point2<f64>, act_tick: u64) -> i64 {
        let age = act_tick.saturating_sub(self.ugv.tick) as f64 * self.ticks.dt;
        let near = self.params.rendezvous_radius / 2.0;
        self.ticks.covering(ugv_worst_time(
            &self.params.ugv,
            self.ugv.pose,
            age,
            site,
            near,
        ))
    }

    fn act(
        &mut self,
        view: &UavView,
        events: &mut Vec<PlannerEvent>,
        new_site: &mut Option<SiteMessage>,
    ) -> UavAction {
        let x = view.position;
        if self.after == 0 {
            return if (self.site - x).norm() <= AT_POINT_M {
                UavAction::Land
            } else {
                UavAction::Fly { to: self.site }
            };
        }
        let front = self.target_pos(0);
        if (front - x).norm() > AT_POINT_M {
            return UavAction::Fly { to: front };
        }
        self.process_or_replan(view, events, new_site)
    }

    /// At the front target: keep processing (moving the site back if the slack is gone), or
    /// abandon (Case 4) when the site could not move back without losing the UGV.
    fn process_or_replan(
        &mut self,
        view: &UavView,
        events: &mut Vec<PlannerEvent>,
        new_site: &mut Option<SiteMessage>,
    ) -> UavAction {
        let target = self.remaining[0];
        let budget = self.ticks.airborne(view.fuel - self.ticks.burn);
        let current = self.path_ticks(view.position);
        if current <= budget || !self.policy.replans() {
            self.processing_ticks[target] += 1;
            return UavAction::Process { target };
        }
        if budget >= 0 {
            // The furthest point along the segment the budget still reaches.
            let a = self.prefix[1..=self.after].partition_point(|&p| p <= budget);
            let (from, to) = (
                self.target_pos(a - 1),
                if a == self.after {
                    self.site
                } else {
                    self.target_pos(a)
                },
            );
            let room = (budget - self.prefix[a]) as f64 * self.ticks.step_m;
            let leg = to - from;
            let len = leg.norm();
            let point = if len > 0.0 {
                from + leg * (room.min(len) / len)
            } else {
                from
            };
            if self.ugv_arrival(point) <= budget {
                self.defer(a..self.after, events);
                self.after = a;
                self.prefix.truncate(a + 1);
                *new_site = Some(self.move_site(point, SiteReason::Backtrack, events));
                self.processing_ticks[target] += 1;
                return UavAction::Process { target };
            }
        }
        // Case 4: abandon; the segment's targets go to the front of the next one.
        self.deviated = true;
        self.defer(0..self.after, events);
        self.abandoned[target] += 1;
        if self.params.on_abandon == AbandonRule::Restart {
            self.processing_ticks[target] = 0;
        }
        if self.dedicated {
            self.dedicated_failures[target] += 1;
        }
        self.dedicated = false;
        self.after = 0;
        if (self.site - view.position).norm() <= AT_POINT_M {
            UavAction::Land
        } else {
            UavAction::Fly { to: self.site }
        }
    }

    /// Beyond the radio's bound: give up the segment (without counting it against its targets,
    /// whose costs did not cause it) and head for the last site the UGV acknowledged.
    fn fall_back(&mut self, events: &mut Vec<PlannerEvent>, new_site: &mut Option<SiteMessage>) {
        self.defer(0..self.after, events);
        self.after = 0;
        self.dedicated = false;
        *new_site = Some(self.move_site(self.acked_site, SiteReason::Fallback, events));
    }

    /// Logs the move of remaining[range] from the current segment to the front of the next.
    fn defer(&self, range: std::ops::Range<usize>, events: &mut Vec<PlannerEvent>) {
        for i in range {
            events.push(PlannerEvent::TargetDeferred {
                target: self.remaining[i],
                from_segment: self.segment,
                to_segment: self.segment + 1,
            });
        }
    }

    fn move_site(
        &mut self,
        point: Point2<f64>,
        reason: SiteReason,
        events: &mut Vec<PlannerEvent>,
    ) -> SiteMessage {
        if reason != SiteReason::Planned {
            self.deviated = true;
        }
        self.site = point;
        self.site_seq += 1;
        self.unacked_since = Some(self.now);
        if self.in_flight.len() == MAX_IN_FLIGHT {
            self.in_flight.pop_front();
        }
        self.in_flight.push_back((self.site_seq, self.now));
        events.push(PlannerEvent::SiteUpdate {
            segment: self.segment,
            site: point,
            reason,
        });
        self.site()
    }

    /// Case 5 and the retry rules: choose the site of a new segment starting where the UAV
    /// stands with a full tank. Returns the site to publish, or `None` when the mission is over
    /// (nothing left and home) or cannot go on (an `Abort` event says why).
    fn start_segment(
        &mut self,
        view: &UavView,
        events: &mut Vec<PlannerEvent>,
    ) -> Option<SiteMessage> {
        let x = view.position;
        // Give up on targets whose dedicated attempts failed (restart only: under resume every
        // attempt makes progress, so every target finishes).
        while let Some(&t) = self.remaining.front() {
            let exhausted = self.params.on_abandon == AbandonRule::Restart
                && self.dedicated_failures[t] >= MAX_DEDICATED_ATTEMPTS;
            if !exhausted {
                break;
            }
            self.remaining.pop_front();
            events.push(PlannerEvent::TargetUnserviceable {
                target: t,
                attempts: self.abandoned[t],
            });
        }
        if self.remaining.is_empty() && self.at_depot(x) {
            return None;
        }
        self.segment += 1;

        // The intended site: on an abandoned target (retry), else the next Phase 1 site.
        let retry = self
            .remaining
            .front()
            .is_some_and(|&t| self.abandoned[t] > 0);
        // `tether`: the plan ahead is stale once the site left it or the costs seen moved the
        // estimate; then cut what is left afresh.
        if !retry && self.policy == Policy::Tether {
            let est = self.estimate.mean();
            let changed = (est - self.cut_estimate).abs() > RECUT_CHANGE * self.cut_estimate;
            if self.deviated || changed {
                self.recut(x);
                self.cut_estimate = est;
            }
            self.deviated = false;
        }
        let (mut after, mut site, mut reason, planned) = if retry {
            (1, self.target_pos(0), SiteReason::Retry, None)
        } else {
            let (after, site, p) = self.next_planned_site(x);
            (after, site, SiteReason::Planned, p)
        };
        self.dedicated = retry && (self.target_pos(0) - x).norm() <= AT_POINT_M;

        // Case 5: move the site back along the path until both the UAV and the UGV reach it.
        self.after = after;
        self.rebuild_prefix();
        let budget = self.ticks.airborne(view.fuel - self.ticks.burn);
        let first_flight = if self.dedicated { 0 } else { 1 };
        let fits = |s: &Self, site: Point2<f64>| {
            let mut k = s.path_ticks_to(x, site);
            k -= first_flight.min(k);
            k <= budget && s.ugv_arrival(site) <= budget
        };
        if self.policy.replans() && !fits(self, site) {
            match self.furthest_feasible(x, site, &fits) {
                Some((a, p)) => {
                    self.defer(a..after, events);
                    after = a;
                    site = p;
                    reason = SiteReason::Case5;
                    self.dedicated = false;
                }
                None => {
                    events.push(PlannerEvent::Abort {
                        reason: format!(
                            "segment {}: no refuel site ahead of ({:.2}, {:.2}) is reachable by both vehicles",
                            self.segment, x.x, x.y
                        ),
                    });
                    return None;
                }
            }
        }
        if let Some(p) = planned {
            self.next_plan = p + 1;
        } else if !retry {
            self.next_plan = self.phase1.segments.len();
        }
        self.after = after;
        self.rebuild_prefix();
        let msg = self.move_site(site, reason, events);
        events.push(PlannerEvent::Plan {
            segments: self.outlook(x),
        });
        Some(msg)
    }

    /// `tether`: cuts the remaining tour afresh from `x` (where the UAV sits on the UGV), with
    /// every remaining target budgeted at the current cost estimate, and plans on from that
    /// cut as if it were Phase 1. Keeps the old plan when no cut exists from here (the string
    /// model's Case 5 still moves the site back if need be).
    fn recut(&mut self, x: Point2<f64>) {
        let order: Vec<usize> = self.remaining.iter().copied().collect();
        let expected = self.estimate.mean() * TETHER_MARGIN;
        let mut budget = vec![0.0; self.params.targets.len()];
        for &t in &order {
            budget[t] = expected;
        }
        let budget = cap_budget(&self.params, budget);
        let start = Pose::new(x, self.ugv.pose.heading);
        let Ok(plan) = segment_from(&self.params, start, &order, &budget) else {
            return;
        };
        index_plan(&plan, &mut self.tour_pos, &mut self.plan_counts);
        self.phase1 = plan;
        self.next_plan = 0;
    }

    /// The next Phase 1 site ahead of `x`: how many remaining targets lie before it, the point
    /// on the current path (projected, in case given-up targets changed the edges), and the
    /// Phase 1 segment it ends (`None`: past the last one, so the depot).
    fn next_planned_site(&self, x: Point2<f64>) -> (usize, Point2<f64>, Option<usize>) {
        let m = self.remaining.len();
        for p in self.next_plan..self.phase1.segments.len() {
            let after = self
                .remaining
                .partition_point(|&t| self.tour_pos[t] < self.plan_counts[p]);
            let from = if after == 0 {
                x
            } else {
                self.target_pos(after - 1)
            };
            let to = if after == m {
                self.params.depot
            } else {
                self.target_pos(after)
            };
            let point = project(self.phase1.segments[p].end, from, to);
            // A site where the UAV already is gives no progress: take the next one.
            if after > 0 || (point - x).norm() > AT_POINT_M {
                return (after, point, Some(p));
            }
        }
        (m, self.params.depot, None)
    }

    /// Flight ticks from `x` through the first `self.after` remaining targets to `site`.
    fn path_ticks_to(&self, x: Point2<f64>, site: Point2<f64>) -> i64 {
        if self.after == 0 {
            return self.ticks.flight((site - x).norm());
        }
        self.ticks.flight((self.target_pos(0) - x).norm())
            + self.prefix[self.after]
            + self
                .ticks
                .flight((site - self.target_pos(self.after - 1)).norm())
    }

    /// Walks back from `site` along the path (x -> targets -> site), one tick of flight at a
    /// time, to the furthest point that `fits`. A point must lie strictly ahead of `x`.
    fn furthest_feasible(
        &self,
        x: Point2<f64>,
        site: Point2<f64>,
        fits: &dyn Fn(&Self, Point2<f64>) -> bool,
    ) -> Option<(usize, Point2<f64>)> {
        // Waypoints: x, the segment's targets, the site. Leg l holds `l` targets before it.
        let mut way = Vec::with_capacity(self.after + 2);
        way.push(x);
        way.extend((0..self.after).map(|i| self.target_pos(i)));
        way.push(site);
        let mut probe = self.clone();
        for l in (0..way.len() - 1).rev() {
            let (from, to) = (way[l], way[l + 1]);
            let len = (to - from).norm();
            probe.after = l;
            probe.rebuild_prefix();
            let steps = self.ticks.flight(len);
            for j in (1..=steps).rev() {
                let d = (j as f64 * self.ticks.step_m).min(len);
                let p = from + (to - from) * (d / len);
                if fits(&probe, p) {
                    return Some((l, p));
                }
            }
            // The leg's start itself: a target (l >= 1) processed before landing on it.
            if l >= 1 && fits(&probe, from) {
                return Some((l, from));
            }
        }
        None
    }

    /// The segmentation from the current segment on, for the log.
    fn outlook(&self, x: Point2<f64>) -> Vec<PlannedSegment> {
        let mut out = vec![PlannedSegment {
            segment: self.segment,
            start: x,
            end: self.site,
            targets: self.remaining.iter().take(self.after).copied().collect(),
        }];
        let mut cursor = self.after;
        let mut start = self.site;
        let mut k = self.segment;
        for p in self.next_plan..self.phase1.segments.len() {
            let upto = self
                .remaining
                .partition_point(|&t| self.tour_pos[t] < self.plan_counts[p])
                .max(cursor);
            k += 1;
            let end = self.phase1.segments[p].end;
            out.push(PlannedSegment {
                segment: k,
                start,
                end,
                targets: self.remaining.range(cursor..upto).copied().collect(),
            });
            cursor = upto;
            start = end;
        }
        if cursor < self.remaining.len() || (start - self.params.depot).norm() > AT_POINT_M {
            out.push(PlannedSegment {
                segment: k + 1,
                start,
                end: self.params.depot,
                targets: self.remaining.range(cursor..).copied().collect(),
            });
        }
        out
    }
}

/// Where each of `plan`'s targets sits in its order (`tour_pos`, other entries untouched), and
/// how many targets its segments 0..=p hold, for each p (`plan_counts`, replaced).
fn index_plan(plan: &Plan, tour_pos: &mut [usize], plan_counts: &mut Vec<usize>) {
    for (i, &t) in plan.order.iter().enumerate() {
        tour_pos[t] = i;
    }
    plan_counts.clear();
    let mut c = 0;
    for s in &plan.segments {
        c += s.targets.len();
        plan_counts.push(c);
    }
}

/// The point of segment `a b` closest to `p`.
fn project(p: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> Point2<f64> {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests;
