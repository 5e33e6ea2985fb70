//! What a vessel can reach within one decision interval, and the autopilot's plan to get there.
//!
//! The autopilot tracks a reference it plans at the start of each interval `[0, T]`:
//! - speed: a straight ramp from the present speed `u0` to the target `u_T`, rate
//!   `(u_T - u0) / T` within the acceleration limits;
//! - yaw rate: piecewise linear through three nodes, `r0` (the present rate) at 0, `r1` at
//!   `T/2` and `r2` at `T`, so the heading change is `T/4 (r0 + 2 r1 + r2)`.
//!
//! With feed-forward control (see [`crate::vessel::dynamics`]) the first-order plants follow these
//! references exactly, so the target is reached at `T` with no residual. The reference is
//! admissible when `|r1|, |r2| <= yaw_rate_max` (the autopilot's rate-of-turn limit) and the
//! rudder it needs, `(T_n r' + r) / K`, stays within `rudder_max` at both ends of both halves (it
//! is linear in between). These are linear constraints on `(r1, r2)`: a convex polygon. The
//! reachable heading changes are the range of `T/4 (r0 + 2 r1 + r2)` over it, and the VCS is
//! built from exactly that range and the speed ramp's range. For a target heading inside the
//! range the autopilot picks the admissible `r2` nearest zero, so a vessel that can settle on
//! its new heading within the interval does.
//!
//! The polygon holds every `(r1, r2)` family member, not every rudder history: bang-bang rudder
//! could turn somewhat further, so the heading range is that of smooth manoeuvres by design.

use searoom_geometry::Vcs;

use crate::Vec2;
use crate::angle::wrap_pi;
use crate::error::{Result, invalid};
use crate::vessel::{Command, VesselPreset, VesselState};

/// Number of linear constraints `a r1 + b r2 <= c` on the yaw-rate nodes.
const N_CON: usize = 8;

/// The reachable set of one decision interval, in speed through the water and heading change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachableSet {
    dt: f64,
    heading0: f64,
    speed0: f64,
    yaw_rate0: f64,
    speed_lo: f64,
    speed_hi: f64,
    delta_lo: f64,
    delta_hi: f64,
    /// The constraints' parameters (see [`ReachableSet::constraints`]): kept as five numbers rather
    /// than the 24 of the matrix, since a world keeps its own ship's reach every step.
    k: f64,
    r1_lo: f64,
    r1_hi: f64,
    c_r: f64,
    c_d: f64,
}

/// Half-planes `a r1 + b r2 <= c` on the yaw rates at the middle and the end of the interval:
/// the interval `[r1_lo, r1_hi]`, the rate limit on r2, and the second half's rudder at its
/// start and end (`|a r1 + b r2| <= c_d` as two each).
#[inline]
fn constraints(k: f64, r1_lo: f64, r1_hi: f64, c_r: f64, c_d: f64) -> [[f64; 3]; N_CON] {
    [
        [1.0, 0.0, r1_hi],
        [-1.0, 0.0, -r1_lo],
        [0.0, 1.0, c_r],
        [0.0, -1.0, c_r],
        [1.0 - k, k, c_d],
        [k - 1.0, -k, c_d],
        [-k, k + 1.0, c_d],
        [k, -k - 1.0, c_d],
    ]
}

