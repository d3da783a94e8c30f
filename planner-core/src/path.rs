//! The closed tour as a polyline parameterised by arc length, so refuel sites can sit anywhere
//! on it (mid-edge included) and segments are intervals `[s_(k-1), s_k]`.

use nalgebra::Point2;

/// depot -> targets (tour order) -> depot, with cumulative arc length (m) at each vertex (or,
/// mid-mission, an open path from where the UAV is back to the depot).
#[derive(Debug, Clone, PartialEq)]
pub struct TourPath {
    /// Vertices; the last equals the first (the depot).
    vertices: Vec<Point2<f64>>,
    /// Target index (into the scenario list) of each vertex; `None` for the depot.
    labels: Vec<Option<usize>>,
    /// Arc length at each vertex.
    arc: Vec<f64>,
}

impl TourPath {
    /// Builds the closed path from the depot and the targets in visiting order.
    pub fn new(depot: Point2<f64>, targets: &[Point2<f64>], order: &[usize]) -> Self {
        Self::open(depot, targets, order, depot)
    }

    /// The open path `start -> targets (in order) -> end`: what is left of a tour mid-mission.
    pub fn open(
        start: Point2<f64>,
        targets: &[Point2<f64>],
        order: &[usize],
        end: Point2<f64>,
    ) -> Self {
        let mut vertices = Vec::with_capacity(order.len() + 2);
        let mut labels = Vec::with_capacity(order.len() + 2);
        vertices.push(start);
        labels.push(None);
        for &t in order {
            vertices.push(targets[t]);
            labels.push(Some(t));
        }
        vertices.push(end);
        labels.push(None);
        let mut arc = Vec::with_capacity(vertices.len());
        let mut s = 0.0;
        arc.push(0.0);
        for w in vertices.windows(2) {
            s += (w[1] - w[0]).norm();
            arc.push(s);
        }
        Self {
            vertices,
            labels,
            arc,
        }
    }

    /// The same tour flown the other way round.
    pub fn reversed(&self) -> Self {
        let order: Vec<usize> = self.labels.iter().rev().filter_map(|l| *l).collect();
        let targets_by_index = self.target_positions();
        Self::new(self.vertices[0], &targets_by_index, &order)
    }

    fn target_positions(&self) -> Vec<Point2<f64>> {
        let n = self
            .labels
            .iter()
            .filter_map(|l| *l)
            .max()
            .map_or(0, |m| m + 1);
        let mut pts = vec![Point2::origin(); n];
        for (v, l) in self.vertices.iter().zip(&self.labels) {
            if let Some(t) = l {
                pts[*t] = *v;
            }
        }
        pts
    }

    /// m, total closed length.
    pub fn length(&self) -> f64 {
        *self.arc.last().expect("at least depot twice")
    }

    pub fn vertex_count(&self) -> usize {
        self.vertices.len()
    }

    pub fn vertex(&self, i: usize) -> Point2<f64> {
        self.vertices[i]
    }

    /// Arc length (m) of vertex `i`.
    pub fn vertex_arc(&self, i: usize) -> f64 {
        self.arc[i]
    }

    /// Target index of vertex `i`, `None` for the depot.
    pub fn label(&self, i: usize) -> Option<usize> {
        self.labels[i]
    }

    /// Targets in visiting order.
    pub fn order(&self) -> Vec<usize> {
        self.labels.iter().filter_map(|l| *l).collect()
    }

    /// Index of the edge `[v_i, v_(i+1)]` that holds arc length `s` (the first one at a vertex).
    pub fn edge_at(&self, s: f64) -> usize {
        let last_edge = self.vertices.len() - 2;
        // partition_point: first vertex with arc > s; the edge starts one before.
        self.arc
            .partition_point(|&a| a <= s)
            .saturating_sub(1)
            .min(last_edge)
    }

    /// The point at arc length `s`, clamped to the path.
    pub fn point_at(&self, s: f64) -> Point2<f64> {
        let s = s.clamp(0.0, self.length());
        let e = self.edge_at(s);
        let (a, b) = (self.vertices[e], self.vertices[e + 1]);
        let len = self.arc[e + 1] - self.arc[e];
        if len <= 0.0 {
            return a;
        }
        a + (b - a) * ((s - self.arc[e]) / len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> TourPath {
        let targets = [
            Point2::new(10.0, 0.0),
            Point2::new(10.0, 10.0),
            Point2::new(0.0, 10.0),
        ];
        TourPath::new(Point2::origin(), &targets, &[0, 1, 2])
    }

    #[test]
    fn arc_length_and_points() {
        let p = square();
        assert_eq!(p.length(), 40.0);
        assert_eq!(p.point_at(15.0), Point2::new(10.0, 5.0));
        assert_eq!(p.point_at(40.0), Point2::origin());
        assert_eq!(p.edge_at(10.0), 1);
        assert_eq!(p.edge_at(40.0), 3);
        assert_eq!(p.order(), vec![0, 1, 2]);
    }

    #[test]
    fn reversal_keeps_length_and_flips_order() {
        let r = square().reversed();
        assert_eq!(r.order(), vec![2, 1, 0]);
        assert_eq!(r.length(), 40.0);
    }
}
