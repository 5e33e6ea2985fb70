//! An anti-aliased polygon filler writing straight into an RGB buffer.
//!
//! Edges add their signed exact-area coverage to an accumulation buffer; one sweep per shape
//! turns running sums into coverage and blends the shape's colour. A shape is any set of closed
//! contours (non-zero fill, clamped), so holes are contours of opposite orientation and
//! overlapping strokes of one shape never double their opacity. Every buffer is sized once, so
//! drawing allocates nothing: general-purpose path fillers allocate their edge lists per call.

/// An RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub [u8; 3]);

/// A point in pixel coordinates (x right, y down; pixel `(i, j)` covers `[i, i+1) x [j, j+1)`).
pub type Px = [f32; 2];

/// Integer clip rectangle `[x0, x1) x [y0, y1)` in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Clip {
    /// Left column.
    pub x0: usize,
    /// Top row.
    pub y0: usize,
    /// One past the right column.
    pub x1: usize,
    /// One past the bottom row.
    pub y1: usize,
}

/// The canvas: an RGB image and the accumulation buffer.
#[derive(Debug, Clone)]
pub(crate) struct Canvas {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) rgb: Vec<u8>,
    /// `(width + 2) x height` cells; always zero between shapes.
    acc: Vec<f32>,
    clip: Clip,
    /// Per row, the touched cells `[lo, hi]` of the current shape (`lo > hi`: none). Every
    /// closed contour's contributions to a row sum to zero, so cells outside need no sweep.
    row_lo: Vec<usize>,
    row_hi: Vec<usize>,
    /// Bounding box of the current shape's touched cells.
    bx0: usize,
    bx1: usize,
    by0: usize,
    by1: usize,
}