/// The range of `2 r1 + r2` over the polygon of [`constraints`], in closed form.
///
/// On the line of one `r1` the polygon is `L(r1) <= r2 <= U(r1)`, `U` the least of three
/// upper bounds (the rate limit and the two rudder bounds of the second half) and
/// `L(r1) = -U(-r1)` by the symmetry of the limits. The largest `2 r1 + r2` is then the largest
/// `g(r1) = 2 r1 + U(r1)`, a concave broken line, over the `r1` where `L <= U`: an interval
/// (each of the nine pairs of a lower and an upper bound bounds `r1` on one side), so the
/// maximum is at one of its ends or at a kink of `U` inside it. The least is `-g` at the
/// mirrored interval's maximum. Equal to enumerating the polygon's vertices (tested), at a
/// tenth of the cost.
fn turn_range(k: f64, r1_lo: f64, r1_hi: f64, c_r: f64, c_d: f64) -> (f64, f64) {
    // The three upper bounds of r2 as (slope, intercept) in r1; the lower are their negated
    // mirror images: r2 >= s r1 - c.
    let upper = [
        (0.0, c_r),
        ((k - 1.0) / k, c_d / k),
        (k / (k + 1.0), c_d / (k + 1.0)),
    ];
    let u = |r1: f64| {
        upper
            .iter()
            .map(|&(s, c)| s * r1 + c)
            .fold(f64::INFINITY, f64::min)
    };
    // Where some lower bound meets some upper bound: s_l r1 - c_l <= s_u r1 + c_u.
    let (mut a, mut b) = (r1_lo, r1_hi);
    for &(s_l, c_l) in &upper {
        for &(s_u, c_u) in &upper {
            let slope = s_l - s_u;
            let room = c_u + c_l;
            if slope > 1e-12 {
                b = b.min(room / slope);
            } else if slope < -1e-12 {
                a = a.max(room / slope);
            }
        }
    }
    if a > b {
        // A polygon of one point, inverted by rounding.
        (a, b) = (0.5 * (a + b), 0.5 * (a + b));
    }
    let kinks = [(0, 1), (0, 2), (1, 2)].map(|(i, j)| {
        let ((s1, c1), (s2, c2)) = (upper[i], upper[j]);
        let ds = s1 - s2;
        if ds.abs() > 1e-12 {
            (c2 - c1) / ds
        } else {
            f64::NAN
        }
    });
    let best = |a: f64, b: f64| {
        let mut m = (2.0 * a + u(a)).max(2.0 * b + u(b));
        for &x in &kinks {
            if x > a && x < b {
                m = m.max(2.0 * x + u(x));
            }
        }
        m
    };
    (-best(-b, -a), best(a, b))
}

