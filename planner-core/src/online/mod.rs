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

mod cursor;
mod learner;
mod link;
mod lookahead;

pub use crate::ticks::{FUEL_MARGIN, SNAP_M, TickModel};
pub use crate::ugv_bound::ugv_worst_time;
use crate::ugv_bound::ugv_worst_time_to_site;

use crate::geometry::Pose;
use crate::params::{AbandonRule, MissionParams};
use crate::plan::Plan;
use crate::policy::{Oracle, Policy, budget_cap, cap_budget, hop_limit, phase1_plan_on};
use crate::segment::segment_from;
use cursor::SegmentCursor;
use learner::CostLearner;
use link::LinkMonitor;
use lookahead::SiteOption;
use nalgebra::Point2;
use serde::{Deserialize, Serialize};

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

/// The Phase 1 plan the online planner flies, or why it cannot fly one: [`check_online`] first,
/// then Phase 1 ([`phase1_plan_on`]), then [`check_first_take_off`]. Every command that flies
/// or plans a mission goes through here, so they refuse the same missions with the same error.
pub fn flyable_phase1(
    params: &MissionParams,
    options: crate::segment::SegmentOptions,
    dt: f64,
    oracle: Option<Oracle>,
    tour: Option<&[usize]>,
) -> Result<Plan, crate::segment::PlanError> {
    check_online(params, dt)?;
    let phase1 = phase1_plan_on(params, options, dt, oracle, tour)?;
    check_first_take_off(params, &phase1, dt)?;
    Ok(phase1)
}

/// Whether the online planner's first take-off finds a refuel site, decided on a copy of the
/// planner that flies `phase1` (the UAV landed on the UGV at the depot with a full tank, the
/// UGV's report the one it starts from). The UGV's worst-case bound counts the radio's
/// `max_delay` for the site to reach it and again for the age of its report, so a delay
/// [`check_online`] admits can still leave no site within one tank; such a mission is refused
/// up front rather than aborted at its first take-off.
pub fn check_first_take_off(
    params: &MissionParams,
    phase1: &Plan,
    dt: f64,
) -> Result<(), crate::segment::PlanError> {
    let mut planner = OnlinePlanner::new(params.clone(), phase1.clone(), dt);
    let view = UavView {
        tick: 0,
        position: params.depot,
        fuel: params.uav.fuel_capacity,
        landed: true,
        refuelled: true,
        processing_done: None,
    };
    let mut events = Vec::new();
    planner.decide(&view, &mut events);
    match events.into_iter().find_map(|e| match e {
        PlannerEvent::Abort { reason } => Some(reason),
        _ => None,
    }) {
        Some(reason) => Err(crate::segment::PlanError::NoFirstSite {
            reason,
            max_delay: params.comms.max_delay,
            ramp: params.ugv.accel.map_or(String::new(), |_| {
                format!(
                    ", and speeding up and braking at ugv.accel ({:.2} s a drive)",
                    params.ugv.ramp_s()
                )
            }),
        }),
        None => Ok(()),
    }
}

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
    /// `tether`: a target finished under its budget, so the site moves on along the tour as far
    /// as both vehicles reach with the targets ahead budgeted; targets it passes join the
    /// segment.
    Extend,
}

