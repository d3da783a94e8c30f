//! `tether`'s look ahead before it moves the site on (rule 7 of docs/policies.md).
//!
//! Rule 5 moves the site to the furthest point the UAV and the UGV both reach. Where the UGV is
//! slow, that point can pull the UGV off its line: every hop after starts from a corner, and the
//! landings the move saved come back as hops the UGV takes longer to drive. So before the move,
//! each site the UAV could land on (the current one, and the furthest it reaches on each leg up
//! to the furthest) is scored by the time it predicts to a common point a few tanks ahead: the
//! landing there, then a cut of the tour from it on the current estimates. A nearer site is
//! chosen only when it is predicted `planner.tether_lookahead` seconds sooner than the furthest:
//! the cut is made on estimates, and differences smaller than that are its noise.

use nalgebra::Point2;

use super::OnlinePlanner;
use crate::geometry::Pose;
use crate::policy::hop_limit;
use crate::segment::segment_to;

/// Tanks of budgeted tour past the furthest site the comparison looks: a few segments, enough
/// for the sites' effect on the hops after them to show.
pub const LOOKAHEAD_TANKS: f64 = 3.0;

/// Most targets past the furthest site the comparison looks, whatever the tanks hold: the cuts
/// cost time with every target, and where a tank holds hundreds (large coverage missions) the
/// sites' effect shows within fewer. More than any mission of the studies holds, so there it
/// never binds.
pub const LOOKAHEAD_TARGETS: usize = 100;

/// s of slack on the pruning test, so that rounding in the bound never skips an option the
/// full prediction would have chosen.
const PRUNE_SLACK_S: f64 = 1e-6;

/// A site the UAV could land on: how many of the remaining targets lie before it, where it is,
/// and the ticks the UAV is expected to take to it (flight plus the estimate per target).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SiteOption {
    pub before: usize,
    pub point: Point2<f64>,
    pub uav_ticks: i64,
}

impl OnlinePlanner {
    /// The option to move the site to: `furthest` unless another of `options` (the current
    /// site among them) is predicted at least the lookahead sooner to a common point ahead.
    /// `None` keeps the current site.
    pub(super) fn choose_site(
        &self,
        current: SiteOption,
        options: &[SiteOption],
    ) -> Option<SiteOption> {
        let furthest = *options.last()?;
        let gain = self
            .params
            .planner
            .tether_lookahead(self.params.uav.refuel_time);
        if gain <= 0.0 {
            return Some(furthest);
        }
        let end = self.horizon(furthest.before, furthest.point);
        let far = self.predicted(furthest, end);
        let mut best: Option<(f64, Option<SiteOption>)> = None;
        let nearer = options[..options.len() - 1].iter().map(|&o| (Some(o), o));
        for (choice, o) in std::iter::once((None, current)).chain(nearer) {
            // An option that cannot beat the furthest by the gain needs no cut.
            if far.is_some_and(|f| self.lower_bound(o, end) > f - gain + PRUNE_SLACK_S) {
                continue;
            }
            let Some(t) = self.predicted(o, end) else {
                continue;
            };
            if best.is_none_or(|(b, _)| t < b) {
                best = Some((t, choice));
            }
        }
        match (far, best) {
            (Some(f), Some((t, choice))) if t < f - gain => choice,
            (None, Some((_, choice))) => choice,
            _ => Some(furthest),
        }
    }

    /// The common point the options are compared at: the first remaining target at least
    /// [`LOOKAHEAD_TANKS`] of budgeted tour past `point` (which lies before remaining[`before`])
    /// or [`LOOKAHEAD_TARGETS`] targets on, or the depot. Returns how many remaining targets lie
    /// before it, and the point.
    fn horizon(&self, before: usize, point: Point2<f64>) -> (usize, Point2<f64>) {
        let per_target = self.target_budget() / self.params.uav.fuel_per_metre;
        let reach = LOOKAHEAD_TANKS * self.params.uav.range_m();
        let (mut from, mut flown) = (point, 0.0);
        for i in before..self.cursor.remaining.len() {
            let to = self.cursor.target_pos(i);
            flown += (to - from).norm();
            if flown >= reach || i - before >= LOOKAHEAD_TARGETS {
                return (i, to);
            }
            flown += per_target;
            from = to;
        }
        (self.cursor.remaining.len(), self.params.depot)
    }

    /// s predicted from now until the UAV stands on the UGV at `end`, landing first at the
    /// option's site: the later of the vehicles' arrivals there, then the cut's segments on, each
    /// the longer of the UAV's time (flight and the estimate per target) and the UGV's hop, and a
    /// refuel at every landing before `end`. `None` when no cut reaches `end` from the site.
    fn predicted(&self, o: SiteOption, (last, end): (usize, Point2<f64>)) -> Option<f64> {
        let refuel = self.params.uav.refuel_time;
        let land = self.landing_s(o);
        if (o.point - end).norm() <= crate::ticks::SNAP_M {
            return Some(land);
        }
        let order: Vec<usize> = self
            .cursor
            .remaining
            .range(o.before..last)
            .copied()
            .collect();
        let budget = self.cut_budget(&order);
        let start = Pose::new(o.point, self.ugv_heading_at(o.point));
        let limit = hop_limit(self.policy, self.ticks.dt);
        let plan = segment_to(&self.params, start, &order, end, &budget, limit).ok()?;
        let rest: f64 = plan
            .segments
            .iter()
            .map(|s| {
                self.expected_uav_s(s.length, s.targets.len())
                    .max(s.ugv_time)
            })
            .sum();
        Some(land + refuel * plan.segments.len() as f64 + rest)
    }