impl ReachableSet {
    /// The reachable set of `state` under `preset` after `dt` seconds.
    ///
    /// A state whose yaw rate exceeds the limits (which the autopilot itself never produces)
    /// is handled by relaxing the limits to the present rate, so the set is never empty.
    pub fn new(preset: &VesselPreset, state: &VesselState, dt: f64) -> Result<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return invalid("dt", "must be finite and > 0");
        }
        if !(state.speed.is_finite() && state.speed >= 0.0) {
            return invalid("speed", "must be finite and >= 0");
        }
        if !state.yaw_rate.is_finite() || !state.heading.is_finite() {
            return invalid("yaw_rate", "state must be finite");
        }
        let (speed_lo, speed_hi) = speed_range(preset, state.speed, dt);
        let r0 = state.yaw_rate;
        let c_r = preset.yaw_rate_max.max(r0.abs());
        let c_d = preset.rudder_yaw_rate().max(r0.abs());
        let h = 0.5 * dt;
        let k = preset.nomoto_t / h;
        // The rate limit and the first half's rudder bound r1 alone: an interval.
        let r1_hi = c_r
            .min((c_d - (1.0 - k) * r0) / k)
            .min((c_d + k * r0) / (k + 1.0));
        let r1_lo = (-c_r)
            .max((-c_d - (1.0 - k) * r0) / k)
            .max((k * r0 - c_d) / (k + 1.0));
        let delta = |turn: f64| 0.5 * h * (r0 + turn);
        // Holding the present rate is always admissible.
        let hold = delta(3.0 * r0);
        let (lo, hi) = turn_range(k, r1_lo, r1_hi, c_r, c_d);
        let (delta_lo, delta_hi) = (delta(lo).min(hold), delta(hi).max(hold));
        Ok(Self {
            dt,
            heading0: state.heading,
            speed0: state.speed,
            yaw_rate0: r0,
            speed_lo,
            speed_hi,
            delta_lo,
            delta_hi,
            k,
            r1_lo,
            r1_hi,
            c_r,
            c_d,
        })
    }

    /// Decision interval (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Reachable speeds through the water at the end of the interval (m/s).
    pub fn speed_range(&self) -> (f64, f64) {
        (self.speed_lo, self.speed_hi)
    }

    /// Reachable heading changes over the interval (rad, counter-clockwise positive; the range
    /// is asymmetric about zero when the vessel is already turning).
    pub fn heading_change_range(&self) -> (f64, f64) {
        (self.delta_lo, self.delta_hi)
    }

    /// Middle of the reachable headings and half their width (at most pi).
    pub fn heading_sector(&self) -> (f64, f64) {
        let mid = 0.5 * (self.delta_lo + self.delta_hi);
        let half = (0.5 * (self.delta_hi - self.delta_lo)).min(std::f64::consts::PI);
        (self.heading0 + mid, half)
    }

    /// The VCS: velocities reachable at the end of the interval, over ground when `drift` is
    /// the current plus leeway acting on the vessel (zero for velocities through the water).
    pub fn vcs(&self, drift: Vec2) -> Result<Vcs> {
        let (heading, half) = self.heading_sector();
        Ok(Vcs::new(
            drift,
            heading,
            half,
            self.speed_lo,
            self.speed_hi,
        )?)
    }

    /// The heading change the autopilot will make for `command` (clamped into the range).
    pub fn heading_change_for(&self, command: &Command) -> f64 {
        let mid = 0.5 * (self.delta_lo + self.delta_hi);
        let half = 0.5 * (self.delta_hi - self.delta_lo);
        let offset = wrap_pi(command.heading - self.heading0 - mid);
        let offset = if half >= std::f64::consts::PI {
            offset
        } else {
            offset.clamp(-half, half)
        };
        (mid + offset).clamp(self.delta_lo, self.delta_hi)
    }

    /// The autopilot's plan for `command`; targets outside the reachable set are clamped to it.
    pub fn plan(&self, command: &Command) -> Plan {
        let speed_target = if command.speed.is_finite() {
            command.speed.clamp(self.speed_lo, self.speed_hi)
        } else {
            self.speed0.clamp(self.speed_lo, self.speed_hi)
        };
        let delta = if command.heading.is_finite() {
            self.heading_change_for(command)
        } else {
            self.yaw_rate0 * self.dt
        };
        let h = 0.5 * self.dt;
        let r0 = self.yaw_rate0;
        // On the line of fixed heading change, r1 = m - r2 / 2.
        let m = 0.5 * (2.0 * delta / h - r0);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let con = constraints(self.k, self.r1_lo, self.r1_hi, self.c_r, self.c_d);
        for &[a, b, c] in &con {
            let coef = b - 0.5 * a;
            let rhs = c - a * m;
            if coef > 1e-12 {
                hi = hi.min(rhs / coef);
            } else if coef < -1e-12 {
                lo = lo.max(rhs / coef);
            }
        }
        // At a vertex the interval is a point, possibly inverted by rounding.
        let r2 = if lo <= hi {
            0.0f64.clamp(lo, hi)
        } else {
            0.5 * (lo + hi)
        };
        let r1 = m - 0.5 * r2;
        Plan {
            dt: self.dt,
            speed0: self.speed0,
            speed_target,
            heading_target: self.heading0 + delta,
            yaw_rates: [r0, r1, r2],
        }
    }
}

