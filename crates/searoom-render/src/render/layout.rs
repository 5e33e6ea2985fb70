//! Where things go in a picture: the world-to-pixel transform of a view and the velocity
//! inset's placement.

use searoom_sim::Vec2;

use super::panel::cone_apex;
use super::{Renderer, View};
use crate::frame::Frame;
use crate::raster::{Clip, Px};

/// World (or velocity) to pixel: `px = x0 + (p.x - c.x) s`, `py = y0 - (p.y - c.y) s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// World point at the pixel origin `(x0, y0)`.
    pub center: Vec2,
    /// Pixels per unit (per metre, or per m/s in the panel).
    pub scale: f64,
    /// Pixel position of `center`.
    pub origin: (f64, f64),
}

impl Transform {
    /// Pixel coordinates (continuous: pixel `(i, j)` spans `[i, i+1) x [j, j+1)`).
    pub fn to_pixel(&self, p: Vec2) -> (f64, f64) {
        (
            self.origin.0 + (p.x - self.center.x) * self.scale,
            self.origin.1 - (p.y - self.center.y) * self.scale,
        )
    }

    /// The inverse of [`Transform::to_pixel`].
    pub fn to_world(&self, x: f64, y: f64) -> Vec2 {
        Vec2::new(
            self.center.x + (x - self.origin.0) / self.scale,
            self.center.y - (y - self.origin.1) / self.scale,
        )
    }

    pub(super) fn px(&self, p: Vec2) -> Px {
        let (x, y) = self.to_pixel(p);
        [x as f32, y as f32]
    }
}

/// The inset's placement and its velocity transform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanelLayout {
    /// Pixel rectangle of the inset.
    pub rect: Clip,
    /// Velocity (m/s) to pixel.
    pub transform: Transform,
    /// Speed from the centre to the inset's side (m/s): own ship's fastest reachable,
    /// present, commanded or executed speed and the cones' apexes (up to twice that), plus a
    /// quarter.
    pub speed: f64,
}

/// A "nice" round number (1, 2 or 5 times a power of ten) not above `x`.
pub fn nice_below(x: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    for m in [5.0, 2.0, 1.0] {
        if m * p <= x {
            return m * p;
        }
    }
    p
}

impl Renderer {
    /// The world-to-pixel transform `frame` is drawn with.
    pub fn view_transform(&self, frame: &Frame) -> Transform {
        let (w, h) = (self.width() as f64, self.height() as f64);
        let short = w.min(h);
        let origin = (w / 2.0, h / 2.0);
        let (center, span) = match self.config.view {
            View::FollowOwn { span_m } => {
                (frame.own().map_or(Vec2::zeros(), |s| s.position), span_m)
            }
            View::Fixed { center, span_m } => (center, span_m),
            View::FitScenario => {
                let (lo, hi) = frame_extent(frame);
                let c = (lo + hi) / 2.0;
                let ext = hi - lo;
                // Fit both axes, as metres across the shorter side.
                let need = (ext.x * short / w).max(ext.y * short / h);
                (c, need * 1.08)
            }
        };
        let span = if span.is_finite() && span > 0.0 {
            span
        } else {
            1.0
        };
        Transform {
            center,
            scale: short / span,
            origin,
        }
    }

    /// Where the velocity inset sits and how it maps velocities, for `frame`.
    pub fn panel_layout(&self, frame: &Frame) -> PanelLayout {
        let (w, h) = (self.width(), self.height());
        let short = w.min(h) as f64;
        let side = (self.config.panel_fraction.clamp(0.05, 1.0) * short).round() as usize;
        let margin = ((short * 0.015).round() as usize).min(w.saturating_sub(side) / 2);
        let x1 = w.saturating_sub(margin);
        let rect = Clip {
            x0: x1.saturating_sub(side),
            y0: margin.min(h),
            x1,
            y1: (margin + side).min(h),
        };
        let p = &frame.panel;
        let mut speed = p.own_velocity.norm().max(0.5);
        if let Some(v) = p.vcs {
            speed = speed.max(v.center().norm() + v.speed_range().1);
        }
        for u in [p.commanded, p.executed].into_iter().flatten() {
            speed = speed.max(u.norm());
        }
        // Show the cones' apexes (the other ships' velocities) too, unless one is so fast that
        // own ship's choices would shrink to a dot.
        let apex = p
            .cones
            .iter()
            .map(|c| cone_apex(c).norm())
            .fold(0.0, f64::max);
        speed = speed.max(apex.min(2.0 * speed)) * 1.25;
        let half = (rect.x1 - rect.x0) as f64 / 2.0;
        PanelLayout {
            rect,
            transform: Transform {
                center: Vec2::zeros(),
                scale: half / speed,
                origin: (rect.x0 as f64 + half, rect.y0 as f64 + half),
            },
            speed,
        }
    }
}

/// Smallest box around everything static and moving in the frame (the bounds if given).
fn frame_extent(frame: &Frame) -> (Vec2, Vec2) {
    if let Some(b) = frame.bounds {
        return b;
    }
    let mut lo = Vec2::repeat(f64::INFINITY);
    let mut hi = Vec2::repeat(f64::NEG_INFINITY);
    let mut add = |p: Vec2, r: f64| {
        lo = lo.inf(&(p - Vec2::repeat(r)));
        hi = hi.sup(&(p + Vec2::repeat(r)));
    };
    for s in &frame.ships {
        add(s.position, s.radius);
    }
    for d in &frame.discs {
        add(d.center, d.radius);
    }
    for &p in &frame.polygon_vertices {
        add(p, 0.0);
    }
    if let Some((g, r)) = frame.goal {
        add(g, r);
    }
    if !lo.x.is_finite() {
        return (Vec2::repeat(-50.0), Vec2::repeat(50.0));
    }
    let pad = (hi - lo).max() * 0.05 + 10.0;
    (lo - Vec2::repeat(pad), hi + Vec2::repeat(pad))
}
