//! Phase 1: the TSP tour, cut into segments that one tank can fly and the UGV can follow.
//!
//! Refuel sites are chosen among candidate points on the tour: every target, and points no more
//! than `h` apart along every edge, with `h` a fixed fraction of the tighter of the UAV range and
//! the UGV's reach. A dynamic programme over the candidates in tour order picks the sequence with
//! the fewest segments, ties broken by the shorter total UGV drive. The UGV's heading on arrival
//! at a candidate depends on where it came from, so each candidate keeps the heading of its best
//! predecessor and later hops are timed from it: every hop's time is exact, and the validator
//! re-checks all of them. The tour is tried in both directions and the better cut is kept.

use crate::geometry::Pose;
use crate::params::{MissionParams, ParamsError};
use crate::path::TourPath;
use crate::plan::{Plan, Segment};
use crate::take_off::TakeOff;
use crate::tsp::{self, Euclidean, StopRule};
use crate::ugv_time::ugv_motion;
use nalgebra::Point2;
use thiserror::Error;

/// Candidate spacing: `h = min(U, UGV reach) / CANDIDATES_PER_RANGE`.
pub const CANDIDATES_PER_RANGE: f64 = 64.0;

/// Most candidate sites Phase 1 places on a tour (about 100 bytes each, a window of labels each):
/// a tour hundreds of thousands of spacings long is a scenario whose tank or UGV is far too
/// small for its area, refused with the fields named rather than planned in gigabytes.
pub const MAX_CANDIDATES: usize = 2_000_000;

/// Relative slack on the range and endurance limits that absorbs float rounding only.
const LIMIT_TOL: f64 = 1e-12;

#[derive(Debug, Error, PartialEq)]
pub enum PlanError {
    #[error(transparent)]
    Params(#[from] ParamsError),
    #[error(transparent)]
    Policy(#[from] crate::planner_params::PolicyError),
    #[error(
        "no segmentation exists: the tour cannot be followed past {arc:.2} m of {length:.2} m \
         (near ({x:.2}, {y:.2})): the UGV cannot drive a hop there within the UAV's endurance of \
         {endurance:.2} s; raise ugv.speed or ugv.turn_rate, or uav.fuel_capacity"
    )]
    Infeasible {
        arc: f64,
        length: f64,
        x: f64,
        y: f64,
        endurance: f64,
    },
    #[error(
        "the UGV needs {quarter_turn:.2} s for a quarter turn and the UAV's endurance is \
         {endurance:.2} s: online replanning needs the quarter turn plus {ticks} ticks \
         ({margin:.2} s) plus the radio's max_delay ({max_delay:.2} s) within one tank, so that \
         after every refuel some site ahead stays reachable; raise ugv.turn_rate or \
         uav.fuel_capacity, or lower sim.dt or comms.max_delay"
    )]
    TooSlowToTurn {
        quarter_turn: f64,
        endurance: f64,
        ticks: u32,
        margin: f64,
        max_delay: f64,
    },
    #[error(
        "the online planner's first take-off finds no refuel site ({reason}): both vehicles must \
         reach it within one tank by their worst-case bounds, and the UGV's counts the radio's \
         max_delay ({max_delay:.2} s) for the site to reach it and again for the age of its \
         report{ramp}; lower comms.max_delay or sim.dt, or raise ugv.speed, ugv.turn_rate, \
         ugv.accel or uav.fuel_capacity"
    )]
    NoFirstSite {
        reason: String,
        max_delay: f64,
        /// ", and speeding up and braking at ugv.accel (N s a drive)" when declared, else "".
        ramp: String,
    },
    #[error(
        "the tour is {length:.4e} m long and refuel sites must be considered every {spacing:.4e} m \
         (1/64 of the smaller of the UAV's range, {range:.4e} m, and the UGV's reach in one \
         endurance, {reach:.4e} m): {count:.3e} candidate sites, over the {max} Phase 1 can plan \
         in bounded memory; raise uav.fuel_capacity or ugv.speed, or shrink the area or the \
         target count"
    )]
    TooManyCandidates {
        length: f64,
        spacing: f64,
        range: f64,
        reach: f64,
        count: f64,
        max: usize,
    },
}