impl ReachableSet {
    /// How far the path of the interval can stray from the straight line the cones assume
    /// (m): the largest `|∫_0^t (v(τ) - v(T)) dτ|` over `t` in the interval, `v` the velocity
    /// through the water the plan gives and `v(T)` the one it ends at (the drift adds to both
    /// and cancels), over the plans to the reachable set's corners (slowest and fastest speed,
    /// each heading edge and the middle) and to holding the present command. A vessel that
    /// ends the interval at `v(T)` is then within this distance of `p0 + v(T) t` at every
    /// time, during the interval and after it: the turn and speed change already under way
    /// included.
    pub fn path_deviation_bound(&self) -> f64 {
        let mid = 0.5 * (self.delta_lo + self.delta_hi);
        let mut worst = 0.0f64;
        for speed in [self.speed_lo, self.speed_hi, self.speed0] {
            for delta in [self.delta_lo, mid, self.delta_hi, self.yaw_rate0 * self.dt] {
                let plan = self.plan(&Command {
                    speed,
                    heading: self.heading0 + delta,
                });
                worst = worst.max(plan.deviation_from_chord(self.heading0));
            }
        }
        worst
    }
}

impl Plan {
    /// The largest distance between the plan's path and the straight line at its end
    /// velocity through the water from the same start, over the interval (m; the midpoint
    /// rule on 16 steps per half, the heading in closed form).
    pub fn deviation_from_chord(&self, heading0: f64) -> f64 {
        const STEPS: usize = 16;
        let h = 0.5 * self.dt;
        let [r0, r1, r2] = self.yaw_rates;
        let heading_at = |t: f64| {
            if t <= h {
                heading0 + r0 * t + (r1 - r0) * t * t / (2.0 * h)
            } else {
                let s = t - h;
                heading0 + 0.5 * h * (r0 + r1) + r1 * s + (r2 - r1) * s * s / (2.0 * h)
            }
        };
        let end = crate::angle::unit(heading_at(self.dt)) * self.speed_target;
        let step = self.dt / (2 * STEPS) as f64;
        let (mut e, mut worst) = (Vec2::zeros(), 0.0f64);
        for k in 0..2 * STEPS {
            let t = (k as f64 + 0.5) * step;
            let (speed, _) = self.speed_reference(t);
            e += (crate::angle::unit(heading_at(t)) * speed - end) * step;
            worst = worst.max(e.norm());
        }
        worst
    }
}

/// The VCS of a vessel for one decision interval `dt`, over ground under `drift` (current plus
/// leeway; zero for velocities through the water): every velocity it admits is reached at the
/// end of the interval by [`crate::advance`] with the matching [`Command`].
pub fn vcs(preset: &VesselPreset, state: &VesselState, dt: f64, drift: Vec2) -> Result<Vcs> {
    ReachableSet::new(preset, state, dt)?.vcs(drift)
}

/// Speeds reachable after `dt` from `speed`: the acceleration limits intersected with the speed
/// band; outside the band and unable to return, the reachable speed nearest to it. This is the
/// rule of the geometry crate's `Vcs::from_limits`.
fn speed_range(preset: &VesselPreset, speed: f64, dt: f64) -> (f64, f64) {
    let reach_lo = (speed - preset.decel_max * dt).max(0.0);
    let reach_hi = speed + preset.accel_max * dt;
    let (lo, hi) = (
        reach_lo.max(preset.speed_min),
        reach_hi.min(preset.speed_max),
    );
    if lo > hi {
        let s = if speed > preset.speed_max {
            reach_lo
        } else {
            reach_hi
        };
        (s, s)
    } else {
        (lo, hi)
    }
}

/// The autopilot's reference over one interval (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Interval length (s).
    pub dt: f64,
    /// Speed at the start (m/s).
    pub speed0: f64,
    /// Speed at the end (m/s).
    pub speed_target: f64,
    /// Heading at the end (rad, ENU, not wrapped).
    pub heading_target: f64,
    /// Yaw-rate nodes at `0`, `dt/2` and `dt` (rad/s).
    pub yaw_rates: [f64; 3],
}

impl Plan {
    /// Reference speed at time `t` and its (constant) rate.
    pub fn speed_reference(&self, t: f64) -> (f64, f64) {
        let rate = (self.speed_target - self.speed0) / self.dt;
        (self.speed0 + rate * t, rate)
    }

