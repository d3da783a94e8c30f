//! The best mission time on a fixed tour with the true costs: a reference every study reports,
//! never a policy (it reads the hidden costs, like `clairvoyant`).
//!
//! Refuel sites are chosen among candidates on the tour — points at most `spacing_m` apart along
//! every edge, and each target twice, before and after its processing — and a dynamic programme
//! over them in tour order minimises the mission's ticks. A segment between consecutive sites
//! takes the larger of the UAV's ticks (each leg and each processing rounded up to whole ticks,
//! as the world flies them) and the UGV's (its rotate-then-drive time-to-go from its arrival
//! heading until it is within `rendezvous_radius` of the site, where the UAV may land, plus the
//! radio's declared `max_delay`, rounded up; the next hop is timed from the site); a UAV that arrives first hovers
//! and burns, so the segment's fuel is its ticks' burn, and the tick that would reach the
//! reserve is never flown. Each stop adds the refuel ticks; both vehicles end at the depot, where
//! the UAV lands once within the rendezvous radius of the waiting UGV. A segment must also pass
//! the online planner's own take-off check (`crate::take_off`), which bounds the UGV more strictly
//! than the time counted here: a site the planner would move back at take-off is never chosen,
//! so the optimum is a plan the string model flies as it is.
//!
//! The UGV's heading on arrival depends on the site it came from, so each candidate keeps a
//! set of labels (ticks, heading). A label is dropped only when another reaches the same
//! candidate no later, even after rotating to the dropped label's heading (headings taken modulo
//! pi: the UGV drives either way); when the UGV never binds the fuel limit this loses nothing,
//! and `tests` check the programme against brute force over every set of sites.

use crate::geometry::Pose;
use crate::params::MissionParams;
use crate::path::TourPath;
use crate::plan::{Plan, Segment};
use crate::take_off::{self, TakeOff};
use crate::tick_grid::ticks_covering;
use crate::ugv_time::ugv_motion;
use nalgebra::Point2;
use std::f64::consts::PI;
use thiserror::Error;

/// m, the default candidate spacing along each edge.
pub const DEFAULT_SPACING_M: f64 = 0.25;

/// Most candidates one direction of the programme may hold: beyond this a tour is too long for
/// the spacing (refused, not planned in gigabytes).
pub const MAX_CANDIDATES: usize = 400_000;

/// Relative slack on the fuel limit that absorbs float rounding only.
const LIMIT_TOL: f64 = 1e-9;

#[derive(Debug, Error, PartialEq)]
pub enum OptimumError {
    #[error("optimum: {0}")]
    Input(String),
    #[error("optimum: no choice of refuel sites flies this tour within one tank per segment")]
    Infeasible,
}

/// How the programme runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimumOptions {
    /// m, the largest gap between candidates along an edge.
    pub spacing_m: f64,
    /// s per tick.
    pub dt: f64,
}

/// A refuel site of the optimum, in flying order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimumSite {
    /// m
    pub point: Point2<f64>,
    /// m along the tour as flown.
    pub arc: f64,
    /// Targets processed before the UAV lands here (from the start of the tour).
    pub targets_before: usize,
}

/// The optimum on one tour.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    /// s: `ticks * dt`.
    pub mission_time: f64,
    pub ticks: u64,
    /// The sites between take-off and the final landing at the depot.
    pub sites: Vec<OptimumSite>,
    /// The targets in the order flown (the tour given, or reversed).
    pub order: Vec<usize>,
}

/// s, the physical lower bound on any mission over a tour of `tour_length_m` with `costs`
/// (fuel units): all fuel burnt at the burn rate, plus a refuel for every tank beyond the first.
/// It counts the whole tour: a UAV landing at home within the rendezvous radius can beat it by
/// up to radius / speed.
pub fn lower_bound(params: &MissionParams, tour_length_m: f64, costs: &[f64]) -> f64 {
    let u = &params.uav;
    let fuel = tour_length_m * u.fuel_per_metre + costs.iter().sum::<f64>();
    let tanks = (fuel / u.usable_fuel()).ceil().max(1.0);
    fuel / u.burn_rate() + (tanks - 1.0) * u.refuel_time
}

