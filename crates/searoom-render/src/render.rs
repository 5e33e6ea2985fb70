//! The renderer: a [`Frame`] to an `(H, W, 3)` RGB buffer.

use std::f64::consts::{PI, TAU};
use std::fmt::Write as _;

use searoom_geometry::{Cone, ConeKind, Vcs, VelocityObstacle};
use searoom_sim::Vec2;

use crate::font::{GLYPH_H, TextBuf, draw_text, text_width};
use crate::frame::{Frame, Role, ShipView, encounter_label};
use crate::raster::{Canvas, Clip, Px, Rgb};

/// What part of the world the picture shows. North is always up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// Centred on own ship; `span_m` metres across the image's shorter side.
    FollowOwn {
        /// Metres across the shorter side.
        span_m: f64,
    },
    /// A fixed window.
    Fixed {
        /// World point at the image centre (m).
        center: Vec2,
        /// Metres across the shorter side.
        span_m: f64,
    },
    /// The scenario's bounds if it has them, else every ship, obstacle and the goal, with a
    /// margin.
    FitScenario,
}

/// Colours of everything drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Colours {
    /// Open water.
    pub water: Rgb,
    /// Static obstacles.
    pub land: Rgb,
    /// The scenario's box outline.
    pub bounds: Rgb,
    /// Own ship's hull, safety disc and trail.
    pub own: Rgb,
    /// Targets' hulls, safety discs and trails.
    pub target: Rgb,
    /// Own ship's goal.
    pub goal: Rgb,
    /// Text and the scale bar.
    pub text: Rgb,
    /// Behind labels.
    pub label_background: Rgb,
    /// Head-on label.
    pub head_on: Rgb,
    /// Give-way and overtaking labels (own ship must act).
    pub give_way: Rgb,
    /// Stand-on and overtaken labels (own ship keeps course).
    pub stand_on: Rgb,
    /// Velocity panel background.
    pub panel: Rgb,
    /// Velocity panel border.
    pub panel_border: Rgb,
    /// Velocity axes and the speed ring.
    pub axes: Rgb,
    /// Own VCS.
    pub vcs: Rgb,
    /// VO cones (and the VO half of a HIVO).
    pub vo: Rgb,
    /// IVO cones (and the IVO half of a HIVO).
    pub ivo: Rgb,
    /// The commanded velocity.
    pub commanded: Rgb,
    /// The executed velocity.
    pub executed: Rgb,
}

impl Default for Colours {
    /// A light chart palette: pale water, sand land, green own ship, slate targets; warm cones
    /// (red VO, orange IVO) over a green VCS, blue command, magenta executed velocity.
    fn default() -> Self {
        Self {
            water: Rgb([206, 226, 241]),
            land: Rgb([205, 186, 140]),
            bounds: Rgb([120, 140, 160]),
            own: Rgb([0, 140, 80]),
            target: Rgb([55, 65, 90]),
            goal: Rgb([230, 150, 0]),
            text: Rgb([20, 24, 32]),
            label_background: Rgb([255, 255, 255]),
            head_on: Rgb([200, 90, 0]),
            give_way: Rgb([200, 20, 20]),
            stand_on: Rgb([20, 80, 200]),
            panel: Rgb([250, 250, 248]),
            panel_border: Rgb([40, 44, 52]),
            axes: Rgb([150, 150, 150]),
            vcs: Rgb([60, 170, 90]),
            vo: Rgb([215, 35, 35]),
            ivo: Rgb([245, 145, 20]),
            commanded: Rgb([30, 90, 220]),
            executed: Rgb([170, 0, 170]),
        }
    }
}

/// How the picture is laid out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderConfig {
    /// Which part of the world.
    pub view: View,
    /// Whether to draw the velocity inset.
    pub show_panel: bool,
    /// Side of the (square, top-right) inset as a fraction of the image's shorter side.
    pub panel_fraction: f64,
    /// Colours.
    pub colours: Colours,
    /// Hulls shorter than this on screen are scaled up to it (px), so that small craft stay
    /// visible at wide views.
    pub min_hull_px: f64,
    /// Length of the velocity line drawn ahead of each ship (s of travel; 0: none).
    pub velocity_lead: f64,
}