    /// Reference yaw rate and yaw acceleration in half `half` (0 or 1) at time `tau` into it.
    pub fn yaw_reference(&self, half: usize, tau: f64) -> (f64, f64) {
        let h = 0.5 * self.dt;
        let (a, b) = (self.yaw_rates[half], self.yaw_rates[half + 1]);
        let accel = (b - a) / h;
        (a + accel * tau, accel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_vessel_has_a_symmetric_sector() {
        let p = VesselPreset::usv();
        let s = VesselState::new(Vec2::zeros(), 0.3, 3.0);
        let r = ReachableSet::new(&p, &s, 2.0).unwrap();
        let (lo, hi) = r.heading_change_range();
        assert!((lo + hi).abs() < 1e-12 && hi > 0.0);
        let (mid, half) = r.heading_sector();
        assert!((mid - 0.3).abs() < 1e-12 && (half - hi).abs() < 1e-12);
        // Within the rate-of-turn limit held for the whole interval.
        assert!(hi <= p.yaw_rate_max * 2.0);
        assert_eq!(r.speed_range(), (2.0 - 0.6, 4.0));
    }

    #[test]
    fn turning_vessel_has_a_sector_shifted_into_the_turn() {
        let p = VesselPreset::large_ship();
        let mut s = VesselState::new(Vec2::zeros(), 0.0, 7.0);
        s.yaw_rate = 0.8 * p.yaw_rate_max;
        let r = ReachableSet::new(&p, &s, 10.0).unwrap();
        let (lo, hi) = r.heading_change_range();
        assert!(
            lo > 0.0,
            "a large ship turning to port cannot stop in 10 s: {lo}"
        );
        assert!(hi > lo);
        // The range contains holding the present rate.
        assert!(lo <= s.yaw_rate * 10.0 && s.yaw_rate * 10.0 <= hi);
    }

    #[test]
    fn speed_range_matches_the_geometry_rule() {
        let p = VesselPreset::usv();
        for &(speed, dt) in &[(0.0, 1.0), (4.9, 1.0), (6.0, 0.5), (2.5, 10.0)] {
            let s = VesselState::new(Vec2::zeros(), 0.0, speed);
            let ours = ReachableSet::new(&p, &s, dt).unwrap().speed_range();
            let geo = Vcs::from_limits(0.0, speed, &p.limits(), dt, Vec2::zeros()).unwrap();
            assert_eq!(ours, geo.speed_range(), "speed {speed}, dt {dt}");
        }
    }

    #[test]
    fn vcs_is_shifted_by_the_drift() {
        let p = VesselPreset::usv();
        let s = VesselState::new(Vec2::zeros(), 1.0, 3.0);
        let d = Vec2::new(0.5, -0.25);
        let (a, b) = (
            vcs(&p, &s, 2.0, Vec2::zeros()).unwrap(),
            vcs(&p, &s, 2.0, d).unwrap(),
        );
        assert_eq!(b.center(), d);
        assert_eq!((a.heading(), a.half_width()), (b.heading(), b.half_width()));
        for k in 0..200 {
            let v = Vec2::new(k as f64 * 0.05 - 5.0, (k * 37 % 200) as f64 * 0.05 - 5.0);
            assert_eq!(b.contains(v + d), a.contains(v));
        }
    }

    /// The range of `2 r1 + r2` by enumerating the polygon's vertices: every pair of
    /// constraint lines, kept where it satisfies all of them.
    fn turn_range_by_vertices(k: f64, r1_lo: f64, r1_hi: f64, c_r: f64, c_d: f64) -> (f64, f64) {
        let con = constraints(k, r1_lo, r1_hi, c_r, c_d);
        let tol = 1e-12 * (c_r + c_d);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..N_CON {
            for j in i + 1..N_CON {
                let ([a1, b1, c1], [a2, b2, c2]) = (con[i], con[j]);
                let det = a1 * b2 - a2 * b1;
                if det.abs() < 1e-12 {
                    continue;
                }
                let r1 = (c1 * b2 - c2 * b1) / det;
                let r2 = (a1 * c2 - a2 * c1) / det;
                if con.iter().all(|&[a, b, c]| a * r1 + b * r2 <= c + tol) {
                    lo = lo.min(2.0 * r1 + r2);
                    hi = hi.max(2.0 * r1 + r2);
                }
            }
        }
        (lo, hi)
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(4000))]
        /// The closed form agrees with the vertices over presets, intervals and present
        /// yaw rates (beyond the limits too, where they are relaxed).
        #[test]
        fn turn_range_is_that_of_the_polygon_vertices(
            nomoto_t in 0.2f64..60.0,
            dt in 0.2f64..20.0,
            yaw_max in 0.01f64..1.0,
            rudder_factor in 0.3f64..3.0,
            r0_factor in -1.5f64..1.5,
        ) {
            let mut p = VesselPreset::usv();
            p.nomoto_t = nomoto_t;
            p.yaw_rate_max = yaw_max;
            p.nomoto_k = rudder_factor * yaw_max / p.rudder_max;
            let mut s = VesselState::new(Vec2::zeros(), 0.0, 2.0);
            s.yaw_rate = r0_factor * yaw_max;
            let r = ReachableSet::new(&p, &s, dt).unwrap();
            let (want_lo, want_hi) = turn_range_by_vertices(r.k, r.r1_lo, r.r1_hi, r.c_r, r.c_d);
            let (lo, hi) = turn_range(r.k, r.r1_lo, r.r1_hi, r.c_r, r.c_d);
            let scale = r.c_r + r.c_d;
            proptest::prop_assert!((lo - want_lo).abs() <= 1e-9 * scale, "lo {lo} vs {want_lo}");
            proptest::prop_assert!((hi - want_hi).abs() <= 1e-9 * scale, "hi {hi} vs {want_hi}");
        }
    }

