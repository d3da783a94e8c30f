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
    in_segment: usize,
    /// `along[i]`, for each of the segment's targets: flight ticks from an arbitrary origin to
    /// remaining[i] along the tour, so ticks between two of them are a difference. Finishing
    /// the front target pops one entry and cutting the segment truncates, so neither costs
    /// more with a longer segment.
    along: VecDeque<i64>,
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
            along: VecDeque::new(),
            site: params.depot,
            site_seq: 0,
            segment: 0,
        }
    }

    /// Where remaining target `i` is.
    pub fn target_pos(&self, i: usize) -> Point2<f64> {
        self.targets[self.remaining[i]]
    }

    /// How many of `remaining` (from the front) the current segment holds.
    pub fn in_segment(&self) -> usize {
        self.in_segment
    }

    /// The current segment holds the first `a` remaining targets. Costs only the legs it adds.
    pub fn hold(&mut self, a: usize) {
        self.in_segment = a;
        self.along.truncate(a);
        if a > 0 && self.along.is_empty() {
            self.along.push_back(0);
        }
        for i in self.along.len()..a {
            let leg = (self.target_pos(i) - self.target_pos(i - 1)).norm();
            let next = self.along[i - 1] + self.ticks.flight(leg);
            self.along.push_back(next);
        }
    }

    /// The front target is done.
    pub fn pop_front(&mut self) {
        self.remaining.pop_front();
        self.in_segment -= 1;
        self.along.pop_front();
    }

    /// The front target is given up while no segment holds it (at a take-off).
    pub fn give_up_front(&mut self) -> Option<usize> {
        debug_assert_eq!(
            self.in_segment, 0,
            "a target is given up only between segments"
        );
        self.hold(0);
        self.remaining.pop_front()
    }

    /// Flight ticks along the tour from remaining[0] to remaining[a - 1] (`a` >= 1, within the
    /// segment).
    fn prefix(&self, a: usize) -> i64 {
        self.along[a - 1] - self.along[0]
    }

    /// Flight ticks from `x` through the segment's targets to `site`.
    pub fn path_ticks_to(&self, x: Point2<f64>, site: Point2<f64>) -> i64 {
        self.path_ticks_through(self.in_segment, x, site)
    }

    /// Flight ticks from `x` through the segment's first `a` targets to `site`.
    pub fn path_ticks_through(&self, a: usize, x: Point2<f64>, site: Point2<f64>) -> i64 {
        if a == 0 {
            return self.ticks.flight((site - x).norm());
        }
        self.ticks.flight((self.target_pos(0) - x).norm())
            + self.prefix(a)
            + self.ticks.flight((site - self.target_pos(a - 1)).norm())
    }

    /// The furthest point along the segment (from the front target on) that `budget` flight
    /// ticks reach, and how many targets lie before it.
    pub fn reach(&self, budget: i64) -> (usize, Point2<f64>) {
        let origin = self.along[0];
        let a = self.along.partition_point(|&p| p - origin <= budget);
        let from = self.target_pos(a - 1);
        let to = if a == self.in_segment {
            self.site
        } else {
            self.target_pos(a)
        };
        let room = (budget - self.prefix(a)) as f64 * self.ticks.step_m;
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
    /// time, to the furthest point that `fits` (called with the number of targets before the
    /// point, and the point). A point must lie strictly ahead of `x`. Points more than
    /// `max_ticks` of flight from `x` are known not to fit and are passed over without a call:
    /// flight ticks only grow along the path, so a whole leg, or a leg's tail, is skipped at
    /// once, and a take-off far behind its planned site costs no more than the legs between.
    pub fn furthest_feasible(
        &self,
        x: Point2<f64>,
        site: Point2<f64>,
        max_ticks: i64,
        fits: &dyn Fn(usize, Point2<f64>) -> bool,
    ) -> Option<(usize, Point2<f64>)> {
        let way = |l: usize| match l {
            0 => x,
            l if l <= self.in_segment => self.target_pos(l - 1),
            _ => site,
        };
        // Leg l runs from way(l) to way(l + 1) with l targets before it.
        for l in (0..=self.in_segment).rev() {
            let (from, to) = (way(l), way(l + 1));
            if self.path_ticks_through(l, x, from) > max_ticks {
                continue;
            }
            let len = (to - from).norm();
            let point = |j: i64| self.tick_point(from, to, len, j);
            let steps = self.ticks.flight(len);
            // The furthest step still within `max_ticks` (binary search: ticks grow with j).
            let (mut lo, mut hi) = (0, steps);
            while lo < hi {
                let mid = (lo + hi + 1) / 2;
                if self.path_ticks_through(l, x, point(mid)) <= max_ticks {
                    lo = mid;
                } else {
                    hi = mid - 1;
                }
            }
            for j in (1..=lo).rev() {
                if fits(l, point(j)) {
                    return Some((l, point(j)));
                }
            }
            // The leg's start itself: a target (l >= 1) processed before landing on it.
            if l >= 1 && fits(l, from) {
                return Some((l, from));
            }
        }
        None
    }

    /// Walks on from the site along the tour (through the targets after the segment, toward
    /// the depot), one tick of flight at a time, and returns, for every leg that has one, the
    /// furthest point beyond the site that the UAV at `x` reaches within `max_ticks`, counting
    /// `work` ticks for every target before the point that it has not processed (the segment's
    /// and those it would take on), and that `fits` (given the point and those budgeted ticks
    /// to it: flight plus work): how many targets lie before it, the point and those ticks,
    /// nearest first. Empty when nothing beyond the site qualifies. Stops at the first leg the
    /// UAV cannot start.
    pub fn ahead_per_leg(
        &self,
        x: Point2<f64>,
        max_ticks: i64,
        work: i64,
        fits: &dyn Fn(Point2<f64>, i64) -> bool,
    ) -> Vec<(usize, Point2<f64>, i64)> {
        let m = self.remaining.len();
        let a0 = self.in_segment;
        let way = |l: usize| if l == 0 { x } else { self.target_pos(l - 1) };
        // Flight ticks from x to the start of leg l (leg l ends at target l, or the depot).
        let mut flown = self.path_ticks_through(a0, x, way(a0));
        let mut best = Vec::new();
        for l in a0..=m {
            let (from, to) = (
                way(l),
                if l < m {
                    self.target_pos(l)
                } else {
                    self.depot
                },
            );
            let room = max_ticks - flown - l as i64 * work;
            if room < 0 {
                break;
            }
            let len = (to - from).norm();
            // Points on the leg before the site are not ahead of it.
            let skip = if l == a0 {
                (self.site - from).norm()
            } else {
                -1.0
            };
            let steps = self.ticks.flight(len).min(room);
            for j in (1..=steps).rev() {
                if (j as f64 * self.ticks.step_m).min(len) <= skip + AT_POINT_M {
                    break;
                }
                let p = self.tick_point(from, to, len, j);
                let ticks = flown + l as i64 * work + j;
                if fits(p, ticks) {
                    best.push((l, p, ticks));
                    break;
                }
            }
            if l < m {
                flown += self.ticks.flight(len);
            }
        }
        best
    }

    /// The point `j` ticks of flight along the leg `from -> to` (`len` metres long; its end once
    /// `j` ticks reach it).
    fn tick_point(&self, from: Point2<f64>, to: Point2<f64>, len: f64, j: i64) -> Point2<f64> {
        from + (to - from) * ((j as f64 * self.ticks.step_m).min(len) / len)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_like;
    use crate::segment::{SegmentOptions, plan_mission};
    use proptest::prelude::*;

    fn cursor(points: &[(f64, f64)]) -> SegmentCursor {
        let params = paper_like(points.iter().map(|&(x, y)| Point2::new(x, y)).collect());
        let plan = plan_mission(&params, SegmentOptions::default()).expect("plannable");
        SegmentCursor::new(&params, plan, TickModel::new(&params.uav, 0.05))
    }

    /// Flight ticks through the first `a` targets, leg by leg from scratch.
    fn direct(c: &SegmentCursor, a: usize, x: Point2<f64>, site: Point2<f64>) -> i64 {
        let mut way = vec![x];
        way.extend((0..a).map(|i| c.target_pos(i)));
        way.push(site);
        way.windows(2)
            .map(|w| c.ticks.flight((w[1] - w[0]).norm()))
            .sum()
    }

    /// The walk back without pruning: every tick of every leg, from the far end.
    fn walk_all(
        c: &SegmentCursor,
        x: Point2<f64>,
        site: Point2<f64>,
        fits: &dyn Fn(usize, Point2<f64>) -> bool,
    ) -> Option<(usize, Point2<f64>)> {
        let mut way = vec![x];
        way.extend((0..c.in_segment).map(|i| c.target_pos(i)));
        way.push(site);
        for l in (0..way.len() - 1).rev() {
            let (from, to) = (way[l], way[l + 1]);
            let len = (to - from).norm();
            for j in (1..=c.ticks.flight(len)).rev() {
                let p = from + (to - from) * ((j as f64 * c.ticks.step_m).min(len) / len);
                if fits(l, p) {
                    return Some((l, p));
                }
            }
            if l >= 1 && fits(l, from) {
                return Some((l, from));
            }
        }
        None
    }

    /// The walk on without shortcuts: every tick of every leg from the site to the depot.
    fn ahead_all(
        c: &SegmentCursor,
        x: Point2<f64>,
        max_ticks: i64,
        work: i64,
        fits: &dyn Fn(Point2<f64>, i64) -> bool,
    ) -> Vec<(usize, Point2<f64>, i64)> {
        let m = c.remaining.len();
        let mut way = vec![x];
        way.extend((0..m).map(|i| c.target_pos(i)));
        way.push(c.depot);
        let mut best = Vec::new();
        for l in c.in_segment..=m {
            let (from, to) = (way[l], way[l + 1]);
            let mut on_leg = None;
            let len = (to - from).norm();
            for j in 1..=c.ticks.flight(len) {
                let d = (j as f64 * c.ticks.step_m).min(len);
                let p = from + (to - from) * (d / len);
                let ahead = l > c.in_segment || d > (c.site - from).norm() + AT_POINT_M;
                let mut k: Vec<Point2<f64>> = way[..=l].to_vec();
                k.push(p);
                let flown: i64 = k
                    .windows(2)
                    .map(|w| c.ticks.flight((w[1] - w[0]).norm()))
                    .sum();
                let used = flown + l as i64 * work;
                if ahead && used <= max_ticks && fits(p, used) {
                    on_leg = Some((l, p, used));
                }
            }
            best.extend(on_leg);
        }
        best
    }

    proptest! {
        /// The walk on from the site finds on every leg the furthest point a full scan finds.
        #[test]
        fn the_walk_on_finds_on_every_leg_the_furthest_point_a_full_scan_finds(
            points in prop::collection::vec((0.0..50.0f64, 0.0..50.0f64), 2..8),
            hold in 0usize..8,
            max_ticks in 0i64..700,
            work in 0i64..60,
            ugv_every in 1usize..5,
        ) {
            let mut c = cursor(&points);
            c.hold(hold.min(c.remaining.len()));
            let x = Point2::new(25.0, 25.0);
            // A site on the leg after the segment's targets, a third of the way along.
            let a = c.in_segment;
            let from = if a == 0 { x } else { c.target_pos(a - 1) };
            let to = if a < c.remaining.len() { c.target_pos(a) } else { c.depot };
            c.site = from + (to - from) / 3.0;
            let fits = |p: Point2<f64>, used: i64| used % 3 != 1 && ((p.x * 5.0 + p.y * 11.0) as usize).is_multiple_of(ugv_every);
            prop_assert_eq!(
                c.ahead_per_leg(x, max_ticks, work, &fits),
                ahead_all(&c, x, max_ticks, work, &fits)
            );
        }

        /// Holding, cutting and finishing targets in any order leaves the tick counts equal to
        /// a count from scratch, and the pruned walk back finds what the full one finds.
        #[test]
        fn counts_and_walk_back_match_a_count_from_scratch(
            points in prop::collection::vec((0.0..50.0f64, 0.0..50.0f64), 2..12),
            ops in prop::collection::vec((0usize..3, 0usize..12), 1..20),
            max_ticks in 0i64..600,
            ugv_every in 1usize..7,
        ) {
            let mut c = cursor(&points);
            let x = Point2::new(25.0, 25.0);
            for (op, k) in ops {
                match op {
                    0 => c.hold(k.min(c.remaining.len())),
                    1 => c.hold(k.min(c.in_segment)),
                    _ if c.in_segment > 0 => c.pop_front(),
                    _ => {}
                }
                let site = c.site;
                for a in 0..=c.in_segment {
                    prop_assert_eq!(c.path_ticks_through(a, x, site), direct(&c, a, x, site));
                }
                if c.in_segment > 0 {
                    let (a, _) = c.reach(max_ticks);
                    let first = (1..=c.in_segment).filter(|&b| c.prefix(b) <= max_ticks).count();
                    prop_assert_eq!(a, first);
                }
                // A fit that knows the UAV bound and an arbitrary other condition.
                let fits = |a: usize, p: Point2<f64>| {
                    c.path_ticks_through(a, x, p) <= max_ticks
                        && ((p.x * 7.0 + p.y * 3.0) as usize).is_multiple_of(ugv_every)
                };
                prop_assert_eq!(
                    c.furthest_feasible(x, site, max_ticks, &fits),
                    walk_all(&c, x, site, &fits)
                );
            }
        }
    }
}
