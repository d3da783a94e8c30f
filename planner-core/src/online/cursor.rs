//! Where the UAV is along the tour: the targets left in tour order, how many of them the current
//! segment holds, the current refuel site, and the plan the next sites come from (Phase 1's, or
//! `tether`'s latest re-cut of the tour ahead). Every flight count along the segment is here.

use super::{AT_POINT_M, PlannedSegment, TickModel};
use crate::params::MissionParams;
use crate::plan::Plan;
use nalgebra::Point2;
use std::collections::VecDeque;

#[derive(Debug, Clone)]
pub(super) struct SegmentCursor {
    targets: Vec<Point2<f64>>,
    depot: Point2<f64>,
    ticks: TickModel,
    /// The plan the next sites come from.
    plan: Plan,
    /// Target -> its position in the plan's order.
    tour_pos: Vec<usize>,
    /// Targets in the plan's segments 0..=p, for each p.
    plan_counts: Vec<usize>,
    /// The plan's segment whose end is the next segment's planned site.
    next_plan: usize,
    /// Targets not yet processed or given up, in tour order.
    pub remaining: VecDeque<usize>,
    /// How many of `remaining` (from the front) the current segment holds.
    pub in_segment: usize,
    /// `prefix[a]`: flight ticks from remaining[0] to remaining[a - 1] (a >= 1).
    prefix: Vec<i64>,
    pub site: Point2<f64>,
    pub site_seq: u64,
    pub segment: u32,
}

impl SegmentCursor {
    pub fn new(params: &MissionParams, plan: Plan, ticks: TickModel) -> Self {
        let mut tour_pos = vec![usize::MAX; params.targets.len()];
        let mut plan_counts = Vec::with_capacity(plan.segments.len());
        index_plan(&plan, &mut tour_pos, &mut plan_counts);
        Self {
            targets: params.targets.clone(),
            depot: params.depot,
            ticks,
            remaining: plan.order.iter().copied().collect(),
            plan,
            tour_pos,
            plan_counts,
            next_plan: 0,
            in_segment: 0,
            prefix: vec![0, 0],
            site: params.depot,
            site_seq: 0,
            segment: 0,
        }
    }

    /// Where remaining target `i` is.
    pub fn target_pos(&self, i: usize) -> Point2<f64> {
        self.targets[self.remaining[i]]
    }

    /// The current segment holds the first `a` remaining targets.
    pub fn hold(&mut self, a: usize) {
        self.in_segment = a;
        self.rebuild_prefix();
    }

    /// The segment is cut short after its first `a` targets (`a` <= what it held).
    pub fn cut_to(&mut self, a: usize) {
        self.in_segment = a;
        self.prefix.truncate(a + 1);
    }

    /// The front target is done.
    pub fn pop_front(&mut self) {
        self.remaining.pop_front();
        self.in_segment -= 1;
        self.rebuild_prefix();
    }

    fn rebuild_prefix(&mut self) {
        self.prefix.clear();
        self.prefix.push(0);
        self.prefix.push(0);
        for a in 1..self.in_segment {
            let leg = (self.target_pos(a) - self.target_pos(a - 1)).norm();
            let next = self.prefix[a] + self.ticks.flight(leg);
            self.prefix.push(next);
        }
    }

    /// Flight ticks from `x` through the segment's targets to `site`.
    pub fn path_ticks_to(&self, x: Point2<f64>, site: Point2<f64>) -> i64 {
        let a = self.in_segment;
        if a == 0 {
            return self.ticks.flight((site - x).norm());
        }
        self.ticks.flight((self.target_pos(0) - x).norm())
            + self.prefix[a]
            + self.ticks.flight((site - self.target_pos(a - 1)).norm())
    }

