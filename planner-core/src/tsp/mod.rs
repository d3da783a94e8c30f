//! Symmetric TSP: a construction, real local search, and an iterated-local-search loop.
//!
//! Pipeline: nearest-neighbour construction over K-nearest candidate lists, then 2-opt and
//! Or-opt (segments of 1–3 cities, both orientations) driven by a queue of "dirty" cities
//! (don't-look bits), then iterated local search: a localized segment swap (the double-bridge
//! move restricted to nearby positions, which plain 2-opt/Or-opt cannot undo) followed by local
//! search from the touched cities only, keeping the result when it is no longer.
//!
//! The budget is a number of kicks, so the result depends only on the input and the seed. A
//! caller that wants a wall-clock budget (the `tether tsp` command, the benchmark) passes a
//! [`StopRule::Callback`] that reads the clock; this crate itself never does.

mod local;
mod metric;
mod tour;

pub use metric::{Euclidean, Metric, TsplibEuc2d};

use crate::rng::SplitMix64;
use local::LocalSearch;
use tour::ArrayTour;

/// Candidate-list size: how many nearest neighbours each city's moves consider.
pub const NEIGHBOURS: usize = 10;

/// When the ILS loop stops.
pub enum StopRule<'a> {
    /// After exactly this many kicks: deterministic.
    Kicks(u64),
    /// Asked before every kick with the number done so far; `true` stops. Checked in batches
    /// of [`CALLBACK_BATCH`] kicks so a clock read does not dominate small instances.
    Callback(&'a mut dyn FnMut(u64) -> bool),
}

/// Kicks between two calls of a [`StopRule::Callback`].
pub const CALLBACK_BATCH: u64 = 16;

/// The deterministic kick budget used inside missions: enough to reach within a fraction of a
/// percent of the optimum on mission-sized tours (see README, "Phase 1 quality") while staying
/// at millisecond scale.
pub fn mission_kicks(n: usize) -> u64 {
    (10 * n as u64).clamp(200, 20_000)
}

/// A solved tour.
#[derive(Debug, Clone, PartialEq)]
pub struct TspResult {
    /// City indices in visiting order, starting with city 0; the tour closes back to it.
    pub order: Vec<usize>,
    /// Closed tour length in the metric's units.
    pub length: f64,
    /// Kicks performed by the ILS loop.
    pub kicks: u64,
}

/// Solves the symmetric TSP over `metric`'s cities.
pub fn solve<M: Metric>(metric: &M, seed: u64, mut stop: StopRule<'_>) -> TspResult {
    let n = metric.len();
    if n <= 3 {
        let order: Vec<usize> = (0..n).collect();
        let length = tour_length(metric, &order);
        return TspResult {
            order,
            length,
            kicks: 0,
        };
    }
    let neighbours = metric::nearest_neighbours(metric, NEIGHBOURS.min(n - 1));
    // A wall-clock budget binds the construction and the first descent too (at 200,000 cities
    // they take seconds): out of time, the tour is finished cheaply and returned as it stands.
    let mut out_of_time = || match &mut stop {
        StopRule::Kicks(_) => false,
        StopRule::Callback(f) => f(0),
    };
    let order = nearest_neighbour_order(metric, &neighbours, &mut out_of_time);
    let mut current = ArrayTour::new(order);
    let mut search = LocalSearch::new(metric, &neighbours);
    let mut current_len = tour_length(metric, &current.order());
    current_len += search.run_all(&mut current, &mut out_of_time);

    let mut best = current.clone();
    let mut best_len = current_len;
    let mut rng = SplitMix64::new(seed ^ 0x7E7E_u64.rotate_left(40));
    let mut kicks = 0u64;
    loop {
        let done = match &mut stop {
            StopRule::Kicks(limit) => kicks >= *limit,
            StopRule::Callback(f) => kicks % CALLBACK_BATCH == 0 && f(kicks),
        };
        if done {
            break;
        }
        kicks += 1;
        current_len += search.kick(&mut current, &mut rng);
        current_len += search.run_queued(&mut current);
        if current_len <= best_len + 1e-9 {
            // Accepting equal lengths lets the search drift across plateaus.
            best.copy_from(&current);
            best_len = best_len.min(current_len);
        } else {
            current.copy_from(&best);
            current_len = best_len;
        }
    }
    let order = best.order_from(0);
    let length = tour_length(metric, &order);
    TspResult {
        order,
        length,
        kicks,
    }
}

/// Closed-tour length of `order` (summed afresh, never the search's running total).
pub fn tour_length<M: Metric>(metric: &M, order: &[usize]) -> f64 {
    if order.len() < 2 {
        return 0.0;
    }
    let mut sum = 0.0;
    for w in order.windows(2) {
        sum += metric.dist(w[0], w[1]);
    }
    sum + metric.dist(order[order.len() - 1], order[0])
}

/// Cities between two looks at the clock while building or descending.
const CLOCK_EVERY: usize = 256;

/// Up to this many cities a construction stuck among used candidates scans every city for the
/// nearest unused one (exact, O(n) each time); above it, it takes the next unused city along a
/// strip order, so building stays near-linear at any size.
const FULL_SCAN_UP_TO: usize = 5_000;

