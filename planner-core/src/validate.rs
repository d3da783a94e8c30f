//! An independent check of a Phase 1 plan against the mission parameters.
//!
//! It shares nothing with the segmentation but the UGV time-to-go (which by design has one
//! owner): it rebuilds lengths from the segment polylines, tracks the UGV's heading itself, and
//! finds each refuel site's place on the tour from the target order alone.

use crate::geometry::Pose;
use crate::params::MissionParams;
use crate::plan::Plan;
use crate::ugv_time::ugv_motion;
use nalgebra::Point2;
use thiserror::Error;

/// Something wrong with a plan. Segment numbers count from 1, as in the paper (P_1 ... P_K).
#[derive(Debug, Clone, Error, PartialEq)]
pub enum PlanViolation {
    #[error("the plan has no segments")]
    NoSegments,
    #[error("segment 1 starts at ({0:.3}, {1:.3}), not at the depot")]
    WrongStart(f64, f64),
    #[error("the last segment ends at ({0:.3}, {1:.3}), not at the depot")]
    WrongEnd(f64, f64),
    #[error("segment {0} does not start where segment {1} ends")]
    Discontinuous(usize, usize),
    #[error("segment {segment} names target {target}, which does not exist")]
    UnknownTarget { segment: usize, target: usize },
    #[error("target {0} is in no segment")]
    MissingTarget(usize),
    #[error("target {0} is in more than one segment (or twice in one)")]
    DuplicateTarget(usize),
    #[error("the plan's order does not match its segments' targets")]
    OrderMismatch,
    #[error(
        "refuel site {site} at ({x:.3}, {y:.3}) is not on the tour between the targets around it"
    )]
    SiteOffTour { site: usize, x: f64, y: f64 },
    #[error("segment {segment} is {length:.3} m long, over the UAV range of {range:.3} m")]
    OverRange {
        segment: usize,
        length: f64,
        range: f64,
    },
    #[error(
        "segment {segment}: the UGV needs {time:.3} s for its hop, over the UAV endurance of {endurance:.3} s"
    )]
    UgvTooSlow {
        segment: usize,
        time: f64,
        endurance: f64,
    },
    #[error("segment {segment}: reported {field} is {reported}, recomputed {actual}")]
    Misreported {
        segment: usize,
        field: &'static str,
        reported: f64,
        actual: f64,
    },
}

const POINT_TOL: f64 = 1e-6;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1.0)
}

/// Distance (m) from `p` to the closed line segment `a b`, and the position of its foot along it
/// (0 at a, 1 at b).
fn foot(p: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> (f64, f64) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 == 0.0 {
        0.0
    } else {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    };
    ((p - (a + ab * t)).norm(), t)
}

/// Checks every rule a Phase 1 plan must keep; returns all violations found.
pub fn validate_plan(params: &MissionParams, plan: &Plan) -> Result<(), Vec<PlanViolation>> {
    if plan.segments.is_empty() {
        return Err(vec![PlanViolation::NoSegments]);
    }
    let mut v = Vec::new();
    check_endpoints(params, plan, &mut v);
    if check_coverage(params, plan, &mut v) {
        check_sites_on_tour(params, plan, &mut v);
    }
    check_limits(params, plan, &mut v);
    if v.is_empty() { Ok(()) } else { Err(v) }
}

/// The plan starts and ends at the depot and its segments join up.
fn check_endpoints(params: &MissionParams, plan: &Plan, v: &mut Vec<PlanViolation>) {
    let first = plan.segments[0].start;
    if (first - params.depot).norm() > POINT_TOL {
        v.push(PlanViolation::WrongStart(first.x, first.y));
    }
    let last = plan.segments[plan.segments.len() - 1].end;
    if (last - params.depot).norm() > POINT_TOL {
        v.push(PlanViolation::WrongEnd(last.x, last.y));
    }
    for k in 1..plan.segments.len() {
        if (plan.segments[k].start - plan.segments[k - 1].end).norm() > POINT_TOL {
            v.push(PlanViolation::Discontinuous(k + 1, k));
        }
    }
}