    /// The furthest point along the segment (from the front target on) that `budget` flight
    /// ticks reach, and how many targets lie before it.
    pub fn reach(&self, budget: i64) -> (usize, Point2<f64>) {
        let a = self.prefix[1..=self.in_segment].partition_point(|&p| p <= budget);
        let from = self.target_pos(a - 1);
        let to = if a == self.in_segment {
            self.site
        } else {
            self.target_pos(a)
        };
        let room = (budget - self.prefix[a]) as f64 * self.ticks.step_m;
        let leg = to - from;
        let len = leg.norm();
        let point = if len > 0.0 {
            from + leg * (room.min(len) / len)
        } else {
            from
        };
        (a, point)
    }

    /// The next planned site ahead of `x`: how many remaining targets lie before it, the point
    /// on the current path (projected, in case given-up targets changed the edges), and the
    /// plan's segment it ends (`None`: past the last one, so the depot).
    pub fn next_planned_site(&self, x: Point2<f64>) -> (usize, Point2<f64>, Option<usize>) {
        let m = self.remaining.len();
        for p in self.next_plan..self.plan.segments.len() {
            let before = self
                .remaining
                .partition_point(|&t| self.tour_pos[t] < self.plan_counts[p]);
            let from = if before == 0 {
                x
            } else {
                self.target_pos(before - 1)
            };
            let to = if before == m {
                self.depot
            } else {
                self.target_pos(before)
            };
            let point = project(self.plan.segments[p].end, from, to);
            // A site where the UAV already is gives no progress: take the next one.
            if before > 0 || (point - x).norm() > AT_POINT_M {
                return (before, point, Some(p));
            }
        }
        (m, self.depot, None)
    }

    /// The segment took its site from the plan's segment `planned` (`None`: not from the
    /// plan; `retry`: on an abandoned target, which leaves the plan's cursor where it was).
    pub fn advance_plan(&mut self, planned: Option<usize>, retry: bool) {
        if let Some(p) = planned {
            self.next_plan = p + 1;
        } else if !retry {
            self.next_plan = self.plan.segments.len();
        }
    }

    /// The tour ahead was cut afresh: the next sites come from `plan`.
    pub fn replace_plan(&mut self, plan: Plan) {
        index_plan(&plan, &mut self.tour_pos, &mut self.plan_counts);
        self.plan = plan;
        self.next_plan = 0;
    }

    /// Walks back from `site` along the path (x -> targets -> site), one tick of flight at a
    /// time, to the furthest point that `fits`. A point must lie strictly ahead of `x`.
    pub fn furthest_feasible(
        &self,
        x: Point2<f64>,
        site: Point2<f64>,
        fits: &dyn Fn(&SegmentCursor, Point2<f64>) -> bool,
    ) -> Option<(usize, Point2<f64>)> {
        // Waypoints: x, the segment's targets, the site. Leg l holds `l` targets before it.
        let mut way = Vec::with_capacity(self.in_segment + 2);
        way.push(x);
        way.extend((0..self.in_segment).map(|i| self.target_pos(i)));
        way.push(site);
        let mut probe = self.clone();
        for l in (0..way.len() - 1).rev() {
            let (from, to) = (way[l], way[l + 1]);
            let len = (to - from).norm();
            probe.hold(l);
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
    pub fn outlook(&self, x: Point2<f64>) -> Vec<PlannedSegment> {
        let mut out = vec![PlannedSegment {
            segment: self.segment,
            start: x,
            end: self.site,
            targets: self
                .remaining
                .iter()
                .take(self.in_segment)
                .copied()
                .collect(),
        }];
        let mut cursor = self.in_segment;
        let mut start = self.site;
        let mut k = self.segment;
        for p in self.next_plan..self.plan.segments.len() {
            let upto = self
                .remaining
                .partition_point(|&t| self.tour_pos[t] < self.plan_counts[p])
                .max(cursor);
            k += 1;
            let end = self.plan.segments[p].end;
            out.push(PlannedSegment {
                segment: k,
                start,
                end,
                targets: self.remaining.range(cursor..upto).copied().collect(),
            });
            cursor = upto;
            start = end;
        }
        if cursor < self.remaining.len() || (start - self.depot).norm() > AT_POINT_M {
            out.push(PlannedSegment {
                segment: k + 1,
                start,
                end: self.depot,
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