/// The optimum over the tour `depot -> order -> depot`, flown either way, with `costs[t]` the
/// true cost of target `t` (fuel units). The tour given the other way round gives the same.
pub fn optimum(
    params: &MissionParams,
    order: &[usize],
    costs: &[f64],
    options: OptimumOptions,
) -> Result<Optimum, OptimumError> {
    check(params, order, costs, options)?;
    // One way round, whichever way the tour is given, so both give the same optimum bit for
    // bit (arcs summed the other way round differ in the last bits).
    let canonical: Vec<usize> = if order.first() > order.last() {
        order.iter().rev().copied().collect()
    } else {
        order.to_vec()
    };
    let forward = TourPath::new(params.depot, &params.targets, &canonical);
    let backward = forward.reversed();
    let a = Programme::new(params, &forward, costs, options)?.solve();
    let b = Programme::new(params, &backward, costs, options)?.solve();
    match (a, b) {
        (Some(a), Some(b)) => Ok(if b.ticks < a.ticks { b } else { a }),
        (Some(x), None) | (None, Some(x)) => Ok(x),
        (None, None) => Err(OptimumError::Infeasible),
    }
}

/// The optimum as a Phase 1 plan over its tour: its sites as the segments' ends, each
/// segment's targets those processed between its ends. `None` when a segment would have no
/// length (a landing just before and just after one target), which the online planner does not
/// fly.
pub fn plan_of(params: &MissionParams, x: &Optimum) -> Option<Plan> {
    let path = TourPath::new(params.depot, &params.targets, &x.order);
    let end = OptimumSite {
        point: params.depot,
        arc: path.length(),
        targets_before: x.order.len(),
    };
    let start = OptimumSite {
        point: params.depot,
        arc: 0.0,
        targets_before: 0,
    };
    let mut heading = params.ugv.heading;
    let mut segments = Vec::with_capacity(x.sites.len() + 1);
    let stops: Vec<OptimumSite> = std::iter::once(start)
        .chain(x.sites.iter().copied())
        .chain([end])
        .collect();
    for w in stops.windows(2) {
        let (a, b) = (w[0], w[1]);
        let length = b.arc - a.arc;
        if length <= 0.0 {
            return None;
        }
        let m = ugv_motion(&params.ugv, Pose::new(a.point, heading), b.point);
        heading = m.final_heading;
        segments.push(Segment {
            start: a.point,
            end: b.point,
            targets: x.order[a.targets_before..b.targets_before].to_vec(),
            length,
            slack: params.uav.range_m() - length,
            ugv_hop: m.distance,
            ugv_time: m.time,
            start_arc: a.arc,
            end_arc: b.arc,
        });
    }
    Some(Plan {
        tour_length: path.length(),
        ugv_length: segments.iter().map(|s| s.ugv_hop).sum(),
        order: x.order.clone(),
        segments,
        uav_range: params.uav.range_m(),
        uav_endurance: params.uav.endurance_s(),
    })
}

fn check(
    params: &MissionParams,
    order: &[usize],
    costs: &[f64],
    o: OptimumOptions,
) -> Result<(), OptimumError> {
    let bad = |m: String| Err(OptimumError::Input(m));
    if !(o.spacing_m.is_finite() && o.spacing_m > 0.0) {
        return bad(format!(
            "spacing {} m is not a positive length",
            o.spacing_m
        ));
    }
    if !(o.dt.is_finite() && o.dt > 0.0) {
        return bad(format!("dt {} s is not a positive time", o.dt));
    }
    if costs.len() != params.targets.len() {
        return bad(format!(
            "{} costs for {} targets",
            costs.len(),
            params.targets.len()
        ));
    }
    if let Some(c) = costs.iter().find(|c| !(c.is_finite() && **c >= 0.0)) {
        return bad(format!("cost {c} is not a non-negative fuel amount"));
    }
    if order.iter().any(|&t| t >= params.targets.len()) {
        return bad("the tour names a target that does not exist".into());
    }
    Ok(())
}

/// A candidate site: on edge `vertex -> vertex + 1`, `offset` metres in; at `offset` 0 the
/// target at `vertex` is processed before a landing here when `done`.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    vertex: usize,
    offset: f64,
    done: bool,
    point: Point2<f64>,
}

/// One way to reach a candidate: ticks since take-off from the depot, the UGV's heading there,
/// whether the landing UAV stopped it short of the site, and where it came from (candidate,
/// label) for the sites.
#[derive(Debug, Clone, Copy)]
struct Label {
    ticks: u64,
    heading: f64,
    /// rad, the heading modulo pi (0..pi): the UGV drives either way.
    axis: f64,
    /// The UAV landed before the UGV stood on the site: it waits up to a rendezvous radius
    /// short of it, which the next take-off check must allow for.
    held: bool,
    /// rad the real heading may differ from `heading`, the UGV having set off from up to a
    /// rendezvous radius away from the previous site.
    slop: f64,
    pred: (usize, usize),
}