/// Every target exactly once, in the plan's order. Returns whether every target it names
/// exists (the tour can then be rebuilt).
fn check_coverage(params: &MissionParams, plan: &Plan, v: &mut Vec<PlanViolation>) -> bool {
    let n = params.targets.len();
    let mut count = vec![0usize; n];
    let mut all_known = true;
    for (k, s) in plan.segments.iter().enumerate() {
        for &t in &s.targets {
            if t >= n {
                v.push(PlanViolation::UnknownTarget {
                    segment: k + 1,
                    target: t,
                });
                all_known = false;
            } else {
                count[t] += 1;
            }
        }
    }
    for (t, &c) in count.iter().enumerate() {
        match c {
            0 => v.push(PlanViolation::MissingTarget(t)),
            1 => {}
            _ => v.push(PlanViolation::DuplicateTarget(t)),
        }
    }
    if !plan
        .segments
        .iter()
        .flat_map(|s| &s.targets)
        .eq(&plan.order)
    {
        v.push(PlanViolation::OrderMismatch);
    }
    all_known
}

/// Each interior site lies on the tour edge between the last target before it and the first
/// after it, and sites on one edge come in order.
fn check_sites_on_tour(params: &MissionParams, plan: &Plan, v: &mut Vec<PlanViolation>) {
    let mut tour: Vec<Point2<f64>> = vec![params.depot];
    tour.extend(
        plan.segments
            .iter()
            .flat_map(|s| &s.targets)
            .map(|&t| params.targets[t]),
    );
    tour.push(params.depot);
    let mut done = 0usize; // targets flown before the site
    let mut previous: Option<(usize, f64)> = None;
    for k in 0..plan.segments.len() - 1 {
        done += plan.segments[k].targets.len();
        let site = plan.segments[k].end;
        let (a, b) = (tour[done], tour[done + 1]);
        let (dist, t) = foot(site, a, b);
        let behind = previous.is_some_and(|(e, pt)| e == done && t + 1e-9 < pt);
        if dist > POINT_TOL || behind {
            v.push(PlanViolation::SiteOffTour {
                site: k + 1,
                x: site.x,
                y: site.y,
            });
        }
        previous = Some((done, t));
    }
}

/// Range, endurance and the figures the plan reports about itself.
fn check_limits(params: &MissionParams, plan: &Plan, v: &mut Vec<PlanViolation>) {
    let range = params.uav.range_m();
    let endurance = params.uav.endurance_s();
    let n = params.targets.len();
    let mut heading = params.ugv.heading;
    let mut tour_length = 0.0;
    let mut ugv_length = 0.0;
    for (k, s) in plan.segments.iter().enumerate() {
        let segment = k + 1;
        let mut length = 0.0;
        let mut at = s.start;
        for &t in s.targets.iter().filter(|&&t| t < n) {
            length += (params.targets[t] - at).norm();
            at = params.targets[t];
        }
        length += (s.end - at).norm();
        if length > range * (1.0 + 1e-9) {
            v.push(PlanViolation::OverRange {
                segment,
                length,
                range,
            });
        }
        let m = ugv_motion(&params.ugv, Pose::new(s.start, heading), s.end);
        heading = m.final_heading;
        if m.time > endurance * (1.0 + 1e-9) {
            v.push(PlanViolation::UgvTooSlow {
                segment,
                time: m.time,
                endurance,
            });
        }
        let reported = [
            ("length", s.length, length),
            ("slack", s.slack, range - length),
            ("ugv_hop", s.ugv_hop, m.distance),
            ("ugv_time", s.ugv_time, m.time),
        ];
        misreported(segment, &reported, v);
        tour_length += length;
        ugv_length += m.distance;
    }
    let totals = [
        ("tour_length", plan.tour_length, tour_length),
        ("ugv_length", plan.ugv_length, ugv_length),
    ];
    misreported(0, &totals, v);
}