impl Canvas {
    pub(crate) fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            rgb: vec![0; width * height * 3],
            acc: vec![0.0; (width + 2) * height],
            row_lo: vec![usize::MAX; height],
            row_hi: vec![0; height],
            clip: Self::full_clip(width, height),
            bx0: usize::MAX,
            bx1: 0,
            by0: usize::MAX,
            by1: 0,
        }
    }

    fn full_clip(width: usize, height: usize) -> Clip {
        Clip {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// Fills the whole image with `c`.
    pub(crate) fn clear(&mut self, c: Rgb) {
        let row = self.width * 3;
        if row == 0 {
            return;
        }
        for (i, b) in self.rgb[..row].iter_mut().enumerate() {
            *b = c.0[i % 3];
        }
        let (first, rest) = self.rgb.split_at_mut(row);
        for r in rest.chunks_exact_mut(row) {
            r.copy_from_slice(first);
        }
    }

    /// Restricts the following shapes to `clip` (intersected with the image).
    pub(crate) fn set_clip(&mut self, clip: Option<Clip>) {
        let full = Self::full_clip(self.width, self.height);
        self.clip = match clip {
            None => full,
            Some(c) => Clip {
                x0: c.x0.min(full.x1),
                y0: c.y0.min(full.y1),
                x1: c.x1.min(full.x1).max(c.x0.min(full.x1)),
                y1: c.y1.min(full.y1).max(c.y0.min(full.y1)),
            },
        };
    }

    /// Adds the closed contour through `pts` to the current shape.
    pub(crate) fn contour(&mut self, pts: &[Px]) {
        if pts.len() < 3 {
            return;
        }
        for i in 0..pts.len() {
            let j = if i + 1 == pts.len() { 0 } else { i + 1 };
            self.edge(pts[i], pts[j]);
        }
    }

    /// Adds one directed edge, split at the clip's vertical sides so that the parts outside
    /// can be projected onto them exactly.
    pub(crate) fn edge(&mut self, a: Px, b: Px) {
        if !(a[0].is_finite() && a[1].is_finite() && b[0].is_finite() && b[1].is_finite()) {
            return;
        }
        let (lo, hi) = (self.clip.x0 as f32, self.clip.x1 as f32);
        let mut ts = [0.0f32, 1.0, 1.0, 1.0];
        let mut n = 1;
        let dx = b[0] - a[0];
        if dx != 0.0 {
            for x in [lo, hi] {
                let t = (x - a[0]) / dx;
                if t > 0.0 && t < 1.0 {
                    ts[n] = t;
                    n += 1;
                }
            }
        }
        ts[n] = 1.0;
        if n == 3 && ts[2] < ts[1] {
            ts.swap(1, 2);
        }
        let at = |t: f32| [a[0] + dx * t, a[1] + (b[1] - a[1]) * t];
        for k in 0..n {
            let (p, q) = (at(ts[k]), at(ts[k + 1]));
            self.clipped_edge([p[0].clamp(lo, hi), p[1]], [q[0].clamp(lo, hi), q[1]]);
        }
    }

    /// Accumulates an edge whose x lies within the clip; rows outside the clip are skipped.
    fn clipped_edge(&mut self, a: Px, b: Px) {
        if a[1] == b[1] {
            return;
        }
        let (dir, p, q) = if a[1] < b[1] {
            (1.0f32, a, b)
        } else {
            (-1.0, b, a)
        };
        let y_lo = p[1].max(self.clip.y0 as f32);
        let y_hi = q[1].min(self.clip.y1 as f32);
        if y_lo >= y_hi {
            return;
        }
        let slope = (q[0] - p[0]) / (q[1] - p[1]);
        let stride = self.width + 2;
        let row0 = y_lo.floor() as usize;
        let row1 = (y_hi.ceil() as usize).min(self.clip.y1);
        let (mut xmin, mut xmax) = (f32::INFINITY, f32::NEG_INFINITY);
        for row in row0..row1 {
            let ya = (row as f32).max(y_lo);
            let yb = ((row + 1) as f32).min(y_hi);
            if yb <= ya {
                continue;
            }
            let d = dir * (yb - ya);
            // Rounding may carry an interpolated x past an end (one clamped to a clip side,
            // e.g. to a hair below 0): keep it within the edge's own x range.
            let (ex0, ex1) = (p[0].min(q[0]), p[0].max(q[0]));
            let xa = (p[0] + (ya - p[1]) * slope).clamp(ex0, ex1);
            let xb = (p[0] + (yb - p[1]) * slope).clamp(ex0, ex1);
            let (x0, x1) = if xa < xb { (xa, xb) } else { (xb, xa) };
            xmin = xmin.min(x0);
            xmax = xmax.max(x1);
            self.row_lo[row] = self.row_lo[row].min(x0.floor().max(0.0) as usize);
            self.row_hi[row] = self.row_hi[row].max(x1.ceil() as usize + 1);
            let cells = &mut self.acc[row * stride..(row + 1) * stride];
            let i0 = x0.floor();
            let c0 = i0 as usize;
            if x1 <= i0 + 1.0 {
                // Within one column: the part right of the edge's mean x lands there, the
                // rest one column on.
                let m = 0.5 * (x0 + x1) - i0;
                cells[c0] += d * (1.0 - m);
                cells[c0 + 1] += d * m;
            } else {
                // Spanning columns: the coverage grows linearly between the two ends.
                let inv = 1.0 / (x1 - x0);
                let f0 = x0 - i0;
                let i1 = x1.ceil();
                let c1 = i1 as usize;
                let f1 = x1 - (i1 - 1.0);
                let first = 0.5 * inv * (1.0 - f0) * (1.0 - f0);
                let last = 0.5 * inv * f1 * f1;
                cells[c0] += d * first;
                let mut covered = first;
                for (k, cell) in cells[c0 + 1..c1 - 1].iter_mut().enumerate() {
                    let step = if k == 0 {
                        inv * (1.5 - f0) - first
                    } else {
                        inv
                    };
                    *cell += d * step;
                    covered += step;
                }
                cells[c1 - 1] += d * (1.0 - covered - last);
                cells[c1] += d * last;
            }
        }
        if xmin <= xmax {
            self.bx0 = self.bx0.min(xmin.floor().max(0.0) as usize);
            self.bx1 = self.bx1.max(xmax.ceil() as usize + 1);
            self.by0 = self.by0.min(row0);
            self.by1 = self.by1.max(row1);
        }
    }

    /// Blends the current shape in `c` at opacity `alpha` and resets the accumulation.
    pub(crate) fn fill(&mut self, c: Rgb, alpha: f32) {
        if self.bx0 > self.bx1 || self.by0 >= self.by1 {
            self.reset_bbox();
            return;
        }
        let stride = self.width + 2;
        let a = alpha.clamp(0.0, 1.0) * 256.0;
        let (cr, cg, cb) = (c.0[0] as u32, c.0[1] as u32, c.0[2] as u32);
        for row in self.by0..self.by1 {
            let (lo, hi) = (self.row_lo[row], self.row_hi[row].min(stride - 1));
            self.row_lo[row] = usize::MAX;
            self.row_hi[row] = 0;
            if lo > hi {
                continue;
            }
            let cells = &mut self.acc[row * stride + lo..row * stride + hi + 1];
            let px = &mut self.rgb[row * self.width * 3..(row + 1) * self.width * 3];
            let mut sum = 0.0f32;
            for (x, cell) in (lo..).zip(cells.iter_mut()) {
                sum += *cell;
                *cell = 0.0;
                if x >= self.width {
                    continue;
                }
                let t = (sum.abs().min(1.0) * a) as u32;
                if t == 0 {
                    continue;
                }
                let o = &mut px[x * 3..x * 3 + 3];
                let s = 256 - t;
                o[0] = ((o[0] as u32 * s + cr * t) >> 8) as u8;
                o[1] = ((o[1] as u32 * s + cg * t) >> 8) as u8;
                o[2] = ((o[2] as u32 * s + cb * t) >> 8) as u8;
            }
        }
        self.reset_bbox();
    }

    fn reset_bbox(&mut self) {
        self.bx0 = usize::MAX;
        self.bx1 = 0;
        self.by0 = usize::MAX;
        self.by1 = 0;
    }

    /// Sets one pixel (text), inside the image and the clip only.
    #[inline]
    pub(crate) fn put(&mut self, x: i64, y: i64, c: Rgb) {
        let cl = self.clip;
        if x < cl.x0 as i64 || y < cl.y0 as i64 || x >= cl.x1 as i64 || y >= cl.y1 as i64 {
            return;
        }
        let i = (y as usize * self.width + x as usize) * 3;
        self.rgb[i..i + 3].copy_from_slice(&c.0);
    }

    /// The colour at pixel `(x, y)`.
    pub(crate) fn get(&self, x: usize, y: usize) -> Rgb {
        let i = (y * self.width + x) * 3;
        Rgb([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coverage_of_square(x0: f32, y0: f32, s: f32) -> f32 {
        let mut c = Canvas::new(16, 16);
        c.clear(Rgb([0, 0, 0]));
        c.contour(&[[x0, y0], [x0 + s, y0], [x0 + s, y0 + s], [x0, y0 + s]]);
        c.fill(Rgb([255, 255, 255]), 1.0);
        c.rgb.iter().step_by(3).map(|&v| v as f32 / 255.0).sum()
    }

    #[test]
    fn area_is_conserved_and_buffer_reset() {
        for (x, y, s) in [
            (2.0f32, 3.0f32, 5.0f32),
            (2.3, 3.7, 4.4),
            (0.5, 0.5, 9.9),
            (-3.0, -2.0, 8.0),
        ] {
            let want = {
                let cx = (x + s).min(16.0) - x.max(0.0);
                let cy = (y + s).min(16.0) - y.max(0.0);
                cx * cy
            };
            let got = coverage_of_square(x, y, s);
            assert!(
                (got - want).abs() < 0.1 * want.max(1.0),
                "{x} {y} {s}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn a_sloped_triangle_has_its_area() {
        let mut c = Canvas::new(40, 40);
        c.clear(Rgb([0, 0, 0]));
        c.contour(&[[1.3, 2.1], [37.7, 9.4], [12.2, 35.9]]);
        c.fill(Rgb([255, 255, 255]), 1.0);
        let got: f32 = c.rgb.iter().step_by(3).map(|&v| v as f32 / 255.0).sum();
        let (a, b, d) = ([1.3f32, 2.1], [37.7f32, 9.4], [12.2f32, 35.9]);
        let want = 0.5 * ((b[0] - a[0]) * (d[1] - a[1]) - (d[0] - a[0]) * (b[1] - a[1])).abs();
        assert!((got - want).abs() < 2.0, "{got} vs {want}");
        assert!(c.acc.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn edges_crossing_the_clip_sides_never_leave_the_buffer() {
        // Interpolated x can round past an end clamped to a clip side (a hair below 0 at
        // the left edge); many shapes cut by both sides at odd slopes must fill cleanly.
        let mut c = Canvas::new(32, 24);
        let mut seed = 0x9e37_79b9_u32;
        let mut next = move || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        for clip in [
            None,
            Some(Clip {
                x0: 5,
                y0: 3,
                x1: 20,
                y1: 18,
            }),
        ] {
            c.set_clip(clip);
            for _ in 0..20_000 {
                let pts: [Px; 3] =
                    std::array::from_fn(|_| [next() * 60.0 - 14.0, next() * 40.0 - 8.0]);
                c.contour(&pts);
                c.fill(Rgb([255, 255, 255]), 1.0);
            }
        }
        assert!(c.acc.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn a_hole_stays_unpainted() {
        let mut c = Canvas::new(20, 20);
        c.clear(Rgb([0, 0, 0]));
        c.contour(&[[1.0, 1.0], [19.0, 1.0], [19.0, 19.0], [1.0, 19.0]]);
        c.contour(&[[5.0, 5.0], [5.0, 15.0], [15.0, 15.0], [15.0, 5.0]]);
        c.fill(Rgb([255, 0, 0]), 1.0);
        assert_eq!(c.get(10, 10), Rgb([0, 0, 0]));
        assert_eq!(c.get(2, 10), Rgb([255, 0, 0]));
    }
}