/// How Phase 1 runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SegmentOptions {
    /// Seeds the TSP's kicks.
    pub seed: u64,
    /// ILS kicks; `None` means [`tsp::mission_kicks`] for the mission's size.
    pub tsp_kicks: Option<u64>,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        Self {
            seed: 1,
            tsp_kicks: None,
        }
    }
}

/// The bound every UGV hop of a cut must meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HopLimit {
    /// The paper's: the UGV's time-to-go within the UAV's endurance.
    Endurance,
    /// Also the online planner's take-off check at `dt` s per tick (its worst-case UGV bound
    /// from a report a few ticks old, the radio's delay, a UGV the landing UAV held up to a
    /// rendezvous radius short): a cut whose hops pass it is flown as planned, where a cut at
    /// the paper's limit has its sites moved back at take-off, often past a target.
    TakeOff { dt: f64 },
}

/// Phase 1 end to end: TSP over depot and targets, then segmentation.
pub fn plan_mission(params: &MissionParams, options: SegmentOptions) -> Result<Plan, PlanError> {
    plan_mission_budgeted(params, options, &[])
}

/// As [`plan_mission`], with `budget[t]` fuel units of processing set aside for target `t` in
/// its segment (empty: none, the paper's zero-slack cut).
pub fn plan_mission_budgeted(
    params: &MissionParams,
    options: SegmentOptions,
    budget: &[f64],
) -> Result<Plan, PlanError> {
    params.check()?;
    segment_tour_budgeted(params, &tsp_order(params, options), budget)
}

/// Phase 1's TSP tour over depot and targets: the targets in the order the solver returns
/// them, before segmentation picks a direction (a plan's `order` may be its reverse).
pub fn tsp_order(params: &MissionParams, options: SegmentOptions) -> Vec<usize> {
    let mut cities = Vec::with_capacity(params.targets.len() + 1);
    cities.push(params.depot);
    cities.extend_from_slice(&params.targets);
    let kicks = options
        .tsp_kicks
        .unwrap_or_else(|| tsp::mission_kicks(cities.len()));
    let tour = tsp::solve(
        &Euclidean::new(&cities),
        options.seed,
        StopRule::Kicks(kicks),
    );
    // City 0 is the depot; city i + 1 is target i.
    tour.order[1..].iter().map(|&c| c - 1).collect()
}

/// Cuts the tour `depot -> order -> depot` into segments (both directions tried).
pub fn segment_tour(params: &MissionParams, order: &[usize]) -> Result<Plan, PlanError> {
    segment_tour_budgeted(params, order, &[])
}

/// As [`segment_tour`], with a processing budget per target (fuel units; empty: none).
pub fn segment_tour_budgeted(
    params: &MissionParams,
    order: &[usize],
    budget: &[f64],
) -> Result<Plan, PlanError> {
    segment_tour_limited(params, order, budget, HopLimit::Endurance)
}

/// As [`segment_tour_budgeted`], every hop within `limit` where a cut exists, else within the
/// paper's limit (the take-off check then moves a site back, as for any policy).
pub fn segment_tour_limited(
    params: &MissionParams,
    order: &[usize],
    budget: &[f64],
    limit: HopLimit,
) -> Result<Plan, PlanError> {
    params.check()?;
    let forward = TourPath::new(params.depot, &params.targets, order);
    let backward = forward.reversed();
    let start = Pose::new(params.depot, params.ugv.heading);
    let a = cut_within(params, &forward, start, budget, limit);
    let b = cut_within(params, &backward, start, budget, limit);
    match (a, b) {
        (Ok(a), Ok(b)) => {
            let key = |p: &Plan| (p.segments.len(), p.ugv_length);
            Ok(
                if key(&b).0 < key(&a).0 || (key(&b).0 == key(&a).0 && key(&b).1 < key(&a).1) {
                    b
                } else {
                    a
                },
            )
        }
        (Ok(a), Err(_)) => Ok(a),
        (Err(_), Ok(b)) => Ok(b),
        (Err(e), Err(_)) => Err(e),
    }
}

