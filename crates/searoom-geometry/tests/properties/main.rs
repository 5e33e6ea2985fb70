//! Property tests. Every check that judges the crate's output uses the test's own reference
//! geometry (written here from the definitions, not calling the crate's cone code), so a wrong
//! cone or a wrong selection cannot vouch for itself.

use std::f64::consts::PI;

use proptest::prelude::*;
use searoom_geometry::{
    Cone, ConeKind, GeometryError, MAX_MAGNITUDE, SafeVelocity, SelectionScratch, Vcs, Vec2,
    VelocityObstacle, Wedge, min_distance, relative, safe_velocity, safe_velocity_with_rules,
    safe_velocity_with_rules_untimed, time_to_collision,
};

mod cones;
mod magnitudes;
mod reach;
mod reciprocity;
mod selection;
mod symmetry;

fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

fn rot(a: f64, u: Vec2) -> Vec2 {
    let (s, c) = a.sin_cos();
    v(c * u.x - s * u.y, s * u.x + c * u.y)
}

fn mirror(u: Vec2) -> Vec2 {
    v(u.x, -u.y)
}

/// Angle difference wrapped to (-pi, pi].
fn wrap(a: f64) -> f64 {
    let mut d = a % (2.0 * PI);
    if d <= -PI {
        d += 2.0 * PI;
    } else if d > PI {
        d -= 2.0 * PI;
    }
    d
}

