//! Distance functions the solver is generic over, and the candidate lists built from them.

use nalgebra::Point2;

/// A symmetric distance over cities `0..len()`.
pub trait Metric {
    fn len(&self) -> usize;
    fn dist(&self, a: usize, b: usize) -> f64;
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Plain Euclidean distance, m: what the UAV flies.
pub struct Euclidean {
    xs: Vec<f64>,
    ys: Vec<f64>,
}

impl Euclidean {
    pub fn new(points: &[Point2<f64>]) -> Self {
        Self {
            xs: points.iter().map(|p| p.x).collect(),
            ys: points.iter().map(|p| p.y).collect(),
        }
    }
}

impl Metric for Euclidean {
    fn len(&self) -> usize {
        self.xs.len()
    }
    #[inline]
    fn dist(&self, a: usize, b: usize) -> f64 {
        let dx = self.xs[a] - self.xs[b];
        let dy = self.ys[a] - self.ys[b];
        (dx * dx + dy * dy).sqrt()
    }
}

/// TSPLIB's EUC_2D: each edge rounded to the nearest integer, `nint(sqrt(dx^2 + dy^2))`.
pub struct TsplibEuc2d(Euclidean);

impl TsplibEuc2d {
    pub fn new(points: &[Point2<f64>]) -> Self {
        Self(Euclidean::new(points))
    }
}

impl Metric for TsplibEuc2d {
    fn len(&self) -> usize {
        self.0.len()
    }
    #[inline]
    fn dist(&self, a: usize, b: usize) -> f64 {
        // TSPLIB's nint is (int)(x + 0.5); distances are non-negative, so floor(x + 0.5).
        (self.0.dist(a, b) + 0.5).floor()
    }
}

/// The `k` nearest other cities of every city, nearest first (ties by index, for determinism).
pub fn nearest_neighbours<M: Metric>(metric: &M, k: usize) -> Vec<Vec<u32>> {
    let n = metric.len();
    let mut scratch: Vec<(f64, u32)> = Vec::with_capacity(n);
    (0..n)
        .map(|i| {
            scratch.clear();
            scratch.extend(
                (0..n)
                    .filter(|&j| j != i)
                    .map(|j| (metric.dist(i, j), j as u32)),
            );
            let cmp = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
            if k < scratch.len() {
                scratch.select_nth_unstable_by(k, cmp);
                scratch.truncate(k);
            }
            scratch.sort_unstable_by(cmp);
            scratch.iter().map(|&(_, j)| j).collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tsplib_rounds_each_edge() {
        let pts = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(3.0, 4.0),
        ];
        let m = TsplibEuc2d::new(&pts);
        assert_eq!(m.dist(0, 1), 1.0); // 1.414 -> 1
        assert_eq!(m.dist(0, 2), 5.0);
        assert_eq!(m.dist(1, 2), 4.0); // 3.606 -> 4
    }

    #[test]
    fn neighbours_are_sorted_and_exclude_self() {
        let pts: Vec<_> = (0..6).map(|i| Point2::new(i as f64, 0.0)).collect();
        let nn = nearest_neighbours(&Euclidean::new(&pts), 3);
        assert_eq!(nn[0], vec![1, 2, 3]);
        assert_eq!(nn[3], vec![2, 4, 1]);
    }
}