    /// s, at most what [`Self::predicted`] gives for `o` (when it gives anything), without a cut:
    /// the landing at the site, then the UAV's flight and processing to `end` alone, and a
    /// refuel for each tank that flight and the cut's budgets need at the fewest.
    fn lower_bound(&self, o: SiteOption, (last, end): (usize, Point2<f64>)) -> f64 {
        let land = self.landing_s(o);
        if (o.point - end).norm() <= crate::ticks::SNAP_M {
            return land;
        }
        let uav = &self.params.uav;
        let mut length = 0.0;
        let mut from = o.point;
        for i in o.before..last {
            let to = self.cursor.target_pos(i);
            length += (to - from).norm();
            from = to;
        }
        length += (end - from).norm();
        let targets = last.saturating_sub(o.before);
        let budget = self.target_budget();
        let tanks = (length + targets as f64 * budget / uav.fuel_per_metre)
            / (uav.range_m() * (1.0 + 1e-9));
        let segments = tanks.ceil().max(1.0);
        land + uav.refuel_time * segments + self.expected_uav_s(length, targets)
    }

    /// s the UAV is expected to take over `length_m` of path with `targets` to process on it:
    /// its flight and the current estimate per target.
    fn expected_uav_s(&self, length_m: f64, targets: usize) -> f64 {
        let uav = &self.params.uav;
        let work = targets as f64 * self.learner.mean() / uav.fuel_per_metre;
        (length_m + work) / uav.speed
    }

    /// s until both vehicles are at the option's site: the later of the UAV's expected and the
    /// UGV's worst-case arrival.
    fn landing_s(&self, o: SiteOption) -> f64 {
        o.uav_ticks.max(self.ugv_arrival(o.point)) as f64 * self.ticks.dt
    }

    /// The UGV's heading on reaching `site` from where it last reported: facing along its drive
    /// there, or as reported when it is already there.
    fn ugv_heading_at(&self, site: Point2<f64>) -> f64 {
        let pose = self.link.ugv().pose;
        let d = site - pose.position;
        if d.norm() <= crate::ticks::SNAP_M {
            pose.heading
        } else {
            d.y.atan2(d.x)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_like;
    use crate::policy::Policy;
    use crate::segment::{SegmentOptions, plan_mission};

    fn planner(lookahead: Option<f64>) -> OnlinePlanner {
        let mut params = paper_like(vec![
            Point2::new(30.0, 25.0),
            Point2::new(35.0, 25.0),
            Point2::new(40.0, 30.0),
            Point2::new(30.0, 35.0),
        ]);
        params.planner.policy = Policy::Tether;
        params.planner.expected_cost = Some(3.0);
        params.planner.tether_lookahead = lookahead;
        let plan = plan_mission(&params, SegmentOptions::default()).expect("plannable");
        OnlinePlanner::new(params, plan, 0.05)
    }

    /// Three sites along the first legs: the current one before the first target, one after
    /// it and one after the second, each `ticks` away.
    fn options(p: &OnlinePlanner, ticks: [i64; 3]) -> (SiteOption, SiteOption, SiteOption) {
        let (a, b) = (p.cursor.target_pos(0), p.cursor.target_pos(1));
        let c = p.cursor.target_pos(2);
        let site = |before, point, uav_ticks| SiteOption {
            before,
            point,
            uav_ticks,
        };
        (
            site(0, a, ticks[0]),
            site(1, a + (b - a) * 0.5, ticks[1]),
            site(2, b + (c - b) * 0.5, ticks[2]),
        )
    }

    #[test]
    fn a_nearer_site_is_chosen_only_when_predicted_the_lookahead_sooner() {
        let p = planner(None);
        assert_eq!(p.choose_site(options(&p, [0; 3]).0, &[]), None);
        // The nearer sites far slower than the furthest: the furthest.
        let (current, near, far) = options(&p, [10_000, 10_000, 60]);
        assert_eq!(p.choose_site(current, &[near, far]), Some(far));
        // The furthest far slower: a nearer one, or staying.
        let (current, near, far) = options(&p, [40, 50, 10_000]);
        assert_ne!(p.choose_site(current, &[near, far]), Some(far));
        // With the look ahead off, the furthest whatever it predicts.
        let off = planner(Some(0.0));
        let (current, near, far) = options(&off, [40, 50, 10_000]);
        assert_eq!(off.choose_site(current, &[near, far]), Some(far));
    }

    #[test]
    fn the_options_are_compared_at_one_point_past_the_furthest() {
        let p = planner(None);
        let (_, near, far) = options(&p, [0; 3]);
        let (last, end) = p.horizon(far.before, far.point);
        assert!(last >= far.before && last <= p.cursor.remaining.len());
        let at_last = match p.cursor.remaining.get(last) {
            Some(_) => p.cursor.target_pos(last),
            None => p.params.depot,
        };
        assert_eq!(end, at_last);
        // Landing at the common point itself predicts just the landing.
        let there = SiteOption {
            before: last,
            point: end,
            uav_ticks: 7,
        };
        let land = 7.max(p.ugv_arrival(end)) as f64 * p.ticks.dt;
        assert_eq!(p.predicted(there, (last, end)), Some(land));
        assert!(p.predicted(near, (last, end)).is_some_and(|t| t > 0.0));
    }
}