impl Label {
    fn new(ticks: u64, heading: f64, pred: (usize, usize)) -> Label {
        Label {
            ticks,
            heading,
            axis: heading.rem_euclid(PI),
            held: false,
            slop: 0.0,
            pred,
        }
    }
}

/// The UGV's drive of one segment: ticks until the UAV may land on it (within the rendezvous
/// radius), ticks until it stands on the site, and its heading there.
#[derive(Debug, Clone, Copy)]
struct Arrival {
    ticks: u64,
    on_site: u64,
    heading: f64,
}

/// A segment's UAV ticks, and a floor under its ticks whatever the UGV's heading.
#[derive(Debug, Clone, Copy)]
struct Floor {
    uav: u64,
    segment: u64,
}

/// The programme on one direction of the tour.
struct Programme<'a> {
    params: &'a MissionParams,
    path: &'a TourPath,
    cands: Vec<Candidate>,
    /// Prefix sums: `flown[v]` ticks of the edges before vertex `v`, `worked[v]` of the
    /// processing at the vertices before `v`.
    flown: Vec<u64>,
    worked: Vec<u64>,
    /// Processing ticks of the target at each vertex (0 at the depot).
    work: Vec<u64>,
    dt: f64,
    /// Most airborne ticks in one segment.
    max_ticks: u64,
    refuel_ticks: u64,
    /// The online planner's take-off check: a segment it would cut short is never chosen.
    take_off: TakeOff<'a>,
}

impl<'a> Programme<'a> {
    fn new(
        params: &'a MissionParams,
        path: &'a TourPath,
        costs: &[f64],
        o: OptimumOptions,
    ) -> Result<Self, OptimumError> {
        let u = &params.uav;
        let leg_ticks = |m: f64| ticks_covering(m / u.speed, o.dt);
        let last = path.vertex_count() - 1;
        let edge_ticks: Vec<u64> = (0..last)
            .map(|v| leg_ticks(path.vertex_arc(v + 1) - path.vertex_arc(v)))
            .collect();
        let work: Vec<u64> = (0..=last)
            .map(|v| {
                path.label(v)
                    .map_or(0, |t| ticks_covering(costs[t] / u.burn_rate(), o.dt))
            })
            .collect();
        let prefix = |x: &[u64]| {
            let mut out = vec![0u64];
            for (i, v) in x.iter().enumerate() {
                out.push(out[i] + v);
            }
            out
        };
        let burn_per_tick = u.burn_rate() * o.dt;
        // Ticks k with k * burn < usable: the tick that would reach the reserve is not flown.
        let max_ticks = ((u.usable_fuel() * (1.0 - LIMIT_TOL)) / burn_per_tick).ceil() as u64;
        Ok(Programme {
            params,
            path,
            cands: candidates(path, o.spacing_m)?,
            flown: prefix(&edge_ticks),
            worked: prefix(&work),
            work,
            dt: o.dt,
            max_ticks: max_ticks.saturating_sub(1),
            refuel_ticks: ticks_covering(u.refuel_time, o.dt),
            take_off: TakeOff::new(params, o.dt),
        })
    }

    /// The UAV's ticks from candidate `a` to candidate `b` (`a` before `b`).
    fn uav_ticks(&self, a: &Candidate, b: &Candidate) -> u64 {
        let ticks = self.flight_ticks(a, b) + self.work_ticks(a, b);
        if b.vertex + 1 < self.path.vertex_count() {
            return ticks;
        }
        // Home: the UAV lands on the UGV waiting at the depot once within the rendezvous
        // radius, so the last leg is that much shorter.
        let leg = |m: f64| ticks_covering(m / self.params.uav.speed, self.dt);
        let last = b.vertex - 1;
        let edge = self.path.vertex_arc(b.vertex) - self.path.vertex_arc(last);
        let from = if a.vertex == last { a.offset } else { 0.0 };
        let r = self.params.rendezvous_radius;
        ticks - leg(edge - from) + leg((edge - from - r).max(0.0))
    }