impl SiteReason {
    pub fn as_str(self) -> &'static str {
        match self {
            SiteReason::Planned => "planned",
            SiteReason::Case5 => "case5",
            SiteReason::Backtrack => "backtrack",
            SiteReason::Retry => "retry",
            SiteReason::Fallback => "fallback",
            SiteReason::Extend => "extend",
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
    /// Case 4 at arrival: processing `target` even one tick would lose the UGV, so the attempt
    /// ends before it began (counted as an abandonment by the planner, which retries it).
    ProcessingSkipped { target: usize },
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
    /// m/s, signed: the speed it moved at over the tick before the report (0 at rest).
    pub speed: f64,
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
///
/// Its state is in three parts: the segment cursor (where the UAV is along the tour and the
/// current site), the link monitor (what the UGV has acknowledged and how late the radio is),
/// and the cost learner (`tether`'s estimate); what is left here are the string model's rules
/// that tie them together.
#[derive(Debug, Clone)]
pub struct OnlinePlanner {
    params: MissionParams,
    policy: Policy,
    ticks: TickModel,
    cursor: SegmentCursor,
    link: LinkMonitor,
    learner: CostLearner,
    /// The site moved off the plan since the last take-off (so the plan ahead is stale).
    deviated: bool,
    abandoned: Vec<u32>,
    /// The target the UAV was told to process last tick (its attempt has begun).
    processing: Option<usize>,
    dedicated_failures: Vec<u32>,
    /// The current attempt on remaining[0] is a dedicated one.
    dedicated: bool,
    /// The current segment has been started for this landing.
    segment_open: bool,
    /// The last view said landed.
    was_landed: bool,
    finished: bool,
    /// The tick being decided.
    now: u64,
}

impl OnlinePlanner {
    /// Starts from a Phase 1 plan. The UAV is landed at the depot with a full tank.
    pub fn new(params: MissionParams, phase1: Plan, dt: f64) -> Self {
        let n = params.targets.len();
        let ticks = TickModel::new(&params.uav, dt);
        Self {
            policy: params.planner.policy,
            cursor: SegmentCursor::new(&params, phase1, ticks),
            link: LinkMonitor::new(&params, &ticks),
            learner: CostLearner::new(&params),
            deviated: false,
            abandoned: vec![0; n],
            processing: None,
            dedicated_failures: vec![0; n],
            dedicated: false,
            segment_open: false,
            was_landed: false,
            finished: false,
            now: 0,
            params,
            ticks,
        }
    }

    /// A UGV status arrived. Older reports than the one held are ignored; the latest one says
    /// which site the UGV has acknowledged (a restarted UGV may know none again).
    pub fn observe_ugv(&mut self, report: UgvReport) {
        self.link.observe(report, self.cursor.site_seq);
    }

    /// Whether the UGV has acknowledged the current site.
    pub fn acked(&self) -> bool {
        self.link.acked(self.cursor.site_seq)
    }

    /// Ticks between re-sends of an unacknowledged site.
    pub fn resend_ticks(&self) -> i64 {
        self.link.resend_ticks()
    }

    /// The current refuel site and its sequence number.
    pub fn site(&self) -> SiteMessage {
        SiteMessage {
            seq: self.cursor.site_seq,
            site: self.cursor.site,
        }
    }

    /// Decides the next tick. Events for the log are appended to `events`.
    pub fn decide(&mut self, view: &UavView, events: &mut Vec<PlannerEvent>) -> Decision {
        self.now = view.tick;
        self.link.read_reports(view.tick);
        let mut new_site = None;
        if let Some(done) = view.processing_done
            && self.cursor.remaining.front() == Some(&done)
            && self.cursor.in_segment() >= 1
        {
            self.learner.finished(done, self.ticks.burn);
            self.processing = None;
            self.cursor.pop_front();
            self.dedicated = false;
            if self.policy == Policy::Tether
                && !self.shorten_site(view, events, &mut new_site)
                && self.params.planner.tether_extend() > 0.0
            {
                self.extend_site(view, events, &mut new_site);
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
            && self.link.contact_lost(self.now)
            && (self.cursor.site - self.link.acked_site()).norm() > AT_POINT_M
        {
            self.fall_back(events, &mut new_site);
        }
        if view.landed {
            if !view.refuelled {
                return self.hold(new_site);
            }
            if !self.segment_open {
                if self.cursor.remaining.is_empty() && self.at_depot(view.position) {
                    self.finished = true;
                    return self.hold(new_site);
                }
                // Never take off on a link that is down beyond its bound: the UGV could not
                // hear where to meet.
                if self.link.report_stale(self.now) {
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

    /// Worst-case ticks from the next tick until the UGV is at `site`, published now: it hears
    /// of it at the latest `max_delay` after the next tick, and may wander until then.
    fn ugv_arrival(&self, site: Point2<f64>) -> i64 {
        let late = self.link.site_ticks();
        late + self.ugv_ticks(site, self.now + 1 + late as u64)
    }

    /// Worst-case ticks until the UGV is at `site`, if it hears of it at tick `act_tick`.
    fn ugv_ticks(&self, site: Point2<f64>, act_tick: u64) -> i64 {
        let ugv = self.link.ugv();
        let age = act_tick.saturating_sub(ugv.tick) as f64 * self.ticks.dt;
        self.ticks.covering(ugv_worst_time_to_site(
            &self.params,
            (ugv.pose, ugv.speed),
            age,
            site,
        ))
    }

    /// Fly to the segment's next target or its site, land on the site, or process.
    fn act(
        &mut self,
        view: &UavView,
        events: &mut Vec<PlannerEvent>,
        new_site: &mut Option<SiteMessage>,
    ) -> UavAction {
        let x = view.position;
        if self.cursor.in_segment() == 0 {
            return self.to_site(x);
        }
        let front = self.cursor.target_pos(0);
        if (front - x).norm() > AT_POINT_M {
            return UavAction::Fly { to: front };
        }
        self.process_or_replan(view, events, new_site)
    }

    /// Head for the current site, or land once on it.
    fn to_site(&self, x: Point2<f64>) -> UavAction {
        if (self.cursor.site - x).norm() <= AT_POINT_M {
            UavAction::Land
        } else {
            UavAction::Fly {
                to: self.cursor.site,
            }
        }
    }

    /// At the front target: keep processing (moving the site back if the slack is gone), or
    /// abandon (Case 4) when the site could not move back without losing the UGV.
    fn process_or_replan(
        &mut self,
        view: &UavView,
        events: &mut Vec<PlannerEvent>,
        new_site: &mut Option<SiteMessage>,
    ) -> UavAction {
        let target = self.cursor.remaining[0];
        let budget = self.ticks.reach(view.fuel);
        let current = self.cursor.path_ticks_to(view.position, self.cursor.site);
        if current <= budget || !self.policy.replans() {
            self.learner.processing(target);
            self.processing = Some(target);
            return UavAction::Process { target };
        }
        if budget >= 0 {
            // Cases 2 and 3: the site follows the UAV back to where the budget still reaches.
            let (a, point) = self.cursor.reach(budget);
            if self.ugv_arrival(point) <= budget {
                self.defer(a..self.cursor.in_segment(), events);
                self.cursor.hold(a);
                *new_site = Some(self.move_site(point, SiteReason::Backtrack, events));
                self.learner.processing(target);
                self.processing = Some(target);
                return UavAction::Process { target };
            }
        }
        // Case 4: abandon; the segment's targets go to the front of the next one. Before its
        // first tick of processing there is nothing for the world to see: say so in the log.
        if self.processing.take() != Some(target) {
            events.push(PlannerEvent::ProcessingSkipped { target });
        }
        self.deviated = true;
        self.defer(0..self.cursor.in_segment(), events);
        self.abandoned[target] += 1;
        self.learner
            .abandoned(target, self.params.on_abandon, self.ticks.burn);
        if self.dedicated {
            self.dedicated_failures[target] += 1;
        }
        self.dedicated = false;
        self.cursor.hold(0);
        self.to_site(view.position)
    }

    /// Beyond the radio's bound: give up the segment (without counting it against its targets,
    /// whose costs did not cause it) and head for the last site the UGV acknowledged.
    fn fall_back(&mut self, events: &mut Vec<PlannerEvent>, new_site: &mut Option<SiteMessage>) {
        self.defer(0..self.cursor.in_segment(), events);
        self.cursor.hold(0);
        self.dedicated = false;
        let to = self.link.acked_site();
        *new_site = Some(self.move_site(to, SiteReason::Fallback, events));
    }

    /// Logs the move of remaining[range] from the current segment to the front of the next.
    fn defer(&self, range: std::ops::Range<usize>, events: &mut Vec<PlannerEvent>) {
        for i in range {
            events.push(PlannerEvent::TargetDeferred {
                target: self.cursor.remaining[i],
                from_segment: self.cursor.segment,
                to_segment: self.cursor.segment + 1,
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
        self.cursor.site = point;
        self.cursor.site_seq += 1;
        self.link.published(self.cursor.site_seq, self.now);
        events.push(PlannerEvent::SiteUpdate {
            segment: self.cursor.segment,
            site: point,
            reason,
        });
        self.site()
    }

    /// Gives up, at a take-off, on targets whose dedicated attempts failed (restart only: under
    /// resume every attempt makes progress, so every target finishes).
    fn give_up_exhausted(&mut self, events: &mut Vec<PlannerEvent>) {
        while let Some(&t) = self.cursor.remaining.front() {
            let exhausted = self.params.on_abandon == AbandonRule::Restart
                && self.dedicated_failures[t] >= MAX_DEDICATED_ATTEMPTS;
            if !exhausted {
                break;
            }
            self.cursor.give_up_front();
            events.push(PlannerEvent::TargetUnserviceable {
                target: t,
                attempts: self.abandoned[t],
            });
        }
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
        self.give_up_exhausted(events);
        if self.cursor.remaining.is_empty() && self.at_depot(x) {
            return None;
        }
        self.cursor.segment += 1;
        // The intended site: on an abandoned target (retry), else the next planned site.
        let retry = self
            .cursor
            .remaining
            .front()
            .is_some_and(|&t| self.retries_on_target(t));
        if !retry && self.policy == Policy::Tether {
            self.recut_if_stale(x);
        }
        let (mut in_segment, mut site, mut reason, planned) = if retry {
            (1, self.cursor.target_pos(0), SiteReason::Retry, None)
        } else {
            let (before, site, p) = self.cursor.next_planned_site(x);
            (before, site, SiteReason::Planned, p)
        };
        self.dedicated = retry && (self.cursor.target_pos(0) - x).norm() <= AT_POINT_M;
        // Case 5: move the site back along the path until both the UAV and the UGV reach it.
        self.cursor.hold(in_segment);
        let budget = self.ticks.reach(view.fuel);
        let first_flight = if self.dedicated { 0 } else { 1 };
        let fits = |a: usize, site: Point2<f64>| {
            let mut k = self.cursor.path_ticks_through(a, x, site);
            k -= first_flight.min(k);
            k <= budget && self.ugv_arrival(site) <= budget
        };
        if self.policy.replans() && !fits(in_segment, site) {
            let max_ticks = budget.saturating_add(first_flight);
            let Some((a, p)) = self.cursor.furthest_feasible(x, site, max_ticks, &fits) else {
                events.push(PlannerEvent::Abort {
                    reason: format!(
                        "segment {}: no refuel site ahead of ({:.2}, {:.2}) is reachable by both vehicles",
                        self.cursor.segment, x.x, x.y
                    ),
                });
                return None;
            };
            self.defer(a..in_segment, events);
            (in_segment, site, reason) = (a, p, SiteReason::Case5);
            self.dedicated = false;
        }
        self.cursor.advance_plan(planned, retry);
        self.cursor.hold(in_segment);
        let msg = self.move_site(site, reason, events);
        events.push(PlannerEvent::Plan {
            segments: self.cursor.outlook(x),
        });
        Some(msg)
    }

    /// `tether`: the plan ahead is stale once the site left it or the costs seen moved the
    /// estimate; then cut what is left afresh.
    fn recut_if_stale(&mut self, x: Point2<f64>) {
        if self.deviated || self.learner.moved() {
            self.recut(x);
            self.learner.cut();
        }
        self.deviated = false;
    }

    /// `tether`, after a target finished in flight: moves the site on along the tour to the
    /// furthest point (one tick of flight apart) that the UAV reaches with every target before
    /// it budgeted at the current estimate, and that the UGV reaches by the same bound as Case
    /// 5 and within `planner.tether_patience` of that budgeted arrival, if that lies beyond the
    /// current site: fuel the finished targets did not use is flown on rather than landed with
    /// (docs/policies.md).
    fn extend_site(
        &mut self,
        view: &UavView,
        events: &mut Vec<PlannerEvent>,
        new_site: &mut Option<SiteMessage>,
    ) {
        let x = view.position;
        let budget = self.ticks.reach(view.fuel);
        let work = self.ticks.covering_fuel(self.extend_budget());
        let planner = &self.params.planner;
        let patience = self
            .ticks
            .covering(planner.tether_patience(self.params.uav.refuel_time));
        let fits = |p: Point2<f64>, uav: i64| {
            let ugv = self.ugv_arrival(p);
            ugv <= budget && ugv <= uav.saturating_add(patience)
        };
        // Expected ticks: the estimate, not the multiple budgeted for safety, per target.
        let per_target = self.ticks.covering_fuel(self.learner.mean());
        let spare = work - per_target;
        let options: Vec<SiteOption> = self
            .cursor
            .ahead_per_leg(x, budget, work, &fits)
            .into_iter()
            .map(|(before, point, ticks)| SiteOption {
                before,
                point,
                uav_ticks: ticks - before as i64 * spare,
            })
            .collect();
        let a0 = self.cursor.in_segment();
        let current = SiteOption {
            before: a0,
            point: self.cursor.site,
            uav_ticks: self.cursor.path_ticks_to(x, self.cursor.site) + a0 as i64 * per_target,
        };
        let Some(o) = self.choose_site(current, &options) else {
            return;
        };
        self.cursor.hold(o.before);
        *new_site = Some(self.move_site(o.point, SiteReason::Extend, events));
    }

    /// `tether`, after a target finished in flight: when the segment's targets left, each
    /// budgeted at `planner.tether_shorten` times the estimate, no longer fit before the site,
    /// moves the site back now (a backtrack, the targets beyond deferred) to the furthest point
    /// where they do and both vehicles reach. Done early, while the UGV can still follow, this
    /// replaces a backtrack in the middle of processing that the UGV could not follow (Case 4,
    /// whose abandonment under `restart` loses all the attempt burnt). Returns whether it moved.
    fn shorten_site(
        &mut self,
        view: &UavView,
        events: &mut Vec<PlannerEvent>,
        new_site: &mut Option<SiteMessage>,
    ) -> bool {
        let factor = self.params.planner.tether_shorten();
        let a0 = self.cursor.in_segment();
        if factor <= 0.0 || a0 == 0 {
            return false;
        }
        let x = view.position;
        let budget = self.ticks.reach(view.fuel);
        let work = self.ticks.covering_fuel(self.learner.mean() * factor);
        let site = self.cursor.site;
        if self.cursor.path_ticks_to(x, site) + a0 as i64 * work <= budget {
            return false;
        }
        let fits = |l: usize, p: Point2<f64>| {
            self.cursor.path_ticks_through(l, x, p) + l as i64 * work <= budget
                && self.ugv_arrival(p) <= budget
        };
        let Some((a, p)) = self.cursor.furthest_feasible(x, site, budget, &fits) else {
            return false;
        };
        self.defer(a..a0, events);
        self.cursor.hold(a);
        *new_site = Some(self.move_site(p, SiteReason::Backtrack, events));
        true
    }

    /// Whether the abandoned `target` is retried on the target itself (the paper's retry: the
    /// UGV drives there and the UAV lands where it processed) rather than as the first target
    /// of an ordinary segment. `tether` retries inside a segment for its first
    /// `planner.tether_inline_retries` abandonments, unless the attempts already burnt so much
    /// that its budget from them would pass the cap of one target's budget: such a target may
    /// need the whole tank, which only the retry on the target gives it (docs/policies.md,
    /// rule 8).
    fn retries_on_target(&self, target: usize) -> bool {
        let abandoned = self.abandoned[target];
        if abandoned == 0 {
            return false;
        }
        if self.policy != Policy::Tether || abandoned > self.params.planner.tether_inline_retries()
        {
            return true;
        }
        self.learner.floor(target) * self.params.planner.tether_margin() > budget_cap(&self.params)
    }

    /// Fuel units a `tether` cut budgets for one target: the estimate times the margin, capped
    /// as Phase 1's budgets are.
    fn target_budget(&self) -> f64 {
        let expected = self.learner.mean() * self.params.planner.tether_margin();
        cap_budget(&self.params, vec![expected])[0]
    }

    /// Fuel units rule 5 budgets for each target ahead it has not processed:
    /// `planner.tether_extend` times the estimate, but no more than any target is believed to
    /// cost (rule 9: the declared largest, `planner.reserve_per_target`, or the most seen).
    fn extend_budget(&self) -> f64 {
        let p = &self.params.planner;
        let multiple = self.learner.mean() * p.tether_extend();
        match self
            .learner
            .bound(p.reserve_per_target, p.tether_bound_after())
        {
            Some(b) => multiple.min(b.max(self.learner.mean())),
            None => multiple,
        }
    }

    /// The budgets (scenario order) of a `tether` cut of `order`: the margin times the
    /// estimate for each of its targets, or times what an abandoned attempt burnt where that is
    /// more (a known floor on the target's cost), capped as Phase 1's budgets are; nothing for
    /// the others.
    fn cut_budget(&self, order: &[usize]) -> Vec<f64> {
        let margin = self.params.planner.tether_margin();
        let mean = self.learner.mean();
        let mut budget = vec![0.0; self.params.targets.len()];
        for &t in order {
            budget[t] = mean.max(self.learner.floor(t)) * margin;
        }
        cap_budget(&self.params, budget)
    }

    /// `tether`: cuts the remaining tour afresh from `x` (where the UAV sits on the UGV), with
    /// every remaining target budgeted at the current cost estimate, and plans on from that
    /// cut. Keeps the old plan when no cut exists from here (the string model's Case 5 still
    /// moves the site back if need be).
    fn recut(&mut self, x: Point2<f64>) {
        let order: Vec<usize> = self.cursor.remaining.iter().copied().collect();
        let budget = self.cut_budget(&order);
        let start = Pose::new(x, self.link.ugv().pose.heading);
        let limit = hop_limit(self.policy, self.ticks.dt);
        if let Ok(plan) = segment_from(&self.params, start, &order, &budget, limit) {
            self.cursor.replace_plan(plan);
        }
    }
}

#[cfg(test)]
mod tests;