/// (field, reported, actual) figures of `segment` (0: the whole plan) that disagree.
fn misreported(segment: usize, figures: &[(&'static str, f64, f64)], v: &mut Vec<PlanViolation>) {
    for &(field, reported, actual) in figures {
        if !close(reported, actual) {
            v.push(PlanViolation::Misreported {
                segment,
                field,
                reported,
                actual,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_like;
    use crate::segment::{SegmentOptions, plan_mission};

    fn params() -> MissionParams {
        paper_like(vec![
            Point2::new(5.0, 40.0),
            Point2::new(12.0, 8.0),
            Point2::new(40.0, 10.0),
            Point2::new(44.0, 42.0),
            Point2::new(25.0, 47.0),
            Point2::new(3.0, 22.0),
        ])
    }

    fn good() -> (MissionParams, Plan) {
        let p = params();
        let plan = plan_mission(&p, SegmentOptions::default()).unwrap();
        assert!(plan.segments.len() >= 3);
        (p, plan)
    }

    fn rejects(p: &MissionParams, plan: &Plan, pred: impl Fn(&PlanViolation) -> bool) {
        let errs = validate_plan(p, plan).expect_err("the broken plan must be rejected");
        assert!(errs.iter().any(pred), "{errs:?}");
    }

    #[test]
    fn the_planner_output_passes() {
        let (p, plan) = good();
        validate_plan(&p, &plan).unwrap();
    }

    #[test]
    fn segment_over_range() {
        let (mut p, plan) = good();
        p.uav.fuel_capacity = 20.0; // the plan was cut for 50 m
        rejects(&p, &plan, |e| matches!(e, PlanViolation::OverRange { .. }));
    }

    #[test]
    fn ugv_hop_too_long() {
        let (mut p, plan) = good();
        p.ugv.speed = 0.05;
        rejects(&p, &plan, |e| matches!(e, PlanViolation::UgvTooSlow { .. }));
    }

    #[test]
    fn missing_and_duplicated_targets() {
        let (p, mut plan) = good();
        let k = plan
            .segments
            .iter()
            .position(|s| !s.targets.is_empty())
            .unwrap();
        let t = plan.segments[k].targets.remove(0);
        rejects(&p, &plan, |e| *e == PlanViolation::MissingTarget(t));
        let (p, mut plan) = good();
        let k = plan
            .segments
            .iter()
            .position(|s| !s.targets.is_empty())
            .unwrap();
        let t = plan.segments[k].targets[0];
        plan.segments[k].targets.push(t);
        rejects(&p, &plan, |e| *e == PlanViolation::DuplicateTarget(t));
        let (p, mut plan) = good();
        plan.segments[0].targets.push(99);
        rejects(&p, &plan, |e| {
            matches!(e, PlanViolation::UnknownTarget { target: 99, .. })
        });
    }

    #[test]
    fn moved_site_and_broken_chain() {
        let (p, mut plan) = good();
        plan.segments[0].end.x += 3.0;
        plan.segments[1].start = plan.segments[0].end;
        rejects(&p, &plan, |e| {
            matches!(e, PlanViolation::SiteOffTour { site: 1, .. })
        });
        let (p, mut plan) = good();
        plan.segments[1].start.y += 1.0;
        rejects(&p, &plan, |e| *e == PlanViolation::Discontinuous(2, 1));
        let (p, mut plan) = good();
        plan.segments[0].start = Point2::new(0.0, 0.0);
        rejects(&p, &plan, |e| matches!(e, PlanViolation::WrongStart(..)));
    }

    #[test]
    fn misreported_figures() {
        let (p, mut plan) = good();
        plan.segments[0].slack += 1.0;
        rejects(&p, &plan, |e| {
            matches!(e, PlanViolation::Misreported { field: "slack", .. })
        });
        let (p, mut plan) = good();
        plan.tour_length *= 0.9;
        rejects(&p, &plan, |e| {
            matches!(
                e,
                PlanViolation::Misreported {
                    field: "tour_length",
                    ..
                }
            )
        });
    }
}