/// Mid-mission: cuts what is left, `start -> order -> depot`, for a UGV at `start` (its
/// heading) with a full tank, within `limit` as [`segment_tour_limited`]. Only this direction:
/// the UAV is where it is.
pub fn segment_from(
    params: &MissionParams,
    start: Pose,
    order: &[usize],
    budget: &[f64],
    limit: HopLimit,
) -> Result<Plan, PlanError> {
    segment_to(params, start, order, params.depot, budget, limit)
}

/// As [`segment_from`], the path `start -> order -> end` ending (and its last site) at `end`
/// instead of the depot: a stretch of the tour ahead, as `tether` compares the sites it could
/// move on to by how they carry on to a common point.
pub fn segment_to(
    params: &MissionParams,
    start: Pose,
    order: &[usize],
    end: Point2<f64>,
    budget: &[f64],
    limit: HopLimit,
) -> Result<Plan, PlanError> {
    params.check()?;
    let path = TourPath::open(start.position, &params.targets, order, end);
    cut_within(params, &path, start, budget, limit)
}

/// The cut within `limit`, or within the paper's when none meets `limit`.
fn cut_within(
    params: &MissionParams,
    path: &TourPath,
    start: Pose,
    budget: &[f64],
    limit: HopLimit,
) -> Result<Plan, PlanError> {
    cut(params, path, start, budget, limit).or_else(|e| match limit {
        HopLimit::Endurance => Err(e),
        HopLimit::TakeOff { .. } => cut(params, path, start, budget, HopLimit::Endurance),
    })
}

/// A possible refuel site on the tour.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    /// m along the tour.
    arc: f64,
    /// m: `arc` plus the processing budgets (as range) of the targets before this point, so
    /// a segment's fuel is the difference of its ends' `reach`.
    reach: f64,
    point: Point2<f64>,
    /// Index of the first tour vertex at or after this point: targets before it are flown
    /// before a refuel here, targets from it on after.
    first_vertex: usize,
}

/// The best way found to reach a candidate.
#[derive(Debug, Clone, Copy)]
struct Label {
    segments: usize,
    ugv_length: f64,
    heading: f64,
    pred: usize,
}

/// `budget_m[v]`: metres of range budgeted for processing the targets at vertices before `v`.
fn candidates(path: &TourPath, spacing: f64, budget_m: &[f64]) -> Vec<Candidate> {
    let mut out = Vec::new();
    let last = path.vertex_count() - 1;
    for v in 0..last {
        let (a, b) = (path.vertex(v), path.vertex(v + 1));
        let (s0, s1) = (path.vertex_arc(v), path.vertex_arc(v + 1));
        out.push(Candidate {
            arc: s0,
            reach: s0 + budget_m[v],
            point: a,
            first_vertex: v,
        });
        let pieces = ((s1 - s0) / spacing).ceil().max(1.0) as usize;
        for j in 1..pieces {
            let f = j as f64 / pieces as f64;
            let arc = s0 + (s1 - s0) * f;
            out.push(Candidate {
                arc,
                reach: arc + budget_m[v + 1],
                point: a + (b - a) * f,
                first_vertex: v + 1,
            });
        }
    }
    out.push(Candidate {
        arc: path.length(),
        reach: path.length() + budget_m[last],
        point: path.vertex(last),
        first_vertex: last,
    });
    out
}

/// Prefix sums of the budgets (fuel units per target, by scenario index) along the path, as
/// metres of range.
fn budget_prefix(params: &MissionParams, path: &TourPath, budget: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(path.vertex_count());
    let mut sum = 0.0;
    for v in 0..path.vertex_count() {
        out.push(sum);
        if let Some(t) = path.label(v) {
            sum += budget.get(t).copied().unwrap_or(0.0).max(0.0) / params.uav.fuel_per_metre;
        }
    }
    out
}

