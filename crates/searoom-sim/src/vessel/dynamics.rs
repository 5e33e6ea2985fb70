//! Vessel dynamics: the plants, the feed-forward autopilot and the integration of one decision
//! interval (closed form or RK4).
//!
//! Plants (no sway; drift is added over ground and held constant over the interval):
//! - surge: `u' = clamp((u_c - u) / T_u, -decel_max, accel_max)`, with `u_c` the surge setpoint
//!   (negative means astern thrust; the hull takes no sternway);
//! - yaw (Nomoto, first order): `T r' + r = K delta`, `|delta| <= rudder_max`, `psi' = r`;
//! - position: `p' = u (cos psi, sin psi) + drift`.
//!
//! Autopilot: at the start of each interval it plans references (see [`crate::vessel::reach`]) and
//! feeds them forward, `u_c = u_ref + T_u u_ref'` and `delta = (T r_ref' + r_ref) / K`. Both
//! plants then follow their references exactly (the tracking error obeys `e' = -e / T` from
//! zero), and RK4 reproduces the polynomial references to rounding, so the speed and heading
//! targets are met at the end of the interval up to floating-point error. Each interval is
//! re-planned from the actual state, so no error accumulates. The rudder moves instantly.
//!
//! Closed form: while no limit binds (surge rate within the acceleration limits, rudder within
//! `rudder_max`, no stop that the sternway rule would hold), the plants are the references:
//! speed linear in time, yaw rate piecewise linear, heading piecewise quadratic. [`execute`]
//! then takes the end speed, heading and yaw rate from the plan and integrates the position,
//! `u (cos psi, sin psi)`, by four-node Gauss-Legendre quadrature on pieces short enough for
//! the heading's rate and curvature; this is more accurate than the RK4 sub-steps (1e-8 m of
//! the converged solution per interval where RK4 is off by 1e-7, tests below) with one sine
//! per piece instead of four per RK4 sub-step. Otherwise, or for a plan not made from the
//! state, it integrates with RK4. Both are deterministic, so the choice is too.

use crate::Vec2;
use crate::angle::wrap_pi;
use crate::error::Result;
use crate::vessel::reach::{Plan, ReachableSet};
use crate::vessel::{Command, VesselPreset, VesselState};
use searoom_geometry::sin_cos_small;

/// Open-loop inputs of the plants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controls {
    /// Surge setpoint `u_c` (m/s).
    pub surge_setpoint: f64,
    /// Rudder angle (rad, positive turns counter-clockwise); clamped to `rudder_max`.
    pub rudder: f64,
}

type X = [f64; 5]; // px, py, heading, speed, yaw rate

#[inline]
fn derivative(p: &VesselPreset, x: &X, c: &Controls, drift: Vec2) -> X {
    let (heading, u, r) = (x[2], x[3], x[4]);
    let mut du = ((c.surge_setpoint - u) / p.surge_time_constant).clamp(-p.decel_max, p.accel_max);
    if u <= 0.0 && du < 0.0 {
        du = 0.0;
    }
    let delta = c.rudder.clamp(-p.rudder_max, p.rudder_max);
    let dr = (p.nomoto_k * delta - r) / p.nomoto_t;
    let (s, co) = heading.sin_cos();
    [u * co + drift.x, u * s + drift.y, r, du, dr]
}

#[inline]
fn axpy(x: &X, h: f64, k: &X) -> X {
    [
        x[0] + h * k[0],
        x[1] + h * k[1],
        x[2] + h * k[2],
        x[3] + h * k[3],
        x[4] + h * k[4],
    ]
}