    /// Whether the UAV's tank covers the segment from `a` to `b` as the online planner counts
    /// it: every leg in full (also the last one home, which the landing may cut short) plus
    /// the processing, and the flight alone within what it takes off for. A segment of no
    /// length (landing just before and just after one target) is not one: the planner's
    /// segments lie along the tour.
    fn uav_fits(&self, a: &Candidate, b: &Candidate) -> bool {
        if a.vertex == b.vertex && a.offset == b.offset {
            return false;
        }
        let flight = self.flight_ticks(a, b);
        self.take_off.uav_allows(flight) && flight + self.work_ticks(a, b) <= self.max_ticks
    }

    /// The UAV's ticks of flight from `a` to `b`, each leg rounded up as the world flies it.
    fn flight_ticks(&self, a: &Candidate, b: &Candidate) -> u64 {
        let leg = |m: f64| ticks_covering(m / self.params.uav.speed, self.dt);
        if a.vertex == b.vertex {
            return leg(b.offset - a.offset);
        }
        let edge = self.path.vertex_arc(a.vertex + 1) - self.path.vertex_arc(a.vertex);
        leg(edge - a.offset) + self.flown[b.vertex] - self.flown[a.vertex + 1] + leg(b.offset)
    }

    /// The ticks of processing between `a` and `b`: the targets after `a` up to `b`.
    fn work_ticks(&self, a: &Candidate, b: &Candidate) -> u64 {
        let own = |c: &Candidate, processed: bool| if processed { self.work[c.vertex] } else { 0 };
        if a.vertex == b.vertex {
            return own(a, !a.done && b.done);
        }
        own(a, !a.done) + self.worked[b.vertex] - self.worked[a.vertex + 1] + own(b, b.done)
    }

    /// The UGV's drive from `a` (heading `heading`) to `b`; `held`: it set off from up to a
    /// rendezvous radius short of `a`, so it may stand on `b` that much later.
    fn ugv_ticks(&self, a: &Candidate, heading: f64, held: bool, b: &Candidate) -> Arrival {
        let ugv = &self.params.ugv;
        let m = ugv_motion(ugv, Pose::new(a.point, heading), b.point);
        let r = self.params.rendezvous_radius;
        let short = m.distance.min(r) / ugv.speed;
        let late = self.params.comms.max_delay;
        let lag = if held { r / ugv.speed } else { 0.0 };
        Arrival {
            ticks: ticks_covering(m.time - short + late, self.dt),
            on_site: ticks_covering(m.time + late + lag, self.dt) + take_off::ACT_TICKS,
            heading: m.final_heading,
        }
    }

    fn solve(&self) -> Option<Optimum> {
        let n = self.cands.len();
        let mut labels: Vec<Vec<Label>> = vec![Vec::new(); n];
        labels[0].push(Label::new(0, self.params.ugv.heading, (usize::MAX, 0)));
        let mut open = Open::default();
        open.insert(0, self.key(0, &labels[0]));
        let mut window = 0;
        for j in 1..n - 1 {
            while self.uav_ticks(&self.cands[window], &self.cands[j]) > self.max_ticks {
                open.remove(window);
                window += 1;
            }
            labels[j] = self.arrivals(&labels, open.ascending(), j);
            if let Some(key) = self.key(j, &labels[j]) {
                open.insert(j, Some(key));
            }
        }
        // The landing at home is shorter (the rendezvous radius): its window reaches back, so
        // every candidate is a predecessor, in order of promise.
        let mut all = Open::default();
        for (i, l) in labels.iter().enumerate().take(n - 1) {
            all.insert(i, self.key(i, l));
        }
        labels[n - 1] = self.arrivals(&labels, all.ascending(), n - 1);
        let goal = labels[n - 1].iter().min_by_key(|l| l.ticks)?;
        Some(self.optimum_from(&labels, goal))
    }

    /// Ticks of flight and processing from the depot to candidate `c` with no rounding: the
    /// UAV's ticks between two candidates are never below the difference.
    fn progress(&self, c: &Candidate) -> f64 {
        let own = if c.done { self.work[c.vertex] } else { 0 };
        let arc = self.path.vertex_arc(c.vertex) + c.offset;
        arc / self.params.uav.speed / self.dt + (self.worked[c.vertex] + own) as f64
    }