/// Greedy nearest neighbour from city 0, looking at candidate lists first; when every candidate
/// is already used, the nearest unused city (up to [`FULL_SCAN_UP_TO`] cities) or the next one
/// along [`strip_order`]. When `out_of_time` says so, the cities left follow in that order.
fn nearest_neighbour_order<M: Metric>(
    metric: &M,
    neighbours: &[Vec<u32>],
    out_of_time: &mut dyn FnMut() -> bool,
) -> Vec<u32> {
    let n = metric.len();
    let strips = (n > FULL_SCAN_UP_TO).then(|| strip_order(metric));
    let mut cursor = 0usize;
    let mut used = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut at = 0usize;
    used[0] = true;
    order.push(0u32);
    for step in 1..n {
        if step % CLOCK_EVERY == 0 && out_of_time() {
            match &strips {
                Some(strip) => order.extend(strip.iter().copied().filter(|&c| !used[c as usize])),
                None => order.extend((0..n as u32).filter(|&c| !used[c as usize])),
            }
            return order;
        }
        let candidate = neighbours[at]
            .iter()
            .map(|&c| c as usize)
            .find(|&c| !used[c]);
        let next = candidate.unwrap_or_else(|| match &strips {
            Some(strip) => {
                while used[strip[cursor] as usize] {
                    cursor += 1;
                }
                strip[cursor] as usize
            }
            None => (0..n)
                .filter(|&c| !used[c])
                .min_by(|&a, &b| metric.dist(at, a).total_cmp(&metric.dist(at, b)))
                .expect("an unused city remains"),
        });
        used[next] = true;
        order.push(next as u32);
        at = next;
    }
    order
}

/// The cities in boustrophedon strips (about sqrt(n) horizontal bands, alternately left to
/// right and right to left): a short tour's skeleton, in O(n log n). Non-planar metrics: index
/// order.
fn strip_order<M: Metric>(metric: &M) -> Vec<u32> {
    let n = metric.len();
    let Some((p, _)) = metric.planar() else {
        return (0..n as u32).collect();
    };
    let (y0, y1) = (0..n).fold((f64::MAX, f64::MIN), |(a, b), i| {
        let y = p.y(i);
        (a.min(y), b.max(y))
    });
    let bands = ((n as f64).sqrt() / 2.0).ceil().max(1.0);
    let height = ((y1 - y0) / bands).max(1e-12);
    let band = |i: usize| ((p.y(i) - y0) / height).floor().min(bands - 1.0) as u64;
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&a, &b| {
        let (ba, bb) = (band(a as usize), band(b as usize));
        let (xa, xb) = (p.x(a as usize), p.x(b as usize));
        let along = if ba % 2 == 0 {
            xa.total_cmp(&xb)
        } else {
            xb.total_cmp(&xa)
        };
        ba.cmp(&bb).then(along).then(a.cmp(&b))
    });
    order
}

/// Whether `order` visits each of `0..n` exactly once.
pub(crate) fn is_permutation(order: &[usize], n: usize) -> bool {
    let mut seen = vec![false; n];
    order.len() == n
        && order
            .iter()
            .all(|&c| c < n && !std::mem::replace(&mut seen[c], true))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    fn circle(n: usize) -> Vec<Point2<f64>> {
        (0..n)
            .map(|i| {
                let a = i as f64 * 2.0 * std::f64::consts::PI / n as f64;
                Point2::new(a.cos() * 10.0, a.sin() * 10.0)
            })
            .collect()
    }

    #[test]
    fn tiny_instances_are_trivial() {
        for n in 0..=3 {
            let pts = circle(n.max(1));
            let m = Euclidean::new(&pts[..n]);
            let r = solve(&m, 1, StopRule::Kicks(10));
            assert!(is_permutation(&r.order, n));
        }
    }

    #[test]
    fn finds_the_convex_polygon_optimum() {
        // Points on a circle, shuffled: the optimal tour is the polygon.
        let mut pts = circle(40);
        let mut rng = SplitMix64::new(3);
        for i in (1..pts.len()).rev() {
            pts.swap(i, rng.below(i + 1));
        }
        let m = Euclidean::new(&pts);
        let r = solve(&m, 9, StopRule::Kicks(500));
        let polygon = 40.0 * 2.0 * 10.0 * (std::f64::consts::PI / 40.0).sin();
        assert!(is_permutation(&r.order, 40));
        assert_eq!(r.order[0], 0);
        assert!(
            (r.length - polygon).abs() < 1e-6,
            "{} vs {}",
            r.length,
            polygon
        );
    }

    #[test]
    fn same_seed_same_tour() {
        let mut rng = SplitMix64::new(11);
        let pts: Vec<_> = (0..120)
            .map(|_| Point2::new(rng.below(1000) as f64, rng.below(1000) as f64))
            .collect();
        let m = Euclidean::new(&pts);
        let a = solve(&m, 5, StopRule::Kicks(2000));
        let b = solve(&m, 5, StopRule::Kicks(2000));
        assert_eq!(a, b);
        assert!(is_permutation(&a.order, 120));
    }

    #[test]
    fn callback_budget_is_honoured() {
        let pts = circle(30);
        let m = Euclidean::new(&pts);
        let mut calls = 0;
        let mut cb = |k: u64| {
            calls += 1;
            k >= 64
        };
        let r = solve(&m, 1, StopRule::Callback(&mut cb));
        assert_eq!(r.kicks, 64);
        assert!(calls >= 5);
    }
}