    #[test]
    fn path_deviation_is_zero_when_steady_and_bounds_the_executed_path() {
        let p = VesselPreset::usv();
        let steady = VesselState::new(Vec2::zeros(), 0.3, 3.0);
        let r = ReachableSet::new(&p, &steady, 1.0).unwrap();
        let hold = r.plan(&Command::hold(&steady));
        assert!(hold.deviation_from_chord(steady.heading) < 1e-12);
        // A speed ramp alone: half the speed change times the interval, at the end.
        let faster = r.plan(&Command {
            speed: 3.5,
            heading: 0.3,
        });
        assert!((faster.deviation_from_chord(0.3) - 0.25).abs() < 1e-9);
        // Turning hard at the start: the bound covers the path the dynamics integrate.
        let mut turning = steady;
        turning.yaw_rate = p.yaw_rate_max;
        let r = ReachableSet::new(&p, &turning, 1.0).unwrap();
        let bound = r.path_deviation_bound();
        assert!(bound > 0.1 && bound < 3.0, "{bound}");
        let (lo, hi) = r.heading_change_range();
        for (speed, delta) in [(2.5, lo), (3.5, hi), (3.0, 0.5 * (lo + hi))] {
            let command = Command {
                speed,
                heading: turning.heading + delta,
            };
            let plan = r.plan(&command);
            // The dynamics' end position against the straight line at the end velocity.
            let end = crate::vessel::dynamics::execute(&p, &turning, &plan, Vec2::zeros());
            let miss = (end.position - end.velocity_through_water() * 1.0).norm();
            assert!(miss > 1e-3, "the turn under way bends the path");
            assert!(miss <= bound + 1e-6, "end miss {miss} > {bound}");
        }
    }

    #[test]
    fn bad_interval_is_rejected() {
        let p = VesselPreset::usv();
        let s = VesselState::new(Vec2::zeros(), 0.0, 1.0);
        assert!(ReachableSet::new(&p, &s, 0.0).is_err());
        assert!(ReachableSet::new(&p, &s, f64::NAN).is_err());
    }
}