/// `cases` per property; `SEAROOM_PROPTEST_CASES` overrides it for a longer soak.
fn cfg(cases: u32) -> ProptestConfig {
    let cases = std::env::var("SEAROOM_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(cases);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Analytic minimum of `|p - t w|` over `t in [0, horizon]`.
fn ref_min_dist(p: Vec2, w: Vec2, horizon: f64) -> f64 {
    let a = w.dot(&w);
    if a < 1e-18 {
        return p.norm();
    }
    let t = (p.dot(&w) / a).clamp(0.0, horizon);
    (p - w * t).norm()
}

/// Overlap as in the notes' closed form (`|p|^2 - r^2 <= 0`), touching to rounding included.
fn touching_or_overlapping(p: Vec2, r: f64) -> bool {
    p.norm_squared() <= r * r * (1.0 + 1e-11)
}

/// First `t >= 0` with `|p - t w| <= r`, by the textbook quadratic (not the crate's form), for
/// motion that penetrates the disc; grazing (closest approach within `1e-7 (1 + |p|)` of `r`)
/// and missing give `inf`, the cones' convention.
fn ref_ttc(p: Vec2, w: Vec2, r: f64) -> f64 {
    if r <= 0.0 || p.norm() == 0.0 {
        return f64::INFINITY; // nothing strictly penetrates
    }
    if touching_or_overlapping(p, r) {
        // Closing beyond rounding (the selection returns points on the non-closing boundary).
        let closing = w.dot(&p) > 1e-7 * (1.0 + p.norm()) * (1.0 + w.norm());
        return if closing { 0.0 } else { f64::INFINITY };
    }
    if ref_min_dist(p, w, f64::INFINITY) >= r - 1e-7 * (1.0 + p.norm()) {
        return f64::INFINITY;
    }
    // |p - t w|^2 = r^2  <=>  a t^2 - 2 b t + c = 0
    let (a, b, c) = (w.dot(&w), p.dot(&w), p.dot(&p) - r * r);
    if a < 1e-18 {
        return f64::INFINITY;
    }
    let disc = b * b - a * c;
    if disc < 0.0 || b <= 0.0 {
        return f64::INFINITY;
    }
    (b - disc.sqrt()) / a
}

#[derive(Debug, Clone, Copy)]
struct Obs {
    p: Vec2,
    v_o: Vec2,
    r: f64,
}

/// Reference scene: cones of one kind, common horizon, own velocity `v_r`.
#[derive(Debug, Clone)]
struct Scene {
    kind: ConeKind,
    tau: f64,
    v_r: Vec2,
    obs: Vec<Obs>,
    // VCS
    center: Vec2,
    heading: f64,
    half_width: f64,
    lo: f64,
    hi: f64,
    command: Vec2,
}

/// Relative velocity the reference uses for obstacle `o` and own velocity `u`, per kind.
fn rel_vel(kind: ConeKind, s: &Scene, o: &Obs, u: Vec2) -> Vec2 {
    match kind {
        ConeKind::Vo => u - o.v_o,
        ConeKind::Ivo => 2.0 * u - s.v_r - o.v_o,
        ConeKind::Hivo => unreachable!(),
    }
}

/// Eq. 3 with angles: IVO when `(theta_new - alpha)(theta - alpha) > 0`.
fn hivo_kind(s: &Scene, o: &Obs, u: Vec2) -> ConeKind {
    let alpha = o.p.y.atan2(o.p.x);
    let vr = s.v_r - o.v_o;
    let w = u - o.v_o;
    let theta = vr.y.atan2(vr.x);
    let theta_new = w.y.atan2(w.x);
    // A zero relative velocity has no angle: no side, so the VO (the crate's reading).
    let defined = o.p.norm() > 0.0 && vr.norm() > 0.0 && w.norm() > 0.0;
    if defined && wrap(theta_new - alpha) * wrap(theta - alpha) > 0.0 {
        ConeKind::Ivo
    } else {
        ConeKind::Vo
    }
}

/// Penetration depth `r - min distance` of velocity `u` for one obstacle under one cone kind
/// (positive: forbidden). Overlapping ships may not close further: there the depth is the
/// closing speed `w . p_hat` (a distance margin would be quadratic in the closing angle).
fn depth_kind(kind: ConeKind, s: &Scene, o: &Obs, u: Vec2) -> f64 {
    if o.r <= 0.0 || o.p.norm() == 0.0 || s.tau == 0.0 {
        return -1.0;
    }
    let w = rel_vel(kind, s, o, u);
    if touching_or_overlapping(o.p, o.r) {
        return w.dot(&o.p) / o.p.norm();
    }
    o.r - ref_min_dist(o.p, w, s.tau)
}

fn depth(s: &Scene, o: &Obs, u: Vec2) -> f64 {
    match s.kind {
        ConeKind::Hivo => depth_kind(hivo_kind(s, o, u), s, o, u),
        k => depth_kind(k, s, o, u),
    }
}

/// Exact-feasibility of the reference: admissible and outside every cone.
fn ref_safe(s: &Scene, u: Vec2, margin: f64) -> bool {
    ref_admissible(s, u, -margin) && s.obs.iter().all(|o| depth(s, o, u) <= -margin)
}

/// Whether `u - v_o` lies on eq. 3's line of sight within `tol` rad. It is the whole line:
/// towards and away from the obstacle.
fn on_line_of_sight(o: &Obs, u: Vec2, tol: f64) -> bool {
    let w = u - o.v_o;
    let d = wrap(w.y.atan2(w.x) - o.p.y.atan2(o.p.x)).abs();
    o.p.norm() > 0.0 && (w.norm() < tol || !(tol..=PI - tol).contains(&d))
}

/// Tolerant safety of an output: outside every cone up to `tol`; for HIVO, on the line of sight
/// (within `tol` rad) either cone may clear it (the selection returns the closure's point).
fn out_safe(s: &Scene, u: Vec2, tol: f64) -> bool {
    s.obs.iter().all(|o| {
        let t = tol * (1.0 + o.p.norm());
        if s.kind != ConeKind::Hivo {
            return depth(s, o, u) <= t;
        }
        let on_los = on_line_of_sight(o, u, tol);
        depth(s, o, u) <= t
            || (on_los
                && (depth_kind(ConeKind::Vo, s, o, u) <= t
                    || depth_kind(ConeKind::Ivo, s, o, u) <= t))
    })
}

/// Reference TTC of `u` against one obstacle (HIVO: the selected cone; line of sight: better).
fn ttc_of(s: &Scene, o: &Obs, u: Vec2) -> f64 {
    let of = |k: ConeKind| {
        let w = rel_vel(k, s, o, u);
        ref_ttc(o.p, w, o.r)
    };
    match s.kind {
        ConeKind::Hivo => {
            // On the line of sight (to rounding) the selection may use either cone.
            if on_line_of_sight(o, u, 1e-7) {
                of(ConeKind::Vo).max(of(ConeKind::Ivo))
            } else {
                of(hivo_kind(s, o, u))
            }
        }
        k => of(k),
    }
}

fn min_ttc(s: &Scene, u: Vec2) -> f64 {
    s.obs
        .iter()
        .map(|o| ttc_of(s, o, u))
        .fold(f64::INFINITY, f64::min)
}

/// Admissible by the reference: speed band and heading limit, with slack `slack` (m/s, rad).
fn ref_admissible(s: &Scene, u: Vec2, slack: f64) -> bool {
    let w = u - s.center;
    let speed = w.norm();
    if speed < s.lo - slack || speed > s.hi + slack {
        return false;
    }
    if s.half_width >= PI || speed <= slack.max(0.0) {
        return true;
    }
    wrap(w.y.atan2(w.x) - s.heading).abs() <= s.half_width + slack
}

/// A polar grid of the sector (n x n) plus a fine trace of its boundary.
fn ref_grid(s: &Scene, n: usize) -> Vec<Vec2> {
    let mut out = Vec::with_capacity(n * n + 8 * n);
    let at = |sp: f64, h: f64| s.center + v(h.cos(), h.sin()) * sp;
    for i in 0..n {
        let sp = s.lo + (s.hi - s.lo) * i as f64 / (n - 1) as f64;
        for j in 0..n {
            let h = s.heading + s.half_width * (2.0 * j as f64 / (n - 1) as f64 - 1.0);
            out.push(at(sp, h));
        }
    }
    let m = 2 * n;
    for k in 0..m {
        let f = k as f64 / (m - 1) as f64;
        let h = s.heading + s.half_width * (2.0 * f - 1.0);
        out.push(at(s.lo, h));
        out.push(at(s.hi, h));
        let sp = s.lo + (s.hi - s.lo) * f;
        out.push(at(sp, s.heading + s.half_width));
        out.push(at(sp, s.heading - s.half_width));
    }
    out
}

/// Sunflower points filling the disc of radius `rad` about `c`: where a nearer feasible velocity
/// than the output would have to be.
fn disc_points(c: Vec2, rad: f64, n: usize) -> impl Iterator<Item = Vec2> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n).map(move |k| {
        let r = rad * ((k as f64 + 0.5) / n as f64).sqrt();
        let a = golden * k as f64;
        c + v(a.cos(), a.sin()) * r
    })
}

