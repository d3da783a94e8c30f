//! 2-opt and Or-opt over candidate lists, driven by a queue of dirty cities (don't-look bits).

use super::metric::Metric;
use super::tour::ArrayTour;
use crate::rng::SplitMix64;
use std::collections::VecDeque;

/// Improvements smaller than this are noise, not progress (keeps the search finite).
const EPS: f64 = 1e-9;
/// Longest segment Or-opt moves.
const OR_MAX: usize = 3;
/// Longest piece a kick moves: small kicks keep the repair local and cheap.
const KICK_MAX: usize = 30;
/// Shortest cap on a kick's pieces, and the share of the tour the cap grows with.
const KICK_MIN: usize = 3;
const KICK_FRACTION: usize = 4;

pub struct LocalSearch<'m, M: Metric> {
    metric: &'m M,
    neighbours: &'m [Vec<u32>],
    /// `neighbour_dist[a][k]` = d(a, neighbours[a][k]): the candidate edges' lengths, cached.
    neighbour_dist: Vec<Vec<f64>>,
    queue: VecDeque<u32>,
    queued: Vec<bool>,
    buf: Vec<u32>,
}

impl<'m, M: Metric> LocalSearch<'m, M> {
    pub fn new(metric: &'m M, neighbours: &'m [Vec<u32>]) -> Self {
        let n = metric.len();
        let neighbour_dist = neighbours
            .iter()
            .enumerate()
            .map(|(a, list)| list.iter().map(|&c| metric.dist(a, c as usize)).collect())
            .collect();
        Self {
            metric,
            neighbours,
            neighbour_dist,
            queue: VecDeque::with_capacity(n),
            queued: vec![false; n],
            buf: Vec::with_capacity(2 * KICK_MAX),
        }
    }

    #[inline]
    fn d(&self, a: usize, b: usize) -> f64 {
        self.metric.dist(a, b)
    }

    fn push(&mut self, c: usize) {
        if !self.queued[c] {
            self.queued[c] = true;
            self.queue.push_back(c as u32);
        }
    }

    /// Local search from every city. Returns the change in tour length.
    /// Local search from every city, until none improves or `out_of_time` (asked every few
    /// hundred cities) says stop. Returns the length change.
    pub fn run_all(&mut self, tour: &mut ArrayTour, out_of_time: &mut dyn FnMut() -> bool) -> f64 {
        for p in 0..tour.len() {
            self.push(tour.at(p));
        }
        let mut total = 0.0;
        loop {
            let (delta, done) = self.run_some(tour, super::CLOCK_EVERY);
            total += delta;
            if done || out_of_time() {
                // Leave the queue empty for the kicks' own searches.
                while let Some(a) = self.queue.pop_front() {
                    self.queued[a as usize] = false;
                }
                return total;
            }
        }
    }

    /// Local search from at most `cities` queued cities; true when the queue ran dry.
    fn run_some(&mut self, tour: &mut ArrayTour, cities: usize) -> (f64, bool) {
        let mut total = 0.0;
        for _ in 0..cities {
            let Some(a) = self.queue.pop_front() else {
                return (total, true);
            };
            total += self.improve_from(tour, a as usize);
        }
        (total, self.queue.is_empty())
    }

    /// Improves from city `a` until no move does; returns the length change.
    fn improve_from(&mut self, tour: &mut ArrayTour, a: usize) -> f64 {
        self.queued[a] = false;
        let mut total = 0.0;
        loop {
            let delta = match self.improve_2opt(tour, a) {
                Some(d) => d,
                None => match self.improve_or_opt(tour, a) {
                    Some(d) => d,
                    None => break,
                },
            };
            total += delta;
        }
        total
    }

    /// Local search from the queued cities until none improves. Returns the length change.
    pub fn run_queued(&mut self, tour: &mut ArrayTour) -> f64 {
        let mut total = 0.0;
        while let Some(a) = self.queue.pop_front() {
            total += self.improve_from(tour, a as usize);
        }
        total
    }

    /// First improving 2-opt move at `a`, applied. Returns its (negative) length change.
    fn improve_2opt(&mut self, tour: &mut ArrayTour, a: usize) -> Option<f64> {
        for forward in [true, false] {
            let b = if forward { tour.succ(a) } else { tour.pred(a) };
            let dab = self.d(a, b);
            for (&c, &dac) in self.neighbours[a].iter().zip(&self.neighbour_dist[a]) {
                let c = c as usize;
                if dac >= dab - EPS {
                    break;
                }
                let dd = if forward { tour.succ(c) } else { tour.pred(c) };
                if c == b || dd == a {
                    continue;
                }
                let delta = dac + self.d(b, dd) - dab - self.d(c, dd);
                if delta < -EPS {
                    if forward {
                        tour.two_opt_move(a, b, c, dd);
                    } else {
                        tour.two_opt_move(b, a, dd, c);
                    }
                    for x in [a, b, c, dd] {
                        self.push(x);
                    }
                    return Some(delta);
                }
            }
        }
        None
    }

