//! The velocity inset in the manner of the paper's figure 2: own ship's VCS, the VO, IVO or
//! HIVO cones of the contacts, and the commanded and executed velocities.

use std::f64::consts::{PI, TAU};
use std::fmt::Write as _;

use searoom_geometry::{Cone, ConeKind, Vcs, VelocityObstacle};
use searoom_sim::Vec2;

use super::Renderer;
use super::layout::{PanelLayout, Transform, nice_below};
use super::stroke::{add_segment, circle, orient_ccw, stroke_points};
use crate::font::{GLYPH_H, TextBuf, draw_text};
use crate::frame::Frame;
use crate::raster::{Px, Rgb};

impl Renderer {
    pub(super) fn draw_panel(&mut self, frame: &Frame, ts: i64) {
        let col = self.config.colours;
        let layout = self.panel_layout(frame);
        let r = layout.rect;
        if r.x1 <= r.x0 + 4 || r.y1 <= r.y0 + 4 {
            return;
        }
        let vt = layout.transform;
        let (x0, y0, x1, y1) = (r.x0 as f32, r.y0 as f32, r.x1 as f32, r.y1 as f32);
        self.canvas.set_clip(None);
        self.pts.clear();
        self.pts.extend([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]);
        self.canvas.contour(&self.pts);
        self.canvas.fill(col.panel, 0.92);
        self.canvas.set_clip(Some(r));

        // Axes through the origin and a speed ring at a round value.
        let o = vt.px(Vec2::zeros());
        self.segment([x0, o[1]], [x1, o[1]], 1.0);
        self.segment([o[0], y0], [o[0], y1], 1.0);
        self.canvas.fill(col.axes, 1.0);
        let ring = nice_below(layout.speed * 0.8);
        let ring_px = (ring * vt.scale) as f32;
        self.ring(o, ring_px, 1.0, col.axes, 0.8);

        if let Some(v) = frame.panel.vcs {
            self.draw_vcs(&vt, &v);
        }
        // Fills one by one, so that overlaps darken; outlines one shape per colour on top.
        for pass in [None, Some(ConeKind::Vo), Some(ConeKind::Ivo)] {
            for k in 0..frame.panel.cones.len() {
                let vo = frame.panel.cones[k];
                self.draw_cone(&vt, &layout, &vo, pass);
            }
            match pass {
                Some(ConeKind::Vo) => self.canvas.fill(col.vo, 0.9),
                Some(_) => self.canvas.fill(col.ivo, 0.9),
                None => {}
            }
        }
        let p = &frame.panel;
        self.pts.clear();
        circle(&mut self.pts, vt.px(p.own_velocity), 2.5, true);
        self.canvas.contour(&self.pts);
        self.canvas.fill(col.text, 0.7);
        if let Some(u) = p.commanded {
            let tip = vt.px(u);
            self.arrow(o, tip, 1.6);
            self.canvas.fill(col.commanded, 1.0);
            self.ring(tip, 4.0, 1.5, col.commanded, 1.0);
        }
        if let Some(u) = p.executed {
            let tip = vt.px(u);
            self.arrow(o, tip, 1.6);
            self.canvas.fill(col.executed, 1.0);
            self.pts.clear();
            circle(&mut self.pts, tip, 3.0, true);
            self.canvas.contour(&self.pts);
            self.canvas.fill(col.executed, 1.0);
        }

        // Captions: the axes' unit at the ring, and what the cones are.
        let mut buf = TextBuf::new();
        let _ = write!(buf, "{} m/s", ring);
        let tx = o[0] + ring_px * std::f32::consts::FRAC_1_SQRT_2 + 2.0;
        let ty = o[1] - ring_px * std::f32::consts::FRAC_1_SQRT_2 - (GLYPH_H * ts) as f32;
        draw_text(
            &mut self.canvas,
            tx as i64,
            ty as i64,
            buf.as_str(),
            ts,
            col.axes,
        );
        let caption = match frame.panel.cones.first().map(|c| c.kind()) {
            Some(ConeKind::Vo) => "velocity: vo",
            Some(ConeKind::Ivo) => "velocity: ivo",
            Some(ConeKind::Hivo) => "velocity: hivo",
            None => "velocity",
        };
        draw_text(
            &mut self.canvas,
            r.x0 as i64 + 3 * ts,
            r.y0 as i64 + 3 * ts,
            caption,
            ts,
            col.text,
        );
        self.canvas.set_clip(None);
        self.pts.clear();
        self.pts.extend([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]);
        stroke_points(&mut self.canvas, &self.pts, true, 1.5);
        self.canvas.fill(col.panel_border, 1.0);
    }

