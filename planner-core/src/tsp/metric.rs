//! Distance functions the solver is generic over, and the candidate lists built from them.

use nalgebra::Point2;

/// A symmetric distance over cities `0..len()`.
pub trait Metric {
    fn len(&self) -> usize;
    fn dist(&self, a: usize, b: usize) -> f64;
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The cities' coordinates, when the distance is planar, with how far `dist` may differ
    /// from the straight-line distance (TSPLIB's rounding: half a unit). Candidate lists are
    /// then found on a grid instead of by comparing every pair.
    fn planar(&self) -> Option<(&Euclidean, f64)> {
        None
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

    pub fn x(&self, i: usize) -> f64 {
        self.xs[i]
    }

    pub fn y(&self, i: usize) -> f64 {
        self.ys[i]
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
    fn planar(&self) -> Option<(&Euclidean, f64)> {
        Some((self, 0.0))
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
    fn planar(&self) -> Option<(&Euclidean, f64)> {
        Some((&self.0, 0.5))
    }
}

/// The `k` nearest other cities of every city, nearest first (ties by index, for determinism).
/// Planar metrics search a grid (about n log n); others compare every pair. Both give the same
/// lists: the grid only skips cities that cannot be among the `k` nearest.
pub fn nearest_neighbours<M: Metric>(metric: &M, k: usize) -> Vec<Vec<u32>> {
    match metric.planar() {
        Some((points, slack)) if metric.len() > GRID_FROM => {
            let grid = Grid::new(points);
            (0..metric.len())
                .map(|i| grid.nearest(metric, points, slack, i, k))
                .collect()
        }
        _ => nearest_by_scan(metric, k),
    }
}

/// Below this many cities the full scan is as fast as the grid.
const GRID_FROM: usize = 256;

fn by_distance(a: &(f64, u32), b: &(f64, u32)) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
}

/// Keeps the `k` smallest of `scratch` by (distance, index), sorted.
fn keep_nearest(scratch: &mut Vec<(f64, u32)>, k: usize) -> Vec<u32> {
    if k < scratch.len() {
        scratch.select_nth_unstable_by(k, by_distance);
        scratch.truncate(k);
    }
    scratch.sort_unstable_by(by_distance);
    scratch.iter().map(|&(_, j)| j).collect()
}

fn nearest_by_scan<M: Metric>(metric: &M, k: usize) -> Vec<Vec<u32>> {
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
            keep_nearest(&mut scratch, k)
        })
        .collect()
}

/// Most cells along a side of the grid.
const MAX_SIDE: usize = 8192;

/// A uniform grid over the cities' bounding box.
struct Grid {
    x0: f64,
    y0: f64,
    /// Side of a cell, in the metric's units.
    cell: f64,
    cols: usize,
    rows: usize,
    /// Cities by cell (row-major), and where each cell's run starts (`starts[c]..starts[c+1]`).
    cities: Vec<u32>,
    starts: Vec<usize>,
}

