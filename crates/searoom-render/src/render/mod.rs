//! The renderer: a [`Frame`] to an `(H, W, 3)` RGB buffer. This file draws the scene (water,
//! obstacles, ships with their discs and trails, labels, the scale bar and the time); the
//! velocity inset is `panel.rs`, where things go `layout.rs`, the settings `config.rs`, and the
//! strokes every part uses `stroke.rs`.

mod config;
mod layout;
mod panel;
mod stroke;

use std::fmt::Write as _;

use searoom_sim::Vec2;

use crate::font::{GLYPH_H, TextBuf, draw_text, text_width};
use crate::frame::{Frame, Role, ShipView, encounter_label};
use crate::raster::{Canvas, Px, Rgb};

pub use config::{Colours, RenderConfig, View};
pub use layout::{PanelLayout, Transform, nice_below};
use stroke::{add_segment, circle, stroke_points};

/// Draws frames into a reused RGB buffer.
#[derive(Debug, Clone)]
pub struct Renderer {
    config: RenderConfig,
    canvas: Canvas,
    pts: Vec<Px>,
    vpoly: Vec<Vec2>,
    vclip: Vec<Vec2>,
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