    fn arrow(&mut self, from: Px, tip: Px, width: f32) {
        self.segment(from, tip, width);
        let (dx, dy) = (tip[0] - from[0], tip[1] - from[1]);
        let n = (dx * dx + dy * dy).sqrt();
        if n < 1.0 {
            return;
        }
        let (ux, uy) = (dx / n, dy / n);
        let h = 7.0f32.min(n * 0.5);
        let back = [tip[0] - ux * h, tip[1] - uy * h];
        self.pts.clear();
        self.pts.extend([
            tip,
            [back[0] - uy * h * 0.45, back[1] + ux * h * 0.45],
            [back[0] + uy * h * 0.45, back[1] - ux * h * 0.45],
        ]);
        orient_ccw(&mut self.pts);
        self.canvas.contour(&self.pts);
    }

    /// The VCS: an annular sector (or a full annulus) filled, then outlined.
    fn draw_vcs(&mut self, vt: &Transform, v: &Vcs) {
        let col = self.config.colours;
        let (lo, hi) = v.speed_range();
        let c = vt.px(v.center());
        let (lo_px, hi_px) = ((lo * vt.scale) as f32, (hi * vt.scale) as f32);
        if v.is_full_circle() {
            self.pts.clear();
            circle(&mut self.pts, c, hi_px, true);
            self.canvas.contour(&self.pts);
            self.pts.clear();
            circle(&mut self.pts, c, lo_px, false);
            self.canvas.contour(&self.pts);
            self.canvas.fill(col.vcs, 0.35);
            self.ring(c, hi_px, 1.2, col.vcs, 0.9);
            self.ring(c, lo_px, 1.2, col.vcs, 0.9);
            return;
        }
        let hw = v.half_width();
        let n = ((hi_px as f64 * hw) as usize).clamp(8, 96);
        self.pts.clear();
        for k in 0..=n {
            let off = -hw + 2.0 * hw * k as f64 / n as f64;
            self.pts.push(vt.px(v.velocity(hi, off)));
        }
        for k in 0..=n {
            let off = hw - 2.0 * hw * k as f64 / n as f64;
            self.pts.push(vt.px(v.velocity(lo, off)));
        }
        self.canvas.contour(&self.pts);
        self.canvas.fill(col.vcs, 0.35);
        stroke_points(&mut self.canvas, &self.pts, true, 1.2);
        self.canvas.fill(col.vcs, 0.9);
    }

    /// Fills the cone's pieces (`outline: None`) or adds the outlines of its pieces of one kind
    /// to the current shape.
    fn draw_cone(
        &mut self,
        vt: &Transform,
        layout: &PanelLayout,
        vo: &VelocityObstacle,
        outline: Option<ConeKind>,
    ) {
        let col = self.config.colours;
        let (vo_pass, ivo_pass) = match outline {
            None => (Some(None), Some(None)),
            Some(ConeKind::Vo) => (Some(Some(())), None),
            Some(_) => (None, Some(Some(()))),
        };
        // Long enough for the legs to leave the inset wherever the apex is.
        let reach = 4.0 * layout.speed;
        match vo {
            VelocityObstacle::Vo(c) => {
                if let Some(o) = vo_pass {
                    self.cone_piece(vt, c, reach, None, col.vo, o.is_some());
                }
            }
            VelocityObstacle::Ivo(c) => {
                if let Some(o) = ivo_pass {
                    self.cone_piece(vt, c, reach, None, col.ivo, o.is_some());
                }
            }
            VelocityObstacle::Hivo(h) => {
                // Eq. 3: the IVO on the side own ship's relative velocity is on, the VO on
                // the other. Find the IVO side from the public selection test.
                let v_o = h.vo.apex();
                let p = h.vo.relative_position();
                let n = p.norm();
                if n == 0.0 {
                    return;
                }
                let left = Vec2::new(-p.y, p.x) / n;
                let probe = 1e-3 * (1.0 + layout.speed);
                let side = if h.selected(v_o + left * probe) == ConeKind::Ivo {
                    1.0
                } else if h.selected(v_o - left * probe) == ConeKind::Ivo {
                    -1.0
                } else {
                    0.0
                };
                if let Some(o) = vo_pass {
                    let half = (side != 0.0).then_some((v_o, left * -side));
                    self.cone_piece(vt, &h.vo, reach, half, col.vo, o.is_some());
                }
                if let (Some(o), true) = (ivo_pass, side != 0.0) {
                    let half = Some((v_o, left * side));
                    self.cone_piece(vt, &h.ivo(), reach, half, col.ivo, o.is_some());
                }
            }
        }
    }