fn crate_obstacles(s: &Scene) -> Vec<VelocityObstacle> {
    s.obs
        .iter()
        .map(|o| VelocityObstacle::new(s.kind, o.p, s.v_r, o.v_o, o.r, s.tau).unwrap())
        .collect()
}

fn crate_vcs(s: &Scene) -> Vcs {
    Vcs::new(s.center, s.heading, s.half_width, s.lo, s.hi).unwrap()
}

fn select(s: &Scene, command: Vec2) -> SafeVelocity {
    let mut scratch = SelectionScratch::new();
    safe_velocity(command, &crate_vcs(s), &crate_obstacles(s), &mut scratch).unwrap()
}

/// Draws numbers in [0, 1) from a proptest-supplied vector (so cases shrink).
struct Draw<'a> {
    xs: &'a [f64],
    i: usize,
}

impl Draw<'_> {
    fn u(&mut self) -> f64 {
        let x = self.xs[self.i % self.xs.len()];
        self.i += 1;
        x
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.u()
    }
    fn angle(&mut self) -> f64 {
        self.range(-PI, PI)
    }
    fn pick(&mut self, n: usize) -> usize {
        ((self.u() * n as f64) as usize).min(n - 1)
    }
}

/// A scene with `n` proper (non-overlapping) obstacles, many of them on or near a collision
/// course with own ship's current velocity so that the selection must intervene.
fn build_scene(xs: &[f64], kind: ConeKind, n: usize, truncated: bool) -> Scene {
    let mut d = Draw { xs, i: 0 };
    let heading = d.angle();
    let speed = d.range(0.0, 6.0);
    let v_r = v(heading.cos(), heading.sin()) * speed;
    let tau = if truncated {
        d.range(1.0, 80.0)
    } else {
        f64::INFINITY
    };
    let mut obs = Vec::with_capacity(n);
    for _ in 0..n {
        let r = d.range(0.5, 25.0);
        let v_o = rot(d.angle(), v(d.range(0.0, 6.0), 0.0));
        let dist = r + d.range(0.5, 200.0);
        // Aim near the current relative velocity half the time.
        let rel = v_r - v_o;
        let dir = if d.u() < 0.5 && rel.norm() > 1e-6 {
            rel.y.atan2(rel.x) + d.range(-0.4, 0.4)
        } else {
            d.angle()
        };
        obs.push(Obs {
            p: v(dir.cos(), dir.sin()) * dist,
            v_o,
            r,
        });
    }
    let full = d.u() < 0.3;
    let half_width = if full { PI } else { d.range(0.0, 3.0) };
    let lo = if d.u() < 0.4 { 0.0 } else { d.range(0.0, 4.0) };
    let hi = lo + d.range(0.0, 6.0);
    let center = if d.u() < 0.3 {
        v(d.range(-1.0, 1.0), d.range(-1.0, 1.0))
    } else {
        v(0.0, 0.0)
    };
    let command = match d.pick(3) {
        0 => v_r,
        1 => center + v(heading.cos(), heading.sin()) * d.range(lo, hi),
        _ => v(d.range(-9.0, 9.0), d.range(-9.0, 9.0)),
    };
    Scene {
        kind,
        tau,
        v_r,
        obs,
        center,
        heading,
        half_width,
        lo,
        hi,
        command,
    }
}