    /// Candidate `i`'s promise: its earliest label less its progress (so a segment from it to
    /// `j` takes at least this plus `j`'s progress); `None` without labels.
    fn key(&self, i: usize, labels: &[Label]) -> Option<f64> {
        let first = labels.first()?;
        Some(first.ticks as f64 - self.progress(&self.cands[i]))
    }
    /// The labels of candidate `j`, by ticks: from each candidate before it the best of its
    /// labels extended by one segment (all of them arrive on the same bearing, so only the
    /// earliest matters), the dominated dropped. `order` holds the candidates in order of
    /// promise ([`Programme::key`]); the scan stops once no later one could arrive within a
    /// quarter turn of the earliest arrival found, beyond which every heading is dominated.
    fn arrivals(
        &self,
        labels: &[Vec<Label>],
        order: impl Iterator<Item = (f64, usize)>,
        j: usize,
    ) -> Vec<Label> {
        let cj = &self.cands[j];
        let stop = if j + 1 == self.cands.len() {
            0
        } else {
            self.refuel_ticks
        };
        let band = (PI / 2.0 / self.params.ugv.turn_rate / self.dt).floor() as u64;
        // Slack under the floor: rounding of the ticks, and the shorter landing at home.
        let home = self.params.rendezvous_radius / self.params.uav.speed / self.dt;
        let reach = self.progress(cj) - 1.0 - if stop == 0 { home } else { 0.0 };
        let mut found: Vec<Label> = Vec::new();
        let mut earliest = u64::MAX;
        for (key, i) in order {
            if key + reach > earliest.saturating_add(band) as f64 {
                break;
            }
            let Some(f) = self.floor(&self.cands[i], cj) else {
                continue;
            };
            if labels[i][0].ticks + f.segment > earliest.saturating_add(band) {
                continue;
            }
            if let Some(l) = self.best_from(i, &labels[i], f, cj) {
                earliest = earliest.min(l.ticks);
                found.push(l);
            }
        }
        found.sort_by_key(|l| l.ticks);
        let mut kept: Vec<Label> = Vec::new();
        for l in found {
            if kept.first().is_some_and(|k| l.ticks > k.ticks + band) {
                break;
            }
            if !kept
                .iter()
                .any(|k| dominates(k, &l, self.params.ugv.turn_rate, self.dt))
            {
                kept.push(l);
            }
        }
        for l in &mut kept {
            l.ticks += stop;
        }
        kept.sort_by(|a, b| a.ticks.cmp(&b.ticks).then(a.axis.total_cmp(&b.axis)));
        kept
    }

    /// The UAV's ticks from `ci` to `cj` and a floor under the segment's ticks (the UGV's
    /// straight drive without turning); `None` when even that is beyond a tank, or the UAV's
    /// part beyond what the planner flies ([`Programme::uav_fits`]).
    fn floor(&self, ci: &Candidate, cj: &Candidate) -> Option<Floor> {
        if !self.uav_fits(ci, cj) {
            return None;
        }
        let uav = self.uav_ticks(ci, cj);
        let gap = (cj.point - ci.point).norm() - self.params.rendezvous_radius;
        let drive = gap.max(0.0) / self.params.ugv.speed;
        let segment = uav.max(ticks_covering(drive + self.params.comms.max_delay, self.dt));
        (segment <= self.max_ticks).then_some(Floor { uav, segment })
    }

    /// The earliest arrival at `cj` by one segment from candidate `i` (its floor `f`), whose
    /// labels are sorted by ticks, then axis: of the labels with equal ticks only the one
    /// turning least toward `cj` is tried (the UGV's time grows with the turn), and a later
    /// tick count only while it could still arrive earlier.
    fn best_from(&self, i: usize, from: &[Label], f: Floor, cj: &Candidate) -> Option<Label> {
        let ci = &self.cands[i];
        let mut bearing = None;
        let mut best: Option<Label> = None;
        let mut start = 0;
        while start < from.len() {
            let ticks = from[start].ticks;
            if best.is_some_and(|b| ticks + f.segment >= b.ticks) {
                break;
            }
            let len = from[start..].partition_point(|l| l.ticks == ticks);
            let k = if len == 1 {
                start
            } else {
                let b = *bearing.get_or_insert_with(|| {
                    let d = cj.point - ci.point;
                    d.y.atan2(d.x).rem_euclid(PI)
                });
                start + nearest_axis(&from[start..start + len], b)
            };
            start += len;
            let l = &from[k];
            let ugv = self.ugv_ticks(ci, l.heading, l.held, cj);
            let segment = f.uav.max(ugv.ticks);
            let t = &self.take_off;
            if segment > self.max_ticks
                || !t.ugv_allows(ci.point, l.heading, l.held, l.slop, cj.point)
            {
                continue;
            }
            if best.is_none_or(|b| ticks + segment < b.ticks) {
                best = Some(Label {
                    held: f.uav < ugv.on_site,
                    slop: t.heading_slop(ci.point, l.held, cj.point),
                    ..Label::new(ticks + segment, ugv.heading, (i, k))
                });
            }
        }
        best
    }