fn better(a: &Label, b: &Label) -> bool {
    a.segments < b.segments || (a.segments == b.segments && a.ugv_length < b.ugv_length - 1e-9)
}

fn cut(
    params: &MissionParams,
    path: &TourPath,
    start: Pose,
    budget: &[f64],
    limit: HopLimit,
) -> Result<Plan, PlanError> {
    let range = params.uav.range_m();
    let endurance = params.uav.endurance_s();
    let ugv_reach = params.ugv.speed * endurance;
    let spacing = range.min(ugv_reach) / CANDIDATES_PER_RANGE;
    // Counted before any is made: the count is what bounds memory and time.
    let count = path.length() / spacing + path.vertex_count() as f64;
    if count.is_nan() || count > MAX_CANDIDATES as f64 {
        return Err(PlanError::TooManyCandidates {
            length: path.length(),
            spacing,
            range,
            reach: ugv_reach,
            count,
            max: MAX_CANDIDATES,
        });
    }
    let cands = candidates(path, spacing, &budget_prefix(params, path, budget));
    let mut labels: Vec<Option<Label>> = vec![None; cands.len()];
    labels[0] = Some(Label {
        segments: 0,
        ugv_length: 0.0,
        heading: start.heading,
        pred: usize::MAX,
    });
    let take_off = match limit {
        HopLimit::Endurance => None,
        HopLimit::TakeOff { dt } => Some(TakeOff::new(params, dt)),
    };
    let range_limit = range * (1.0 + LIMIT_TOL);
    let time_limit = endurance * (1.0 + LIMIT_TOL);
    let mut window_start = 0;
    for j in 1..cands.len() {
        let cj = cands[j];
        while cj.reach - cands[window_start].reach > range_limit {
            window_start += 1;
        }
        let mut best: Option<Label> = None;
        for i in window_start..j {
            let Some(li) = labels[i] else { continue };
            if best.is_some_and(|b| li.segments + 1 > b.segments) {
                continue; // cannot beat a label with fewer segments
            }
            let ci = cands[i];
            if ci.arc >= cj.arc && ci.first_vertex >= cj.first_vertex {
                continue; // same place: a zero-length segment helps nothing
            }
            // Driving alone, without turning, already takes too long: skip the trigonometry.
            if (cj.point - ci.point).norm() > params.ugv.speed * time_limit {
                continue;
            }
            let m = ugv_motion(&params.ugv, Pose::new(ci.point, li.heading), cj.point);
            if m.time > time_limit
                || take_off.is_some_and(|t| !take_off_allows(&t, &cands, &labels, i, cj.point))
            {
                continue;
            }
            let cand = Label {
                segments: li.segments + 1,
                ugv_length: li.ugv_length + m.distance,
                heading: m.final_heading,
                pred: i,
            };
            if best.as_ref().is_none_or(|b| better(&cand, b)) {
                best = Some(cand);
            }
        }
        labels[j] = best;
    }

    let chain = best_chain(&labels).ok_or_else(|| {
        let reached = labels.iter().rposition(Option::is_some).unwrap_or(0);
        let c = cands[reached];
        PlanError::Infeasible {
            arc: c.arc,
            length: path.length(),
            x: c.point.x,
            y: c.point.y,
            endurance,
        }
    })?;
    Ok(build_plan(params, path, &cands, &chain, start.heading))
}

/// The candidates of the best labelled way to the last one, from the first, or `None` when the
/// last one has no label.
fn best_chain(labels: &[Option<Label>]) -> Option<Vec<usize>> {
    let goal = labels.len() - 1;
    labels[goal]?;
    let mut chain = vec![goal];
    while let Some(l) = labels[*chain.last().expect("non-empty")] {
        if l.pred == usize::MAX {
            break;
        }
        chain.push(l.pred);
    }
    chain.reverse();
    Some(chain)
}