impl Default for RenderConfig {
    fn default() -> Self {
        Self {
            view: View::FollowOwn { span_m: 1000.0 },
            show_panel: true,
            panel_fraction: 0.36,
            colours: Colours::default(),
            min_hull_px: 12.0,
            velocity_lead: 60.0,
        }
    }
}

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

    fn px(&self, p: Vec2) -> Px {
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

/// Draws frames into a reused RGB buffer.
#[derive(Debug, Clone)]
pub struct Renderer {
    config: RenderConfig,
    canvas: Canvas,
    pts: Vec<Px>,
    vpoly: Vec<Vec2>,
    vclip: Vec<Vec2>,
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
    /// A renderer for `width x height` pictures (each at least 1 pixel).
    pub fn new(width: usize, height: usize, config: RenderConfig) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        Self {
            config,
            canvas: Canvas::new(width, height),
            pts: Vec::with_capacity(2048),
            vpoly: Vec::with_capacity(256),
            vclip: Vec::with_capacity(256),
        }
    }

    /// Image width (px).
    pub fn width(&self) -> usize {
        self.canvas.width
    }

    /// Image height (px).
    pub fn height(&self) -> usize {
        self.canvas.height
    }

    /// The layout.
    pub fn config(&self) -> &RenderConfig {
        &self.config
    }

    /// Changes the layout (the buffer stays).
    pub fn set_config(&mut self, config: RenderConfig) {
        self.config = config;
    }

    /// The last picture, `H * W * 3` bytes, row-major RGB.
    pub fn pixels(&self) -> &[u8] {
        &self.canvas.rgb
    }

    /// The colour of pixel `(x, y)` of the last picture.
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        self.canvas.get(x, y).0
    }

    /// The last picture as PNG bytes.
    pub fn encode_png(&self) -> Result<Vec<u8>, String> {
        let (w, h) = (self.width(), self.height());
        let mut pm = tiny_skia::Pixmap::new(w as u32, h as u32).ok_or("empty image")?;
        for (o, i) in pm
            .data_mut()
            .chunks_exact_mut(4)
            .zip(self.canvas.rgb.chunks_exact(3))
        {
            o[..3].copy_from_slice(i);
            o[3] = 255;
        }
        pm.encode_png().map_err(|e| e.to_string())
    }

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

    /// Draws `frame` and returns the picture, `H * W * 3` bytes, row-major RGB.
    pub fn render(&mut self, frame: &Frame) -> &[u8] {
        let col = self.config.colours;
        self.canvas.set_clip(None);
        self.canvas.clear(col.water);
        let t = self.view_transform(frame);
        let ts = self.text_scale();

        if let Some((lo, hi)) = frame.bounds {
            let c = [lo, Vec2::new(hi.x, lo.y), hi, Vec2::new(lo.x, hi.y)];
            // One shape per side: a closed outline's rows would span the whole picture.
            for k in 0..4 {
                self.segment(t.px(c[k]), t.px(c[(k + 1) % 4]), 1.5);
                self.canvas.fill(col.bounds, 0.8);
            }
        }
        for d in &frame.discs {
            self.pts.clear();
            circle(
                &mut self.pts,
                t.px(d.center),
                (d.radius * t.scale) as f32,
                true,
            );
            self.canvas.contour(&self.pts);
            self.canvas.fill(col.land, 1.0);
        }
        for poly in frame.polygons() {
            self.pts.clear();
            self.pts.extend(poly.iter().map(|&p| t.px(p)));
            self.canvas.contour(&self.pts);
            self.canvas.fill(col.land, 1.0);
            stroke_points(&mut self.canvas, &self.pts, true, 1.0);
            self.canvas.fill(darker(col.land), 1.0);
        }
        if let Some((g, r)) = frame.goal {
            let c = t.px(g);
            let rp = ((r * t.scale) as f32).max(4.0);
            self.pts.clear();
            circle(&mut self.pts, c, rp, true);
            self.canvas.contour(&self.pts);
            self.canvas.fill(col.goal, 0.25);
            self.ring(c, rp, 1.5, col.goal, 1.0);
            let k = 4.0 + rp * 0.3;
            self.segment([c[0] - k, c[1]], [c[0] + k, c[1]], 1.5);
            self.segment([c[0], c[1] - k], [c[0], c[1] + k], 1.5);
            self.canvas.fill(col.goal, 1.0);
        }
        for s in &frame.ships {
            let Some((older, newer)) = frame.trails.get(s.id) else {
                continue;
            };
            // Points closer than 2 px to the last kept one add edges but nothing visible.
            self.pts.clear();
            for &p in older.iter().chain(newer).chain([&s.position]) {
                let q = t.px(p);
                match self.pts.last() {
                    Some(l) if (q[0] - l[0]).abs() + (q[1] - l[1]).abs() < 2.0 => {}
                    _ => self.pts.push(q),
                }
            }
            stroke_points(&mut self.canvas, &self.pts, false, 1.5);
            self.canvas.fill(ship_colour(&col, s), 0.55);
        }
        for s in &frame.ships {
            self.draw_ship(&t, s);
        }
        for s in &frame.ships {
            self.draw_label(&t, s, ts);
        }
        self.draw_scale_bar(&t, ts);
        let mut buf = TextBuf::new();
        let _ = write!(buf, "t = {:.1} s", frame.time);
        self.label((6 * ts) as f32, (6 * ts) as f32, buf.as_str(), ts, col.text);
        if self.config.show_panel {
            self.draw_panel(frame, ts);
        }
        self.canvas.set_clip(None);
        &self.canvas.rgb
    }

    fn text_scale(&self) -> i64 {
        ((self.width().min(self.height()) as f64 / 300.0).round() as i64).max(1)
    }

    fn ring(&mut self, c: Px, r: f32, width: f32, colour: Rgb, alpha: f32) {
        self.pts.clear();
        circle(&mut self.pts, c, r + width / 2.0, true);
        self.canvas.contour(&self.pts);
        if r > width / 2.0 {
            self.pts.clear();
            circle(&mut self.pts, c, r - width / 2.0, false);
            self.canvas.contour(&self.pts);
        }
        self.canvas.fill(colour, alpha);
    }

    fn segment(&mut self, a: Px, b: Px, width: f32) {
        add_segment(&mut self.canvas, a, b, width);
    }

    fn draw_ship(&mut self, t: &Transform, s: &ShipView) {
        let col = self.config.colours;
        let colour = ship_colour(&col, s);
        let c = t.px(s.position);
        let rp = (s.radius * t.scale) as f32;
        if rp > 1.0 {
            self.ring(c, rp, 1.2, colour, 0.7);
        }
        if self.config.velocity_lead > 0.0 && s.velocity.norm() > 0.0 {
            let tip = t.px(s.position + s.velocity * self.config.velocity_lead);
            self.segment(c, tip, 1.3);
            self.canvas.fill(colour, 0.8);
        }
        // A pointed-bow pentagon in the ship's frame (x forward, y to port).
        let len_px = s.length * t.scale;
        let k = if len_px < self.config.min_hull_px && len_px > 0.0 {
            self.config.min_hull_px / len_px
        } else {
            1.0
        };
        let (l, b) = (s.length * k / 2.0, s.beam * k / 2.0);
        let shoulder = l - 0.6 * s.length * k / 2.0;
        let (cos, sin) = (s.heading.cos(), s.heading.sin());
        self.pts.clear();
        for (fx, fy) in [(l, 0.0), (shoulder, b), (-l, b), (-l, -b), (shoulder, -b)] {
            let w = s.position + Vec2::new(fx * cos - fy * sin, fx * sin + fy * cos);
            self.pts.push(t.px(w));
        }
        self.canvas.contour(&self.pts);
        self.canvas.fill(colour, 1.0);
    }

    fn draw_label(&mut self, t: &Transform, s: &ShipView, ts: i64) {
        let Some(text) = encounter_label(s.encounter) else {
            return;
        };
        let col = self.config.colours;
        let colour = match s.encounter {
            searoom_sim::Encounter::HeadOn => col.head_on,
            e if e.is_give_way() => col.give_way,
            _ => col.stand_on,
        };
        let (x, y) = t.to_pixel(s.position);
        let off = (s.length * t.scale).max(self.config.min_hull_px) / 2.0 + 4.0;
        self.label(
            (x + off) as f32,
            (y - off) as f32 - (GLYPH_H * ts) as f32,
            text,
            ts,
            colour,
        );
    }

    /// Text on a pale box, top-left corner at `(x, y)`.
    fn label(&mut self, x: f32, y: f32, text: &str, ts: i64, colour: Rgb) {
        let (w, h) = (text_width(text, ts) as f32, (GLYPH_H * ts) as f32);
        let pad = ts as f32 * 2.0;
        // Keep the whole label on the picture.
        let x = x.min(self.width() as f32 - w - pad).max(pad).round();
        let y = y.min(self.height() as f32 - h - pad).max(pad).round();
        self.pts.clear();
        self.pts.extend([
            [x - pad, y - pad],
            [x + w + pad, y - pad],
            [x + w + pad, y + h + pad],
            [x - pad, y + h + pad],
        ]);
        self.canvas.contour(&self.pts);
        self.canvas.fill(self.config.colours.label_background, 0.75);
        draw_text(&mut self.canvas, x as i64, y as i64, text, ts, colour);
    }

    fn draw_scale_bar(&mut self, t: &Transform, ts: i64) {
        let col = self.config.colours;
        let (w, h) = (self.width() as f32, self.height() as f32);
        let metres = nice_below(w as f64 / 4.0 / t.scale);
        let len = (metres * t.scale) as f32;
        let x0 = 8.0 * ts as f32;
        let y0 = h - 8.0 * ts as f32;
        let mut buf = TextBuf::new();
        if metres >= 1000.0 {
            let _ = write!(buf, "{} km", metres / 1000.0);
        } else if metres >= 1.0 {
            let _ = write!(buf, "{} m", metres);
        } else {
            let _ = write!(buf, "{:.2} m", metres);
        }
        let text_y = y0 - (GLYPH_H * ts) as f32 - 5.0 * ts as f32;
        self.label(x0, text_y, buf.as_str(), ts, col.text);
        let lw = 1.5 * ts as f32;
        self.segment([x0, y0], [(x0 + len).min(w), y0], lw);
        self.segment([x0, y0 - 3.0 * ts as f32], [x0, y0], lw);
        self.segment([x0 + len, y0 - 3.0 * ts as f32], [x0 + len, y0], lw);
        self.canvas.fill(col.text, 1.0);
    }

    fn draw_panel(&mut self, frame: &Frame, ts: i64) {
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

fn cone_apex(c: &VelocityObstacle) -> Vec2 {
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

fn ship_colour(col: &Colours, s: &ShipView) -> Rgb {
    match s.role {
        Role::Own => col.own,
        Role::Target => col.target,
    }
}

fn darker(c: Rgb) -> Rgb {
    Rgb(c.0.map(|v| (v as u32 * 3 / 4) as u8))
}

/// Counter-clockwise (in the y-up sense) circle of radius `r` around `c`; `ccw = false`
/// reverses it, for holes.
fn circle(out: &mut Vec<Px>, c: Px, r: f32, ccw: bool) {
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
fn orient_ccw(pts: &mut [Px]) {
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
fn add_segment(canvas: &mut Canvas, a: Px, b: Px, width: f32) {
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
fn stroke_points(canvas: &mut Canvas, pts: &[Px], closed: bool, width: f32) {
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