/// Integrates the plants for `duration` seconds with RK4 in `n` equal sub-steps; `controls`
/// gives the inputs at a time into the span.
fn rk4<F: FnMut(f64) -> Controls>(
    p: &VesselPreset,
    mut x: X,
    duration: f64,
    n: usize,
    drift: Vec2,
    mut controls: F,
) -> X {
    let h = duration / n as f64;
    for i in 0..n {
        let t = i as f64 * h;
        let c0 = controls(t);
        let cm = controls(t + 0.5 * h);
        let c1 = controls(t + h);
        let k1 = derivative(p, &x, &c0, drift);
        let k2 = derivative(p, &axpy(&x, 0.5 * h, &k1), &cm, drift);
        let k3 = derivative(p, &axpy(&x, 0.5 * h, &k2), &cm, drift);
        let k4 = derivative(p, &axpy(&x, h, &k3), &c1, drift);
        for j in 0..5 {
            x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    x
}

fn pack(s: &VesselState) -> X {
    [s.position.x, s.position.y, s.heading, s.speed, s.yaw_rate]
}

fn unpack(x: &X) -> VesselState {
    VesselState {
        position: Vec2::new(x[0], x[1]),
        heading: wrap_pi(x[2]),
        speed: x[3].max(0.0),
        yaw_rate: x[4],
    }
}

/// Number of sub-steps of at most `preset.substep` covering `duration`.
fn substeps(p: &VesselPreset, duration: f64) -> usize {
    ((duration / p.substep).ceil() as usize).max(1)
}

/// Integrates the plants open loop for `duration` seconds (sub-steps of at most
/// `preset.substep`); `controls` gives the inputs at a time into the span. The heading of the
/// result is wrapped into `[-pi, pi)`.
pub fn integrate<F: FnMut(f64) -> Controls>(
    preset: &VesselPreset,
    state: &VesselState,
    duration: f64,
    drift: Vec2,
    controls: F,
) -> VesselState {
    let n = substeps(preset, duration);
    unpack(&rk4(preset, pack(state), duration, n, drift, controls))
}

/// Largest heading change from the yaw rate over one quadrature piece, `L |r|` (rad).
const PIECE_TURN: f64 = 0.25;

/// Largest heading change from the yaw acceleration over one quadrature piece, `L^2 |r'|`
/// (rad): the four-node rule's error grows with its fourth power.
const PIECE_BEND: f64 = 0.15;

/// Most pieces per half interval before the closed form gives way to RK4.
const MAX_PIECES: usize = 64;

/// Relative slack on the limits within which a reference counts as not clamped: RK4's
/// intermediate states differ from the reference by rounding only, so the clamp changes
/// nothing there either.
const LIMIT_TOL: f64 = 1e-9;

/// Below this end speed (m/s) a decelerating plan may meet the sternway rule in RK4's last
/// stages, so RK4 decides.
const STOP_SPEED: f64 = 1e-6;

/// Gauss-Legendre nodes on `[-1, 1]` and weights, four points (exact to degree 7).
const GL_NODES: [f64; 4] = [
    -0.861_136_311_594_052_6,
    -0.339_981_043_584_856_3,
    0.339_981_043_584_856_3,
    0.861_136_311_594_052_6,
];
const GL_WEIGHTS: [f64; 4] = [
    0.347_854_845_137_453_9,
    0.652_145_154_862_546_1,
    0.652_145_154_862_546_1,
    0.347_854_845_137_453_9,
];

/// Runs a plan: the autopilot's feed-forward controls over both halves of the interval; in
/// closed form when no limit binds ([`execute_closed_form`]), else by RK4 ([`execute_rk4`]).
pub fn execute(
    preset: &VesselPreset,
    state: &VesselState,
    plan: &Plan,
    drift: Vec2,
) -> VesselState {
    execute_from(preset, state, None, plan, drift)
}

/// [`execute`] given `heading_unit`, `unit(state.heading)` when the caller keeps it (one sine
/// fewer per interval).
pub(crate) fn execute_from(
    preset: &VesselPreset,
    state: &VesselState,
    heading_unit: Option<Vec2>,
    plan: &Plan,
    drift: Vec2,
) -> VesselState {
    closed_form(preset, state, heading_unit, plan, drift)
        .unwrap_or_else(|| execute_rk4(preset, state, plan, drift))
}

/// The plan's end state without sub-steps, or `None` when a limit of the plants could bind
/// (or the plan does not start from `state`) and the references are not what the plants do.
pub fn execute_closed_form(
    preset: &VesselPreset,
    state: &VesselState,
    plan: &Plan,
    drift: Vec2,
) -> Option<VesselState> {
    closed_form(preset, state, None, plan, drift)
}

/// [`execute_closed_form`] with the start heading's unit vector when known.
fn closed_form(
    preset: &VesselPreset,
    state: &VesselState,
    heading_unit: Option<Vec2>,
    plan: &Plan,
    drift: Vec2,
) -> Option<VesselState> {
    let [r0, r1, r2] = plan.yaw_rates;
    let (u0, u_end) = (plan.speed0, plan.speed_target);
    if u0 != state.speed || r0 != state.yaw_rate || plan.dt.is_nan() || plan.dt <= 0.0 {
        return None;
    }
    let accel = (u_end - u0) / plan.dt;
    let slack = 1.0 + LIMIT_TOL;
    if accel > preset.accel_max * slack
        || accel < -preset.decel_max * slack
        || (accel < 0.0 && u_end <= STOP_SPEED)
    {
        return None;
    }
    // The rudder is linear over each half: its ends bound it.
    let h = 0.5 * plan.dt;
    let rudder_max = preset.rudder_max * slack;
    for (a, b) in [(r0, r1), (r1, r2)] {
        let lead = preset.nomoto_t * (b - a) / h;
        if ((lead + a) / preset.nomoto_k).abs() > rudder_max
            || ((lead + b) / preset.nomoto_k).abs() > rudder_max
        {
            return None;
        }
    }
    let mut position = state.position + drift * plan.dt;
    let mut heading = state.heading;
    for (half, (a, b)) in [(r0, r1), (r1, r2)].into_iter().enumerate() {
        let t_half = half as f64 * h;
        let yaw_accel = (b - a) / h;
        let pieces = (h * a.abs().max(b.abs()) / PIECE_TURN)
            .max(h * (yaw_accel.abs() / PIECE_BEND).sqrt())
            .ceil()
            .max(1.0);
        if pieces.is_nan() || pieces > MAX_PIECES as f64 {
            return None;
        }
        let pieces = pieces as usize;
        let len = h / pieces as f64;
        let start = match heading_unit {
            Some(u) if half == 0 => u,
            _ => unit_not_kept(heading),
        };
        if a == 0.0 && b == 0.0 {
            // A straight half: the mean speed times its length.
            let mean = u0 + accel * (t_half + 0.5 * h);
            position += start * (mean * h);
            continue;
        }
        // The heading at the nodes is the piece's start turned by less than half a radian
        // (PIECE_TURN + PIECE_BEND / 2): one sine per half, series for the turns, and each
        // piece's start the last one's turned by its whole turn.
        let (mut s0, mut c0) = (start.y, start.x);
        for k in 0..pieces {
            let t0 = k as f64 * len;
            let r_start = a + yaw_accel * t0;
            for (x, w) in GL_NODES.iter().zip(GL_WEIGHTS) {
                let tau = 0.5 * len * (1.0 + x);
                let turn = tau * (r_start + 0.5 * yaw_accel * tau);
                let u = u0 + accel * (t_half + t0 + tau);
                let (st, ct) = sin_cos_small(turn);
                let dir = Vec2::new(c0 * ct - s0 * st, s0 * ct + c0 * st);
                position += dir * (0.5 * len * w * u);
            }
            let (st, ct) = sin_cos_small(len * (r_start + 0.5 * yaw_accel * len));
            (s0, c0) = (s0 * ct + c0 * st, c0 * ct - s0 * st);
        }
        heading += 0.5 * h * (a + b);
    }
    Some(VesselState {
        position,
        heading: wrap_pi(heading),
        speed: u_end.max(0.0),
        yaw_rate: r2,
    })
}

/// `unit(heading)` out of line: inlined, the compiler computes it whether or not a kept vector
/// makes it unneeded.
#[inline(never)]
fn unit_not_kept(heading: f64) -> Vec2 {
    crate::angle::unit(heading)
}

/// Runs a plan by RK4 sub-steps of at most `preset.substep`, whatever the limits.
pub fn execute_rk4(
    preset: &VesselPreset,
    state: &VesselState,
    plan: &Plan,
    drift: Vec2,
) -> VesselState {
    let h = 0.5 * plan.dt;
    let n = substeps(preset, h);
    let mut x = pack(state);
    for half in 0..2 {
        let t0 = half as f64 * h;
        x = rk4(preset, x, h, n, drift, |tau| {
            let (u_ref, du_ref) = plan.speed_reference(t0 + tau);
            let (r_ref, dr_ref) = plan.yaw_reference(half, tau);
            Controls {
                surge_setpoint: u_ref + preset.surge_time_constant * du_ref,
                rudder: (preset.nomoto_t * dr_ref + r_ref) / preset.nomoto_k,
            }
        });
    }
    unpack(&x)
}

/// Advances a vessel by one decision interval `dt` under `command` and a constant `drift`
/// (current plus leeway, over ground). A command outside the reachable set is clamped to it, so
/// the vessel ends the interval on the VCS point its autopilot chose.
pub fn advance(
    preset: &VesselPreset,
    state: &VesselState,
    command: &Command,
    dt: f64,
    drift: Vec2,
) -> Result<VesselState> {
    let reach = ReachableSet::new(preset, state, dt)?;
    Ok(execute(preset, state, &reach.plan(command), drift))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surge_matches_the_analytic_first_order_response() {
        // Small setpoint step: the acceleration limit stays inactive.
        let p = VesselPreset::usv();
        let s = VesselState::new(Vec2::zeros(), 0.0, 2.0);
        let u_c = 2.5;
        for &t in &[0.5, 1.0, 3.0, 7.0] {
            let out = integrate(&p, &s, t, Vec2::zeros(), |_| Controls {
                surge_setpoint: u_c,
                rudder: 0.0,
            });
            let want = u_c + (2.0 - u_c) * (-t / p.surge_time_constant).exp();
            assert!(
                (out.speed - want).abs() < 1e-9,
                "t {t}: {} vs {want}",
                out.speed
            );
            // Straight line: distance is the integral of the speed.
            let dist = u_c * t
                + (2.0 - u_c) * p.surge_time_constant * (1.0 - (-t / p.surge_time_constant).exp());
            assert!((out.position.x - dist).abs() < 1e-8);
        }
    }

    #[test]
    fn surge_respects_the_acceleration_limits() {
        let p = VesselPreset::usv();
        let s = VesselState::new(Vec2::zeros(), 0.0, 1.0);
        let full = integrate(&p, &s, 2.0, Vec2::zeros(), |_| Controls {
            surge_setpoint: 1e6,
            rudder: 0.0,
        });
        assert!((full.speed - (1.0 + 2.0 * p.accel_max)).abs() < 1e-9);
        let stop = integrate(&p, &s, 0.5, Vec2::zeros(), |_| Controls {
            surge_setpoint: -1e6,
            rudder: 0.0,
        });
        assert!((stop.speed - (1.0 - 0.5 * p.decel_max)).abs() < 1e-9);
        let long = integrate(&p, &s, 10.0, Vec2::zeros(), |_| Controls {
            surge_setpoint: -1e6,
            rudder: 0.0,
        });
        assert!(
            long.speed >= 0.0 && long.speed < 1e-9,
            "no sternway: {}",
            long.speed
        );
    }

    #[test]
    fn yaw_matches_the_analytic_nomoto_response() {
        let p = VesselPreset::large_ship();
        let mut s = VesselState::new(Vec2::zeros(), 0.0, 7.0);
        s.yaw_rate = -0.005;
        let delta = 0.2;
        let (k, tn) = (p.nomoto_k, p.nomoto_t);
        for &t in &[5.0, 30.0, 120.0] {
            let out = integrate(&p, &s, t, Vec2::zeros(), |_| Controls {
                surge_setpoint: 7.0,
                rudder: delta,
            });
            let rs = k * delta;
            let r = rs + (s.yaw_rate - rs) * (-t / tn).exp();
            let psi = rs * t + (s.yaw_rate - rs) * tn * (1.0 - (-t / tn).exp());
            assert!((out.yaw_rate - r).abs() < 1e-10, "t {t}");
            assert!((out.heading - wrap_pi(psi)).abs() < 1e-9, "t {t}");
        }
        // Full rudder cannot be exceeded.
        let hard = integrate(&p, &s, 600.0, Vec2::zeros(), |_| Controls {
            surge_setpoint: 7.0,
            rudder: 10.0,
        });
        assert!((hard.yaw_rate - p.rudder_yaw_rate()).abs() < 1e-6);
    }

    /// Random plans from random states, as the VCS agreement tests draw them.
    fn random_plans(
        preset: &VesselPreset,
        dt: (f64, f64),
        seed: u64,
        n: usize,
    ) -> Vec<(VesselState, Plan, Vec2)> {
        use rand::rngs::Xoshiro256PlusPlus;
        use rand::{RngExt, SeedableRng};
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let pi = std::f64::consts::PI;
        (0..n)
            .map(|_| {
                let s = VesselState {
                    position: Vec2::new(
                        rng.random_range(-500.0..500.0),
                        rng.random_range(-500.0..500.0),
                    ),
                    heading: rng.random_range(-pi..pi),
                    speed: rng.random_range(0.0..1.05 * preset.speed_max),
                    yaw_rate: rng.random_range(-1.0..=1.0) * preset.yaw_rate_max,
                };
                let dt = rng.random_range(dt.0..dt.1);
                let reach = ReachableSet::new(preset, &s, dt).unwrap();
                // Some commands beyond the reachable set, clamped by the plan.
                let cmd = Command {
                    speed: rng.random_range(-0.5..1.2) * preset.speed_max,
                    heading: s.heading + rng.random_range(-1.0..1.0),
                };
                let drift = Vec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                (s, reach.plan(&cmd), drift)
            })
            .collect()
    }

    #[test]
    fn closed_form_agrees_with_rk4() {
        // Against the RK4 sub-steps within RK4's own truncation error (1e-7 m), and within
        // 1e-8 m of the converged solution (RK4 with sub-steps 16 times shorter); rounding in
        // speed, heading and yaw rate.
        for (preset, dt) in [
            (VesselPreset::usv(), (0.5, 6.0)),
            (VesselPreset::large_ship(), (2.0, 30.0)),
        ] {
            let mut fine = preset;
            fine.substep /= 16.0;
            let plans = random_plans(&preset, dt, 7, 4000);
            let mut closed = 0;
            for (s, plan, drift) in &plans {
                let rk4 = execute_rk4(&preset, s, plan, *drift);
                let Some(fast) = execute_closed_form(&preset, s, plan, *drift) else {
                    assert_eq!(execute(&preset, s, plan, *drift), rk4);
                    continue;
                };
                closed += 1;
                let truth = execute_rk4(&fine, s, plan, *drift);
                let err = (fast.position - truth.position).norm();
                assert!(
                    err <= 1e-8,
                    "{err} m off the converged solution: {s:?}, {plan:?}"
                );
                let err = (fast.position - rk4.position).norm();
                assert!(err <= 1e-7, "{err} m off RK4: {s:?}, {plan:?}");
                assert!((fast.speed - rk4.speed).abs() <= 1e-9, "{s:?}, {plan:?}");
                assert!(wrap_pi(fast.heading - rk4.heading).abs() <= 1e-9);
                assert!((fast.yaw_rate - rk4.yaw_rate).abs() <= 1e-9);
                assert_eq!(execute(&preset, s, plan, *drift), fast);
                // The caller's kept unit vector is the one computed here, bit for bit.
                let kept = Some(crate::angle::unit(s.heading));
                assert_eq!(execute_from(&preset, s, kept, plan, *drift), fast);
            }
            // Most plans take the closed form; the rest exercise the fallback.
            assert!(closed > plans.len() / 2, "closed form for {closed} plans");
            assert!(closed < plans.len(), "no fallback exercised");
        }
    }

    #[test]
    fn closed_form_declines_when_a_limit_binds() {
        let p = VesselPreset::usv();
        let s = VesselState::new(Vec2::zeros(), 0.0, 2.0);
        let plan = |speed_target: f64, yaw_rates: [f64; 3]| Plan {
            dt: 1.0,
            speed0: 2.0,
            speed_target,
            heading_target: 0.0,
            yaw_rates,
        };
        assert!(execute_closed_form(&p, &s, &plan(2.4, [0.0, 0.1, 0.0]), Vec2::zeros()).is_some());
        // Faster than the acceleration limit.
        assert!(execute_closed_form(&p, &s, &plan(3.0, [0.0; 3]), Vec2::zeros()).is_none());
        // A rudder beyond its limit (a jump in yaw rate within half a second).
        let r = p.rudder_yaw_rate();
        assert!(execute_closed_form(&p, &s, &plan(2.0, [0.0, r, r]), Vec2::zeros()).is_none());
        // Stopping: the sternway rule may act.
        let stop = VesselState::new(Vec2::zeros(), 0.0, 0.5);
        let mut to_rest = plan(0.0, [0.0; 3]);
        to_rest.speed0 = 0.5;
        assert!(execute_closed_form(&p, &stop, &to_rest, Vec2::zeros()).is_none());
        // A plan made for another state.
        let other = VesselState::new(Vec2::zeros(), 0.0, 2.1);
        assert!(execute_closed_form(&p, &other, &plan(2.0, [0.0; 3]), Vec2::zeros()).is_none());
    }

    #[test]
    fn hold_command_keeps_a_straight_course() {
        let p = VesselPreset::usv();
        let s = VesselState::new(Vec2::new(5.0, -3.0), 2.0, 3.0);
        let out = advance(&p, &s, &Command::hold(&s), 4.0, Vec2::zeros()).unwrap();
        assert!((out.heading - 2.0).abs() < 1e-12 && (out.speed - 3.0).abs() < 1e-12);
        let want = s.position + s.velocity_through_water() * 4.0;
        assert!((out.position - want).norm() < 1e-9);
        assert_eq!(out.yaw_rate, 0.0);
    }
}