    /// Fills one cone, or adds its outline to the current shape, optionally only where `(u - point) . normal >= 0`.
    fn cone_piece(
        &mut self,
        vt: &Transform,
        c: &Cone,
        reach: f64,
        half: Option<(Vec2, Vec2)>,
        colour: Rgb,
        outline: bool,
    ) {
        if c.is_empty() {
            return;
        }
        self.vpoly.clear();
        let apex = c.apex();
        let reach = reach + apex.norm();
        if c.is_overlap() {
            // Closing velocities: the half-plane (u - apex) . p > 0.
            let p = c.relative_position();
            let d = p / p.norm();
            let s = Vec2::new(-d.y, d.x) * reach;
            self.vpoly.extend([
                apex - s,
                apex - s + d * reach,
                apex + s + d * reach,
                apex + s,
            ]);
        } else if let (Some(l), Some(r)) = (c.left_leg(), c.right_leg()) {
            match c.cutoff() {
                None => self
                    .vpoly
                    .extend([apex, apex + r * reach, apex + l * reach]),
                Some((ctr, rad)) => {
                    let q = ctr - apex;
                    let tan = (q.norm_squared() - rad * rad).max(0.0).sqrt();
                    let (tl, tr) = (apex + l * tan, apex + r * tan);
                    self.vpoly.extend([tr, tr + r * reach, tl + l * reach, tl]);
                    // The near arc from the left tangent point round to the right one.
                    let a0 = (tl - ctr).y.atan2((tl - ctr).x);
                    let a1 = (tr - ctr).y.atan2((tr - ctr).x);
                    let mid = (-q.y).atan2(-q.x);
                    let mut sweep = wrap(a1 - a0);
                    if wrap(mid - a0) * sweep < 0.0 || wrap(mid - a0).abs() > sweep.abs() {
                        sweep -= sweep.signum() * TAU;
                    }
                    let n = ((rad * vt.scale * sweep.abs()) as usize).clamp(6, 64);
                    for k in 1..n {
                        let a = a0 + sweep * k as f64 / n as f64;
                        self.vpoly.push(ctr + Vec2::new(a.cos(), a.sin()) * rad);
                    }
                }
            }
        } else {
            return;
        }
        if let Some((point, normal)) = half {
            clip_half_plane(&self.vpoly, point, normal, &mut self.vclip);
            std::mem::swap(&mut self.vpoly, &mut self.vclip);
        }
        if self.vpoly.len() < 3 {
            return;
        }
        self.pts.clear();
        self.pts.extend(self.vpoly.iter().map(|&u| vt.px(u)));
        if outline {
            let n = self.pts.len();
            for i in 0..n {
                let (a, b) = (self.pts[i], self.pts[(i + 1) % n]);
                add_segment(&mut self.canvas, a, b, 1.2);
            }
        } else {
            self.canvas.contour(&self.pts);
            self.canvas.fill(colour, 0.32);
        }
    }
}

pub(super) fn cone_apex(c: &VelocityObstacle) -> Vec2 {
    match c {
        VelocityObstacle::Vo(c) | VelocityObstacle::Ivo(c) => c.apex(),
        VelocityObstacle::Hivo(h) => h.vo.apex(),
    }
}

fn wrap(a: f64) -> f64 {
    let mut a = a % TAU;
    if a > PI {
        a -= TAU;
    } else if a < -PI {
        a += TAU;
    }
    a
}

/// Keeps the part of `poly` where `(u - point) . normal >= 0` (one Sutherland-Hodgman pass).
fn clip_half_plane(poly: &[Vec2], point: Vec2, normal: Vec2, out: &mut Vec<Vec2>) {
    out.clear();
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (da, db) = ((a - point).dot(&normal), (b - point).dot(&normal));
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
}