    fn optimum_from(&self, labels: &[Vec<Label>], goal: &Label) -> Optimum {
        let mut sites = Vec::new();
        let mut at = goal.pred;
        while at.0 != 0 && at.0 != usize::MAX {
            let c = &self.cands[at.0];
            let before = (1..=c.vertex)
                .filter(|&v| v < c.vertex || c.done)
                .filter(|&v| self.path.label(v).is_some())
                .count();
            sites.push(OptimumSite {
                point: c.point,
                arc: self.path.vertex_arc(c.vertex) + c.offset,
                targets_before: before,
            });
            at = labels[at.0][at.1].pred;
        }
        sites.reverse();
        Optimum {
            mission_time: goal.ticks as f64 * self.dt,
            ticks: goal.ticks,
            sites,
            order: self.path.order(),
        }
    }
}

/// The index in `group` (labels sorted by axis) of the axis nearest `axis` (rad, 0..pi),
/// modulo pi.
fn nearest_axis(group: &[Label], axis: f64) -> usize {
    let at = group.partition_point(|l| l.axis < axis);
    let gap = |k: usize| {
        let g = (group[k].axis - axis).abs();
        g.min(PI - g)
    };
    let mut best = at % group.len();
    for k in [at.wrapping_sub(1), 0, group.len() - 1] {
        if k < group.len() && gap(k) < gap(best) {
            best = k;
        }
    }
    best
}

/// The candidates that may precede the next one, by promise ([`Programme::key`]).
#[derive(Debug, Default)]
struct Open {
    by_key: std::collections::BTreeSet<(i64, usize)>,
    keys: std::collections::HashMap<usize, i64>,
}

impl Open {
    /// Keys are kept in millionths of a tick, rounded down, so the order never overstates one.
    fn insert(&mut self, i: usize, key: Option<f64>) {
        if let Some(k) = key {
            let k = (k * 1e6).floor() as i64;
            self.by_key.insert((k, i));
            self.keys.insert(i, k);
        }
    }

    fn remove(&mut self, i: usize) {
        if let Some(k) = self.keys.remove(&i) {
            self.by_key.remove(&(k, i));
        }
    }

    fn ascending(&self) -> impl Iterator<Item = (f64, usize)> + '_ {
        self.by_key.iter().map(|&(k, i)| (k as f64 / 1e6, i))
    }
}

/// Whether label `a` dominates `b` at one candidate: `a` is no later even after turning to
/// `b`'s heading.
fn dominates(a: &Label, b: &Label, turn_rate: f64, dt: f64) -> bool {
    if (a.held && !b.held) || a.slop > b.slop {
        return false;
    }
    let gap = (a.axis - b.axis).abs();
    let turn = gap.min(PI - gap) / turn_rate;
    a.ticks as f64 * dt + turn <= b.ticks as f64 * dt + 1e-12
}

fn candidates(path: &TourPath, spacing: f64) -> Result<Vec<Candidate>, OptimumError> {
    let last = path.vertex_count() - 1;
    let count = path.length() / spacing + 2.0 * path.vertex_count() as f64;
    if count.is_nan() || count > MAX_CANDIDATES as f64 {
        return Err(OptimumError::Input(format!(
            "a {:.1} m tour at {spacing} m spacing needs {count:.0} candidate sites, over {MAX_CANDIDATES}: give a coarser spacing",
            path.length()
        )));
    }
    let mut out = Vec::with_capacity(count as usize);
    let at = |vertex, offset, done, point| Candidate {
        vertex,
        offset,
        done,
        point,
    };
    for v in 0..last {
        let (a, b) = (path.vertex(v), path.vertex(v + 1));
        if path.label(v).is_some() {
            out.push(at(v, 0.0, false, a));
        }
        out.push(at(v, 0.0, true, a));
        let len = path.vertex_arc(v + 1) - path.vertex_arc(v);
        let pieces = (len / spacing).ceil().max(1.0) as usize;
        for j in 1..pieces {
            let f = j as f64 / pieces as f64;
            out.push(at(v, len * f, true, a + (b - a) * f));
        }
    }
    out.push(at(last, 0.0, true, path.vertex(last)));
    Ok(out)
}

#[cfg(test)]
mod tests;
