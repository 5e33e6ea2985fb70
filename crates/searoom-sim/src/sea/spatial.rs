//! A uniform hash grid over points for neighbour queries: rebuilt each step into buffers
//! allocated once, by a counting sort of the points into hashed cells.
//!
//! Each point lands in the square cell `floor(p / cell)`; cells are hashed into a power-of-two
//! number of buckets (at least twice the capacity, so buckets hold about one cell each). A query
//! visits the cells overlapping the square around its disc and, in each cell's bucket, keeps only
//! the points whose own cell is that cell, so a point is reported at most once even when two
//! cells share a bucket. Queries report candidates; callers apply their exact distance test.
//! Up to [`LINEAR_MAX`] points are not hashed at all: every query reports all of them, which
//! costs less than hashing and visiting cells.

use crate::Vec2;

/// The hash grid. Allocation-free after [`HashGrid::new`].
#[derive(Debug, Clone)]
pub struct HashGrid {
    cell: f64,
    inv_cell: f64,
    mask: usize,
    capacity: usize,
    len: usize,
    /// Bucket `b` holds `order[starts[b]..starts[b + 1]]`.
    starts: Vec<u32>,
    order: Vec<u32>,
    /// Each point's cell.
    cells: Vec<(i32, i32)>,
    cursor: Vec<u32>,
}

/// Point counts up to which queries scan every point instead of hashing.
pub const LINEAR_MAX: usize = 16;

#[inline]
fn cell_coord(x: f64, inv: f64) -> i32 {
    // Saturating cast: far-away or non-finite points land in edge cells and are still found.
    (x * inv).floor() as i32
}

