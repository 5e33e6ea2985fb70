//! Strokes and outlines added to the canvas's current shape: circles, segments, polylines.

use std::f64::consts::TAU;

use crate::raster::{Canvas, Px};

/// Counter-clockwise (in the y-up sense) circle of radius `r` around `c`; `ccw = false`
/// reverses it, for holes.
pub(super) fn circle(out: &mut Vec<Px>, c: Px, r: f32, ccw: bool) {
    if !(r > 0.0 && r.is_finite()) {
        return;
    }
    let n = ((r * 1.2) as usize).clamp(16, 160);
    for k in 0..n {
        let a = TAU as f32 * k as f32 / n as f32;
        let a = if ccw { a } else { -a };
        // Pixel y points down: a y-up counter-clockwise turn negates the sine.
        out.push([c[0] + r * a.cos(), c[1] - r * a.sin()]);
    }
}

/// Reverses `pts` if needed so that its signed area is positive in the y-up sense.
pub(super) fn orient_ccw(pts: &mut [Px]) {
    let n = pts.len();
    let mut area = 0.0;
    for i in 0..n {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        area += a[0] * b[1] - b[0] * a[1];
    }
    // Pixel y is down, so a y-up positive area is negative here.
    if area > 0.0 {
        pts.reverse();
    }
}

/// Adds a line segment of `width` px to the current shape as a quad, oriented like
/// [`circle`] so that overlapping pieces of one stroke add up instead of cancelling.
pub(super) fn add_segment(canvas: &mut Canvas, a: Px, b: Px, width: f32) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let n = (dx * dx + dy * dy).sqrt();
    if n.is_nan() || n <= 1e-6 {
        return;
    }
    let h = width / 2.0;
    let (nx, ny) = (-dy / n * h, dx / n * h);
    let mut q = [
        [a[0] - nx, a[1] - ny],
        [b[0] - nx, b[1] - ny],
        [b[0] + nx, b[1] + ny],
        [a[0] + nx, a[1] + ny],
    ];
    orient_ccw(&mut q);
    canvas.contour(&q);
}

/// Adds a polyline stroke (joints filled with small discs) to the current shape.
pub(super) fn stroke_points(canvas: &mut Canvas, pts: &[Px], closed: bool, width: f32) {
    let n = pts.len();
    if n < 2 {
        return;
    }
    let segs = if closed { n } else { n - 1 };
    for i in 0..segs {
        add_segment(canvas, pts[i], pts[(i + 1) % n], width);
    }
    if width > 2.0 {
        let mut joint = [[0.0f32; 2]; 8];
        for p in pts
            .iter()
            .take(if closed { n } else { n - 1 })
            .skip(usize::from(!closed))
        {
            for (k, j) in joint.iter_mut().enumerate() {
                let a = TAU as f32 * k as f32 / 8.0;
                *j = [p[0] + width / 2.0 * a.cos(), p[1] - width / 2.0 * a.sin()];
            }
            canvas.contour(&joint);
        }
    }
}