/// Whether the take-off check lets the UGV, at candidate `i` as its label reached it, drive on
/// to `to`. At the start it stands where it reported; at a site the landing UAV may have held it
/// up to a rendezvous radius short, so its heading is as uncertain as that start allows.
fn take_off_allows(
    t: &TakeOff,
    cands: &[Candidate],
    labels: &[Option<Label>],
    i: usize,
    to: Point2<f64>,
) -> bool {
    let Some(l) = labels[i] else { return false };
    let from = cands[i].point;
    if l.pred == usize::MAX {
        return t.ugv_allows(from, l.heading, false, 0.0, to);
    }
    let slop = t.heading_slop(cands[l.pred].point, l.pred != 0, from);
    t.ugv_allows(from, l.heading, true, slop, to)
}

fn build_plan(
    params: &MissionParams,
    path: &TourPath,
    cands: &[Candidate],
    chain: &[usize],
    mut heading: f64,
) -> Plan {
    let range = params.uav.range_m();
    let endurance = params.uav.endurance_s();
    let mut segments = Vec::with_capacity(chain.len() - 1);
    for w in chain.windows(2) {
        let (a, b) = (cands[w[0]], cands[w[1]]);
        let targets: Vec<usize> = (a.first_vertex..b.first_vertex)
            .filter_map(|v| path.label(v))
            .collect();
        let m = ugv_motion(&params.ugv, Pose::new(a.point, heading), b.point);
        heading = m.final_heading;
        let length = b.arc - a.arc;
        segments.push(Segment {
            start: a.point,
            end: b.point,
            targets,
            length,
            slack: range - length,
            ugv_hop: m.distance,
            ugv_time: m.time,
            start_arc: a.arc,
            end_arc: b.arc,
        });
    }
    Plan {
        tour_length: path.length(),
        ugv_length: segments.iter().map(|s| s.ugv_hop).sum(),
        order: path.order(),
        segments,
        uav_range: range,
        uav_endurance: endurance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_like;
    use crate::validate::validate_plan;

    #[test]
    fn short_tour_needs_no_refuel() {
        let p = paper_like(vec![Point2::new(30.0, 25.0), Point2::new(30.0, 30.0)]);
        let plan = plan_mission(&p, SegmentOptions::default()).unwrap();
        assert_eq!(plan.segments.len(), 1);
        assert_eq!(plan.segments[0].targets.len(), 2);
        assert_eq!(plan.ugv_length, 0.0);
        validate_plan(&p, &plan).unwrap();
    }

    #[test]
    fn long_tour_is_cut_within_range() {
        let targets = vec![
            Point2::new(5.0, 5.0),
            Point2::new(45.0, 5.0),
            Point2::new(45.0, 45.0),
            Point2::new(5.0, 45.0),
        ];
        let p = paper_like(targets);
        let plan = plan_mission(&p, SegmentOptions::default()).unwrap();
        // 160 m of square plus the depot spokes: at least 4 tanks of 50 m.
        assert!(plan.segments.len() >= 4, "{}", plan.segments.len());
        for s in &plan.segments {
            assert!(s.length <= 50.0 + 1e-9);
            assert!(s.ugv_time <= 25.0 + 1e-9);
        }
        validate_plan(&p, &plan).unwrap();
    }

    /// Every segment's flight plus its targets' budgets fits a tank, and budgets only ever add
    /// segments.
    #[test]
    fn budgets_are_set_aside_in_every_segment() {
        let targets: Vec<Point2<f64>> = (0..12)
            .map(|i| {
                let a = i as f64 * 0.52;
                Point2::new(25.0 + 18.0 * a.cos(), 25.0 + 18.0 * a.sin())
            })
            .collect();
        let p = paper_like(targets);
        let none = plan_mission(&p, SegmentOptions::default()).unwrap();
        for per_target in [2.0, 6.0, 12.0] {
            let budget = vec![per_target; p.targets.len()];
            let plan = plan_mission_budgeted(&p, SegmentOptions::default(), &budget).unwrap();
            validate_plan(&p, &plan).unwrap();
            for s in &plan.segments {
                let fuel = s.length + per_target * s.targets.len() as f64;
                assert!(fuel <= 50.0 + 1e-9, "{fuel} on {:?}", s.targets);
            }
            assert!(plan.segments.len() >= none.segments.len());
        }
        // The empty budget is the paper's cut.
        assert_eq!(
            plan_mission_budgeted(&p, SegmentOptions::default(), &[]).unwrap(),
            none
        );
    }

    #[test]
    fn what_is_left_is_cut_from_where_the_uav_stands() {
        let p = paper_like(vec![
            Point2::new(5.0, 5.0),
            Point2::new(45.0, 5.0),
            Point2::new(45.0, 45.0),
        ]);
        let start = Pose::new(Point2::new(10.0, 5.0), 0.0);
        let plan = segment_from(&p, start, &[1, 2], &[3.0, 3.0, 3.0], HopLimit::Endurance).unwrap();
        assert_eq!(plan.order, vec![1, 2]);
        assert_eq!(plan.segments[0].start, start.position);
        assert_eq!(plan.segments.last().unwrap().end, p.depot);
        for s in &plan.segments {
            assert!(s.length + 3.0 * s.targets.len() as f64 <= 50.0 + 1e-9);
            assert!(s.ugv_time <= 25.0 + 1e-9);
        }
    }

    #[test]
    fn a_ugv_that_cannot_turn_in_time_is_reported() {
        let mut p = paper_like(vec![Point2::new(45.0, 25.0), Point2::new(45.0, 45.0)]);
        p.ugv.turn_rate = 0.01; // a quarter turn takes 157 s, endurance is 25 s
        p.ugv.heading = std::f64::consts::FRAC_PI_2;
        match plan_mission(&p, SegmentOptions::default()) {
            Err(PlanError::Infeasible { .. }) => {}
            other => panic!("expected infeasible, got {other:?}"),
        }
    }

    #[test]
    fn a_take_off_limited_cut_plans_only_hops_the_take_off_check_flies() {
        // A slow UGV (0.4 m/s: 10 m a tank) on a 40-target tour: every hop is at its limit.
        let targets: Vec<Point2<f64>> = (0..40u32)
            .map(|i| Point2::new((i * 37 % 50) as f64 + 0.5, (i * 23 % 50) as f64 + 0.5))
            .collect();
        let mut p = paper_like(targets);
        p.ugv.speed = 0.4;
        let order = tsp_order(&p, SegmentOptions::default());
        let dt = 0.1;
        let t = TakeOff::new(&p, dt);
        // Whether a UGV held at each site (its heading as the cut drove it) reaches the next.
        let failing_hops = |plan: &Plan| {
            let mut heading = p.ugv.heading;
            let mut failing = 0;
            for (k, s) in plan.segments.iter().enumerate() {
                let slop = match k {
                    0 => 0.0,
                    _ => t.heading_slop(plan.segments[k - 1].start, k > 1, s.start),
                };
                if !t.ugv_allows(s.start, heading, k > 0, slop, s.end) {
                    failing += 1;
                }
                heading = ugv_motion(&p.ugv, Pose::new(s.start, heading), s.end).final_heading;
            }
            failing
        };
        let paper = segment_tour_limited(&p, &order, &[], HopLimit::Endurance).unwrap();
        let online = segment_tour_limited(&p, &order, &[], HopLimit::TakeOff { dt }).unwrap();
        assert!(
            failing_hops(&paper) > 0,
            "the paper's cut meets the check anyway"
        );
        assert_eq!(failing_hops(&online), 0);
        assert!(online.segments.len() >= paper.segments.len());
        validate_plan(&p, &online).unwrap();
    }
}
