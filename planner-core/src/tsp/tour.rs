//! The tour as an array plus an inverse index: O(1) successor and predecessor, and 2-opt
//! reversals that always reverse the shorter side.
//!
//! Moves are expressed in cities, never positions: after a reversal the orientation may have
//! flipped, so a composite move (Or-opt) re-reads successors between its steps.

#[derive(Debug, Clone)]
pub struct ArrayTour {
    order: Vec<u32>,
    pos: Vec<u32>,
}

impl ArrayTour {
    pub fn new(order: Vec<u32>) -> Self {
        let mut pos = vec![0u32; order.len()];
        for (i, &c) in order.iter().enumerate() {
            pos[c as usize] = i as u32;
        }
        Self { order, pos }
    }

    pub fn len(&self) -> usize {
        self.order.len()
    }

    pub fn order(&self) -> Vec<usize> {
        self.order.iter().map(|&c| c as usize).collect()
    }

    /// The cyclic order rotated so that it starts at `city`.
    pub fn order_from(&self, city: usize) -> Vec<usize> {
        let start = self.pos[city] as usize;
        let n = self.len();
        (0..n)
            .map(|i| self.order[(start + i) % n] as usize)
            .collect()
    }

    pub fn copy_from(&mut self, other: &ArrayTour) {
        self.order.copy_from_slice(&other.order);
        self.pos.copy_from_slice(&other.pos);
    }

    #[inline]
    pub fn at(&self, position: usize) -> usize {
        self.order[position] as usize
    }

    #[inline]
    pub fn position(&self, city: usize) -> usize {
        self.pos[city] as usize
    }

    #[inline]
    pub fn succ(&self, city: usize) -> usize {
        let p = self.pos[city] as usize + 1;
        self.order[if p == self.order.len() { 0 } else { p }] as usize
    }

    #[inline]
    pub fn pred(&self, city: usize) -> usize {
        let p = self.pos[city] as usize;
        self.order[if p == 0 { self.order.len() - 1 } else { p - 1 }] as usize
    }

    /// Reverses the forward path from position `i` to position `j` (inclusive, wrapping), or
    /// equivalently the complementary path, whichever is shorter.
    fn reverse_positions(&mut self, mut i: usize, mut j: usize) {
        let n = self.len();
        let mut len = (j + n - i) % n + 1;
        if 2 * len > n {
            let (ni, nj) = ((j + 1) % n, (i + n - 1) % n);
            i = ni;
            j = nj;
            len = n - len;
        }
        for _ in 0..len / 2 {
            let (a, b) = (self.order[i], self.order[j]);
            self.order[i] = b;
            self.order[j] = a;
            self.pos[b as usize] = i as u32;
            self.pos[a as usize] = j as u32;
            i = if i + 1 == n { 0 } else { i + 1 };
            j = if j == 0 { n - 1 } else { j - 1 };
        }
    }

    /// Replaces edges {a,b} and {c,d} by {a,c} and {b,d}. Requires b = succ(a) and d = succ(c),
    /// or b = pred(a) and d = pred(c) (the same move seen in the other orientation).
    pub fn two_opt_move(&mut self, a: usize, b: usize, c: usize, d: usize) {
        if self.succ(a) == b {
            debug_assert_eq!(self.succ(c), d);
            self.reverse_positions(self.position(b), self.position(c));
        } else {
            debug_assert_eq!(self.pred(a), b);
            debug_assert_eq!(self.pred(c), d);
            self.reverse_positions(self.position(a), self.position(d));
        }
    }

    /// Moves the forward path `s1..s2` (with p = pred(s1), nx = succ(s2)) between the adjacent
    /// cities x and y = succ(x), giving `x s2..s1 y` when `reversed`, else `x s1..s2 y`.
    /// x, y lie outside the segment, x != nx and y != p.
    pub fn or_move(&mut self, s1: usize, s2: usize, x: usize, y: usize, reversed: bool) {
        let p = self.pred(s1);
        let nx = self.succ(s2);
        // p s1..s2 nx ... x y ...  ->  p x ... nx s2..s1 y
        self.two_opt_move(p, s1, x, y);
        // ->  p nx ... x s2..s1 y
        self.two_opt_move(p, x, nx, s2);
        if !reversed {
            self.two_opt_move(x, s2, s1, y);
        }
    }