impl Grid {
    fn new(p: &Euclidean) -> Grid {
        let n = p.xs.len();
        let (x0, x1) =
            p.xs.iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        let (y0, y1) =
            p.ys.iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &y| (a.min(y), b.max(y)));
        let (w, h) = ((x1 - x0).max(1e-9), (y1 - y0).max(1e-9));
        // About two cities a cell: the k nearest then lie within two or three rings.
        let cells = (n / 2).max(1) as f64;
        let cell = ((w * h) / cells)
            .sqrt()
            .max(w.max(h) / MAX_SIDE as f64)
            .max(1e-9);
        let cols = ((w / cell).floor() as usize + 1).min(MAX_SIDE);
        let rows = ((h / cell).floor() as usize + 1).min(MAX_SIDE);
        let at = |i: usize| Self::cell_of(x0, y0, cell, cols, rows, p.xs[i], p.ys[i]);
        let mut counts = vec![0usize; cols * rows + 1];
        for i in 0..n {
            counts[at(i) + 1] += 1;
        }
        for c in 1..counts.len() {
            counts[c] += counts[c - 1];
        }
        let starts = counts.clone();
        let mut fill = counts;
        let mut cities = vec![0u32; n];
        for i in 0..n {
            let c = at(i);
            cities[fill[c]] = i as u32;
            fill[c] += 1;
        }
        Grid {
            x0,
            y0,
            cell,
            cols,
            rows,
            cities,
            starts,
        }
    }

    fn cell_of(x0: f64, y0: f64, cell: f64, cols: usize, rows: usize, x: f64, y: f64) -> usize {
        let c = (((x - x0) / cell) as usize).min(cols - 1);
        let r = (((y - y0) / cell) as usize).min(rows - 1);
        r * cols + c
    }

    /// The `k` nearest of city `i`: rings of cells outward until the ring's inner edge is
    /// beyond the `k`-th distance found (plus the metric's slack), then an exact selection.
    fn nearest<M: Metric>(
        &self,
        metric: &M,
        p: &Euclidean,
        slack: f64,
        i: usize,
        k: usize,
    ) -> Vec<u32> {
        let (x, y) = (p.xs[i], p.ys[i]);
        let home = Self::cell_of(self.x0, self.y0, self.cell, self.cols, self.rows, x, y);
        let (hc, hr) = ((home % self.cols) as isize, (home / self.cols) as isize);
        let mut found: Vec<(f64, u32)> = Vec::with_capacity(4 * k);
        let mut kth_of: Vec<f64> = Vec::with_capacity(4 * k);
        let most = self.cols.max(self.rows) as isize;
        for ring in 0..=most {
            for (c, r) in ring_cells(hc, hr, ring) {
                if c < 0 || r < 0 || c >= self.cols as isize || r >= self.rows as isize {
                    continue;
                }
                let cell = r as usize * self.cols + c as usize;
                for &j in &self.cities[self.starts[cell]..self.starts[cell + 1]] {
                    if j as usize != i {
                        found.push((metric.dist(i, j as usize), j));
                    }
                }
            }
            // Every city not yet seen is at least `ring` cells away in straight line.
            let unseen_from = ring as f64 * self.cell - slack;
            if found.len() >= k {
                kth_of.clear();
                kth_of.extend(found.iter().map(|f| f.0));
                let kth = *kth_of.select_nth_unstable_by(k - 1, f64::total_cmp).1;
                if kth < unseen_from {
                    break;
                }
            }
        }
        keep_nearest(&mut found, k)
    }
}

/// The cells at Chebyshev distance `ring` from (c, r).
fn ring_cells(c: isize, r: isize, ring: isize) -> Vec<(isize, isize)> {
    if ring == 0 {
        return vec![(c, r)];
    }
    let mut out = Vec::with_capacity(8 * ring as usize);
    for d in -ring..=ring {
        out.push((c + d, r - ring));
        out.push((c + d, r + ring));
    }
    for d in -ring + 1..ring {
        out.push((c - ring, r + d));
        out.push((c + ring, r + d));
    }
    out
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

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        /// The grid finds exactly the lists the full scan finds: clustered, gridded (many
        /// ties) and spread-out cities, plain and TSPLIB-rounded distances.
        #[test]
        fn the_grid_gives_the_full_scans_lists(
            seed in 0u64..1000,
            n in 257usize..900,
            spread in proptest::prop_oneof![proptest::strategy::Just(1.0), proptest::strategy::Just(100.0), proptest::strategy::Just(1e6)],
            lattice in proptest::bool::ANY,
        ) {
            let mut rng = crate::rng::SplitMix64::new(seed);
            let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            let pts: Vec<Point2<f64>> = (0..n)
                .map(|i| {
                    if lattice {
                        Point2::new((i % 17) as f64 * spread / 17.0, (i / 17) as f64)
                    } else {
                        // Two clusters far apart.
                        let off = if i % 5 == 0 { 50.0 * spread } else { 0.0 };
                        Point2::new(off + unit() * spread, unit() * spread)
                    }
                })
                .collect();
            let e = Euclidean::new(&pts);
            proptest::prop_assert_eq!(nearest_neighbours(&e, 10), nearest_by_scan(&e, 10));
            let t = TsplibEuc2d::new(&pts);
            proptest::prop_assert_eq!(nearest_neighbours(&t, 10), nearest_by_scan(&t, 10));
        }
    }
}
