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
use crate::tsp::{self, Euclidean, StopRule};
use crate::ugv_time::ugv_motion;
use nalgebra::Point2;
use thiserror::Error;

/// Candidate spacing: `h = min(U, UGV reach) / CANDIDATES_PER_RANGE`.
pub const CANDIDATES_PER_RANGE: f64 = 64.0;

/// Relative slack on the range and endurance limits that absorbs float rounding only.
const LIMIT_TOL: f64 = 1e-12;

#[derive(Debug, Error, PartialEq)]
pub enum PlanError {
    #[error(transparent)]
    Params(#[from] ParamsError),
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

/// Phase 1 end to end: TSP over depot and targets, then segmentation.
pub fn plan_mission(params: &MissionParams, options: SegmentOptions) -> Result<Plan, PlanError> {
    params.check()?;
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
    let order: Vec<usize> = tour.order[1..].iter().map(|&c| c - 1).collect();
    segment_tour(params, &order)
}

/// Cuts the tour `depot -> order -> depot` into segments (both directions tried).
pub fn segment_tour(params: &MissionParams, order: &[usize]) -> Result<Plan, PlanError> {
    params.check()?;
    let forward = TourPath::new(params.depot, &params.targets, order);
    let backward = forward.reversed();
    let a = cut(params, &forward);
    let b = cut(params, &backward);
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

/// A possible refuel site on the tour.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    /// m along the tour.
    arc: f64,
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

fn candidates(path: &TourPath, spacing: f64) -> Vec<Candidate> {
    let mut out = Vec::new();
    let last = path.vertex_count() - 1;
    for v in 0..last {
        let (a, b) = (path.vertex(v), path.vertex(v + 1));
        let (s0, s1) = (path.vertex_arc(v), path.vertex_arc(v + 1));
        out.push(Candidate {
            arc: s0,
            point: a,
            first_vertex: v,
        });
        let pieces = ((s1 - s0) / spacing).ceil().max(1.0) as usize;
        for j in 1..pieces {
            let f = j as f64 / pieces as f64;
            out.push(Candidate {
                arc: s0 + (s1 - s0) * f,
                point: a + (b - a) * f,
                first_vertex: v + 1,
            });
        }
    }
    out.push(Candidate {
        arc: path.length(),
        point: path.vertex(last),
        first_vertex: last,
    });
    out
}

fn better(a: &Label, b: &Label) -> bool {
    a.segments < b.segments || (a.segments == b.segments && a.ugv_length < b.ugv_length - 1e-9)
}

fn cut(params: &MissionParams, path: &TourPath) -> Result<Plan, PlanError> {
    let range = params.uav.range_m();
    let endurance = params.uav.endurance_s();
    let ugv_reach = params.ugv.speed * endurance;
    let spacing = range.min(ugv_reach) / CANDIDATES_PER_RANGE;
    let cands = candidates(path, spacing);
    let mut labels: Vec<Option<Label>> = vec![None; cands.len()];
    labels[0] = Some(Label {
        segments: 0,
        ugv_length: 0.0,
        heading: params.ugv.heading,
        pred: usize::MAX,
    });
    let range_limit = range * (1.0 + LIMIT_TOL);
    let time_limit = endurance * (1.0 + LIMIT_TOL);
    let mut window_start = 0;
    for j in 1..cands.len() {
        let cj = cands[j];
        while cj.arc - cands[window_start].arc > range_limit {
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
            if m.time > time_limit {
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

    let goal = cands.len() - 1;
    if labels[goal].is_none() {
        let reached = (0..cands.len())
            .rev()
            .find(|&j| labels[j].is_some())
            .unwrap_or(0);
        let c = cands[reached];
        return Err(PlanError::Infeasible {
            arc: c.arc,
            length: path.length(),
            x: c.point.x,
            y: c.point.y,
            endurance,
        });
    }
    let mut chain = vec![goal];
    while let Some(l) = labels[*chain.last().expect("non-empty")] {
        if l.pred == usize::MAX {
            break;
        }
        chain.push(l.pred);
    }
    chain.reverse();
    Ok(build_plan(params, path, &cands, &chain, range, endurance))
}

fn build_plan(
    params: &MissionParams,
    path: &TourPath,
    cands: &[Candidate],
    chain: &[usize],
    range: f64,
    endurance: f64,
) -> Plan {
    let mut segments = Vec::with_capacity(chain.len() - 1);
    let mut heading = params.ugv.heading;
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
}