    /// Exchanges the `l1` cities after position `p` with the `l2` cities that follow them.
    /// Returns the cities at the ends of the six touched edges.
    pub fn swap_segments(
        &mut self,
        p: usize,
        l1: usize,
        l2: usize,
        buf: &mut Vec<u32>,
    ) -> [usize; 6] {
        let n = self.len();
        debug_assert!(l1 >= 1 && l2 >= 1 && l1 + l2 < n);
        let idx = |k: usize| (p + 1 + k) % n;
        buf.clear();
        buf.extend((0..l1 + l2).map(|k| self.order[idx(k)]));
        let ends = [
            self.order[p] as usize,
            buf[0] as usize,
            buf[l1 - 1] as usize,
            buf[l1] as usize,
            buf[l1 + l2 - 1] as usize,
            self.order[idx(l1 + l2)] as usize,
        ];
        for (k, &c) in buf[l1..].iter().chain(&buf[..l1]).enumerate() {
            self.order[idx(k)] = c;
            self.pos[c as usize] = idx(k) as u32;
        }
        ends
    }

    #[cfg(test)]
    pub fn is_consistent(&self) -> bool {
        self.order
            .iter()
            .enumerate()
            .all(|(i, &c)| self.pos[c as usize] as usize == i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edges(t: &ArrayTour) -> Vec<(usize, usize)> {
        let mut e: Vec<_> = (0..t.len())
            .map(|c| {
                let s = t.succ(c);
                (c.min(s), c.max(s))
            })
            .collect();
        e.sort();
        e
    }

    fn expect_edges(t: &ArrayTour, cyc: &[usize]) {
        let want = ArrayTour::new(cyc.iter().map(|&c| c as u32).collect());
        assert_eq!(edges(t), edges(&want));
        assert!(t.is_consistent());
    }

    #[test]
    fn two_opt_in_both_orientations() {
        let mut t = ArrayTour::new((0..8).collect());
        t.two_opt_move(1, 2, 5, 6);
        expect_edges(&t, &[0, 1, 5, 4, 3, 2, 6, 7]);
        let mut t = ArrayTour::new((0..8).collect());
        t.two_opt_move(2, 1, 6, 5);
        expect_edges(&t, &[0, 1, 5, 4, 3, 2, 6, 7]);
    }

    #[test]
    fn or_move_both_orientations() {
        let mut t = ArrayTour::new((0..10).collect());
        t.or_move(2, 3, 6, 7, false);
        expect_edges(&t, &[0, 1, 4, 5, 6, 2, 3, 7, 8, 9]);
        let mut t = ArrayTour::new((0..10).collect());
        t.or_move(2, 3, 6, 7, true);
        expect_edges(&t, &[0, 1, 4, 5, 6, 3, 2, 7, 8, 9]);
        // Wrapping around the array end.
        let mut t = ArrayTour::new((0..10).collect());
        t.or_move(9, 0, 4, 5, false);
        expect_edges(&t, &[1, 2, 3, 4, 9, 0, 5, 6, 7, 8]);
    }

    #[test]
    fn swap_segments_wraps() {
        let mut t = ArrayTour::new((0..8).collect());
        let mut buf = Vec::new();
        let ends = t.swap_segments(6, 2, 3, &mut buf);
        // after 6: [7,0] then [1,2,3] -> [1,2,3,7,0]
        assert_eq!(ends, [6, 7, 0, 1, 3, 4]);
        expect_edges(&t, &[4, 5, 6, 1, 2, 3, 7, 0]);
    }
}