#[inline]
fn hash(c: (i32, i32), mask: usize) -> usize {
    let h = (c.0 as u32 as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (c.1 as u32 as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    ((h ^ (h >> 29)) as usize) & mask
}

impl HashGrid {
    /// A grid for up to `capacity` points in square cells of side `cell` (m, > 0). A cell about
    /// the size of the usual query radius keeps queries to a few cells.
    pub fn new(capacity: usize, cell: f64) -> Self {
        assert!(
            cell.is_finite() && cell > 0.0,
            "cell size must be finite and > 0"
        );
        let buckets = (2 * capacity).next_power_of_two().max(16);
        Self {
            cell,
            inv_cell: 1.0 / cell,
            mask: buckets - 1,
            capacity,
            len: 0,
            starts: vec![0; buckets + 1],
            order: vec![0; capacity],
            cells: vec![(0, 0); capacity],
            cursor: vec![0; buckets],
        }
    }

    /// Cell side (m).
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Largest number of points.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Number of points indexed.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no point is indexed.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Indexes `points` (at most `capacity`); point `i` is reported as `i` by the queries.
    pub fn rebuild(&mut self, points: &[Vec2]) {
        assert!(
            points.len() <= self.capacity,
            "more points than the grid's capacity"
        );
        self.len = points.len();
        if self.len <= LINEAR_MAX {
            return;
        }
        self.starts.fill(0);
        for (i, p) in points.iter().enumerate() {
            let c = (
                cell_coord(p.x, self.inv_cell),
                cell_coord(p.y, self.inv_cell),
            );
            self.cells[i] = c;
            self.starts[hash(c, self.mask) + 1] += 1;
        }
        for b in 0..=self.mask {
            self.starts[b + 1] += self.starts[b];
        }
        self.cursor.copy_from_slice(&self.starts[..=self.mask]);
        for i in 0..self.len {
            let b = hash(self.cells[i], self.mask);
            self.order[self.cursor[b] as usize] = i as u32;
            self.cursor[b] += 1;
        }
    }

    /// [`HashGrid::rebuild`] for `n <= LINEAR_MAX` points, which are not hashed: every query
    /// reports all of them, so their positions are not needed.
    pub fn rebuild_linear(&mut self, n: usize) {
        assert!(
            n <= LINEAR_MAX && n <= self.capacity,
            "rebuild_linear takes at most LINEAR_MAX points, within the capacity"
        );
        self.len = n;
    }

    /// Calls `f` once for every indexed point that may lie within `radius` of `center`: every
    /// point whose cell meets the square `center +- radius` (a superset of the disc).
    pub fn for_each_candidate(&self, center: Vec2, radius: f64, mut f: impl FnMut(usize)) {
        if self.len <= LINEAR_MAX {
            (0..self.len).for_each(f);
            return;
        }
        let r = radius.max(0.0);
        let (x0, x1) = (
            cell_coord(center.x - r, self.inv_cell),
            cell_coord(center.x + r, self.inv_cell),
        );
        let (y0, y1) = (
            cell_coord(center.y - r, self.inv_cell),
            cell_coord(center.y + r, self.inv_cell),
        );
        let n_cells = (x1 as i64 - x0 as i64 + 1) * (y1 as i64 - y0 as i64 + 1);
        if n_cells >= self.len as i64 || n_cells > self.mask as i64 {
            // Visiting the cells would cost more than looking at every point.
            let (lo, hi) = ((x0, y0), (x1, y1));
            for i in 0..self.len {
                let c = self.cells[i];
                if c.0 >= lo.0 && c.0 <= hi.0 && c.1 >= lo.1 && c.1 <= hi.1 {
                    f(i);
                }
            }
            return;
        }
        for ix in x0..=x1 {
            for iy in y0..=y1 {
                let c = (ix, iy);
                let b = hash(c, self.mask);
                let (s, e) = (self.starts[b] as usize, self.starts[b + 1] as usize);
                for &i in &self.order[s..e] {
                    if self.cells[i as usize] == c {
                        f(i as usize);
                    }
                }
            }
        }
    }

    /// [`HashGrid::for_each_candidate`] restricted to indices from `first` on: each pair of a
    /// set once, without a per-candidate index test in the linear mode.
    pub fn for_each_candidate_from(
        &self,
        first: usize,
        center: Vec2,
        radius: f64,
        mut f: impl FnMut(usize),
    ) {
        if self.len <= LINEAR_MAX {
            (first..self.len).for_each(f);
        } else {
            self.for_each_candidate(center, radius, |i| {
                if i >= first {
                    f(i);
                }
            });
        }
    }

    /// Indices of the points within `radius` of `center` (distance `<= radius`), written into
    /// `out` in increasing order.
    pub fn within(&self, points: &[Vec2], center: Vec2, radius: f64, out: &mut Vec<usize>) {
        out.clear();
        let r2 = radius * radius;
        self.for_each_candidate(center, radius, |i| {
            if (points[i] - center).norm_squared() <= r2 {
                out.push(i);
            }
        });
        out.sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_points_across_cells_and_none_twice() {
        let pts: Vec<Vec2> = (0..50)
            .map(|i| Vec2::new((i % 10) as f64 * 7.0 - 30.0, (i / 10) as f64 * 9.0 - 20.0))
            .collect();
        let mut g = HashGrid::new(64, 10.0);
        g.rebuild(&pts);
        let mut out = Vec::new();
        g.within(&pts, Vec2::new(0.0, 0.0), 15.0, &mut out);
        let brute: Vec<usize> = (0..pts.len()).filter(|&i| pts[i].norm() <= 15.0).collect();
        assert_eq!(out, brute);
        let mut seen = vec![0; pts.len()];
        g.for_each_candidate(Vec2::zeros(), 1e9, |i| seen[i] += 1);
        assert!(seen.iter().all(|&n| n == 1));
        for (n, first) in [(50, 17), (12, 5), (12, 12)] {
            let mut g = HashGrid::new(64, 10.0);
            g.rebuild(&pts[..n]);
            let mut from = Vec::new();
            g.for_each_candidate_from(first, Vec2::zeros(), 15.0, |i| from.push(i));
            let mut all = Vec::new();
            g.for_each_candidate(Vec2::zeros(), 15.0, |i| all.push(i));
            all.retain(|&i| i >= first);
            from.sort_unstable();
            all.sort_unstable();
            assert_eq!(from, all, "n {n} first {first}");
        }
    }
}