fn kind_of(k: usize) -> ConeKind {
    [ConeKind::Vo, ConeKind::Ivo, ConeKind::Hivo][k]
}

fn scene_strategy() -> impl Strategy<Value = Scene> {
    (
        prop::collection::vec(0.0..1.0f64, 64),
        0usize..3,
        1usize..=6,
        any::<bool>(),
    )
        .prop_map(|(xs, k, n, t)| build_scene(&xs, kind_of(k), n, t))
}

fn vo_scene_strategy() -> impl Strategy<Value = Scene> {
    (
        prop::collection::vec(0.0..1.0f64, 64),
        1usize..=6,
        any::<bool>(),
    )
        .prop_map(|(xs, n, t)| build_scene(&xs, ConeKind::Vo, n, t))
}

/// Velocity scale of a scene, for tolerances.
fn scale(s: &Scene) -> f64 {
    1.0 + s.hi + s.center.norm() + s.command.norm()
}

/// Scenes with overlap, p = 0, zero relative velocity, r = 0, tau = 0 / inf and thin VCSs.
fn degenerate_scene(xs: &[f64], kind: ConeKind, n: usize) -> Scene {
    let mut s = build_scene(xs, kind, n, xs[63] < 0.5);
    let mut d = Draw { xs, i: 40 };
    for o in s.obs.iter_mut() {
        match d.pick(7) {
            0 => o.p *= d.range(0.0, 0.999) * o.r / o.p.norm(), // overlap
            1 => o.p = v(0.0, 0.0),
            2 => o.v_o = s.v_r, // zero relative velocity
            3 => o.r = 0.0,
            4 => o.p = o.p / o.p.norm() * o.r, // touching
            _ => {}
        }
    }
    match d.pick(6) {
        0 => s.tau = 0.0,
        1 => s.tau = f64::INFINITY,
        _ => {}
    }
    match d.pick(6) {
        0 => s.hi = s.lo,        // one speed
        1 => s.half_width = 0.0, // one heading
        2 => {
            s.lo = 0.0;
            s.hi = 0.0;
        }
        _ => {}
    }
    s
}

/// Brute-force: own ship holds `u`, the obstacle holds `v_o`; smallest distance on [0, t_end],
/// by fine sampling and by the analytic CPA on every sampling segment.
fn simulate_min_distance(o: &Obs, u: Vec2, t_end: f64) -> f64 {
    let steps = 4000;
    let dt = t_end / steps as f64;
    let (mut own, mut other) = (v(0.0, 0.0), o.p);
    let mut best = f64::INFINITY;
    for _ in 0..steps {
        let rel_p = other - own;
        let rel_v = u - o.v_o;
        best = best.min(rel_p.norm());
        // Segment CPA: |rel_p - t rel_v| for t in [0, dt].
        let a = rel_v.dot(&rel_v);
        let t = if a > 0.0 {
            (rel_p.dot(&rel_v) / a).clamp(0.0, dt)
        } else {
            0.0
        };
        best = best.min((rel_p - rel_v * t).norm());
        own += u * dt;
        other += o.v_o * dt;
    }
    best.min((other - own).norm())
}