    /// First improving Or-opt move of a segment (1..=OR_MAX cities) that starts or ends at
    /// `a`, applied. Returns its (negative) length change.
    fn improve_or_opt(&mut self, tour: &mut ArrayTour, a: usize) -> Option<f64> {
        let n = tour.len();
        for len in 1..=OR_MAX.min(n.saturating_sub(3)) {
            for a_first in [true, false] {
                // The segment as a forward path s1..s2.
                let (mut s1, mut s2) = (a, a);
                for _ in 1..len {
                    if a_first {
                        s2 = tour.succ(s2);
                    } else {
                        s1 = tour.pred(s1);
                    }
                }
                let p = tour.pred(s1);
                let nx = tour.succ(s2);
                let removal_gain = self.d(p, s1) + self.d(s2, nx) - self.d(p, nx);
                if removal_gain <= EPS {
                    continue;
                }
                if let Some(found) = self.best_insertion(tour, s1, s2, len, p, nx, removal_gain) {
                    let (x, y, reversed, delta) = found;
                    tour.or_move(s1, s2, x, y, reversed);
                    for c in [p, nx, s1, s2, x, y] {
                        self.push(c);
                    }
                    return Some(delta);
                }
            }
        }
        None
    }

    /// First improving place to re-insert `s1..s2`, looked for near either end.
    #[allow(clippy::too_many_arguments)]
    fn best_insertion(
        &self,
        tour: &ArrayTour,
        s1: usize,
        s2: usize,
        len: usize,
        p: usize,
        nx: usize,
        removal_gain: f64,
    ) -> Option<(usize, usize, bool, f64)> {
        let in_segment = |c: usize| {
            let mut x = s1;
            for _ in 0..len {
                if x == c {
                    return true;
                }
                x = tour.succ(x);
            }
            false
        };
        for end in [s1, s2] {
            for (&c, &d_end_c) in self.neighbours[end].iter().zip(&self.neighbour_dist[end]) {
                let c = c as usize;
                if d_end_c >= removal_gain - EPS {
                    break;
                }
                if in_segment(c) {
                    continue;
                }
                // `end` adjacent to c: either after c (edge c -> succ c) or before it.
                for (x, y) in [(c, tour.succ(c)), (tour.pred(c), c)] {
                    if in_segment(x) || in_segment(y) || x == nx || y == p {
                        continue;
                    }
                    // s1 next to x means the segment keeps its orientation.
                    let reversed = (end == s1) != (x == c);
                    let add = if reversed {
                        self.d(x, s2) + self.d(s1, y)
                    } else {
                        self.d(x, s1) + self.d(s2, y)
                    } - self.d(x, y);
                    let delta = add - removal_gain;
                    if delta < -EPS {
                        return Some((x, y, reversed, delta));
                    }
                }
            }
        }
        None
    }

    /// A random localized segment swap; queues the touched cities. Returns the length change.
    pub fn kick(&mut self, tour: &mut ArrayTour, rng: &mut SplitMix64) -> f64 {
        let n = tour.len();
        let max_piece = (n / KICK_FRACTION)
            .clamp(KICK_MIN, KICK_MAX)
            .min((n - 2) / 2)
            .max(1);
        let p = rng.below(n);
        let l1 = 1 + rng.below(max_piece);
        let l2 = 1 + rng.below(max_piece);
        let before = |t: &ArrayTour, d: &Self| {
            let q = |k: usize| t.at((p + k) % n);
            d.d(q(0), q(1)) + d.d(q(l1), q(l1 + 1)) + d.d(q(l1 + l2), q(l1 + l2 + 1))
        };
        let old = before(tour, self);
        let mut buf = std::mem::take(&mut self.buf);
        let [t0, b0, b1, c0, c1, t1] = tour.swap_segments(p, l1, l2, &mut buf);
        self.buf = buf;
        let new = self.d(t0, c0) + self.d(c1, b0) + self.d(b1, t1);
        for c in [t0, b0, b1, c0, c1, t1] {
            self.push(c);
        }
        new - old
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Euclidean, metric::nearest_neighbours, tour_length};
    use super::*;
    use nalgebra::Point2;

    #[test]
    fn running_length_matches_recomputed_length() {
        let mut rng = SplitMix64::new(42);
        let pts: Vec<_> = (0..200)
            .map(|_| {
                Point2::new(
                    rng.below(10_000) as f64 / 10.0,
                    rng.below(10_000) as f64 / 10.0,
                )
            })
            .collect();
        let m = Euclidean::new(&pts);
        let nn = nearest_neighbours(&m, 8);
        let mut tour = ArrayTour::new((0..200).collect());
        let mut ls = LocalSearch::new(&m, &nn);
        let mut len = tour_length(&m, &tour.order());
        len += ls.run_all(&mut tour, &mut || false);
        assert!((len - tour_length(&m, &tour.order())).abs() < 1e-6);
        for _ in 0..300 {
            len += ls.kick(&mut tour, &mut rng);
            assert!((len - tour_length(&m, &tour.order())).abs() < 1e-6);
            len += ls.run_queued(&mut tour);
            assert!((len - tour_length(&m, &tour.order())).abs() < 1e-6);
            assert!(tour.is_consistent());
        }
    }
}
