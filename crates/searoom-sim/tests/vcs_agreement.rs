//! The VCS and the dynamics agree: every velocity the VCS admits is reached at the end of the
//! decision interval, and nothing outside it is.
//!
//! Tolerance: reached speed within 1e-9 m/s and heading within 1e-9 rad of the target (the
//! autopilot tracks its reference exactly; only rounding remains).

use std::f64::consts::PI;

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::angle::{direction_angle, wrap_pi};
use searoom_sim::{Command, ReachableSet, Vec2, VesselPreset, VesselState, advance};

const SPEED_TOL: f64 = 1e-9;
const HEADING_TOL: f64 = 1e-9;

struct Case {
    preset: VesselPreset,
    dt: (f64, f64),
    drift: f64,
}

fn cases() -> [Case; 2] {
    [
        Case {
            preset: VesselPreset::usv(),
            dt: (0.5, 6.0),
            drift: 1.0,
        },
        Case {
            preset: VesselPreset::large_ship(),
            dt: (2.0, 30.0),
            drift: 1.5,
        },
    ]
}

fn random_state(rng: &mut Xoshiro256PlusPlus, p: &VesselPreset) -> VesselState {
    VesselState {
        position: Vec2::new(
            rng.random_range(-500.0..500.0),
            rng.random_range(-500.0..500.0),
        ),
        heading: rng.random_range(-PI..PI),
        // A little above the top speed too, where the speed range collapses.
        speed: rng.random_range(0.0..1.05 * p.speed_max),
        yaw_rate: rng.random_range(-1.0..=1.0) * p.yaw_rate_max,
    }
}

fn random_drift(rng: &mut Xoshiro256PlusPlus, max: f64) -> Vec2 {
    Vec2::new(rng.random_range(-max..max), rng.random_range(-max..max))
        * std::f64::consts::FRAC_1_SQRT_2
}

#[test]
fn every_admitted_velocity_is_reached() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(31);
    for case in cases() {
        let p = &case.preset;
        let mut turning_starts = 0;
        for _ in 0..3000 {
            let s = random_state(&mut rng, p);
            let dt = rng.random_range(case.dt.0..case.dt.1);
            let drift = random_drift(&mut rng, case.drift);
            let vcs = ReachableSet::new(p, &s, dt).unwrap().vcs(drift).unwrap();
            if vcs.heading() != s.heading {
                turning_starts += 1;
            }
            for _ in 0..4 {
                let v = vcs.sample(rng.random(), rng.random());
                let cmd = Command::from_velocity_over_ground(v, drift, s.heading);
                let end = advance(p, &s, &cmd, dt, drift).unwrap();
                assert!(
                    (end.speed - cmd.speed).abs() <= SPEED_TOL,
                    "speed {} vs {} from {s:?}, dt {dt}",
                    end.speed,
                    cmd.speed
                );
                if cmd.speed > 1e-6 {
                    let e = wrap_pi(end.heading - cmd.heading).abs();
                    assert!(e <= HEADING_TOL, "heading error {e} from {s:?}, dt {dt}");
                }
                let reached = end.velocity_over_ground(drift);
                assert!((reached - v).norm() <= 1e-8 * (1.0 + p.speed_max));
                assert!(end.yaw_rate.abs() <= p.yaw_rate_max * (1.0 + 1e-9));
            }
        }
        assert!(turning_starts > 1000, "asymmetric sectors exercised");
    }
}

#[test]
fn velocities_just_outside_are_not_reached() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(32);
    let eps = 0.01;
    for case in cases() {
        let p = &case.preset;
        for _ in 0..2000 {
            let s = random_state(&mut rng, p);
            let dt = rng.random_range(case.dt.0..case.dt.1);
            let drift = random_drift(&mut rng, case.drift);
            let vcs = ReachableSet::new(p, &s, dt).unwrap().vcs(drift).unwrap();
            let (lo, hi) = vcs.speed_range();
            let half = vcs.half_width();
            let offset = rng.random_range(-1.0..=1.0) * half;
            let mut outside = vec![vcs.velocity(hi + eps, offset)];
            if lo > eps {
                outside.push(vcs.velocity(lo - eps, offset));
            }
            if !vcs.is_full_circle() && half + eps < PI {
                let sp = 0.5 * (lo + hi);
                if sp > 0.1 {
                    outside.push(vcs.velocity(sp, half + eps));
                    outside.push(vcs.velocity(sp, -half - eps));
                }
            }
            for v in outside {
                assert!(!vcs.contains(v));
                let cmd = Command::from_velocity_over_ground(v, drift, s.heading);
                let end = advance(p, &s, &cmd, dt, drift).unwrap();
                let reached = end.velocity_over_ground(drift);
                assert!(vcs.contains(reached), "clamped onto the VCS");
                // eps outside in speed, or eps rad at a speed of at least 0.1 m/s.
                let gap = (reached - v).norm();
                assert!(gap > 0.5 * eps * 0.1, "reached {gap} close to {v:?}");
                assert!(end.speed <= hi + SPEED_TOL && end.speed >= lo - SPEED_TOL);
            }
        }
    }
}

#[test]
fn any_command_ends_inside_the_vcs() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(33);
    for case in cases() {
        let p = &case.preset;
        for _ in 0..3000 {
            let s = random_state(&mut rng, p);
            let dt = rng.random_range(case.dt.0..case.dt.1);
            let drift = random_drift(&mut rng, case.drift);
            let vcs = ReachableSet::new(p, &s, dt).unwrap().vcs(drift).unwrap();
            let cmd = Command {
                speed: rng.random_range(0.0..2.0 * p.speed_max),
                heading: rng.random_range(-10.0..10.0),
            };
            let end = advance(p, &s, &cmd, dt, drift).unwrap();
            assert!(
                vcs.contains(end.velocity_over_ground(drift)),
                "{s:?} {cmd:?} dt {dt}"
            );
        }
    }
}

#[test]
fn chained_intervals_keep_agreeing() {
    // Turning builds up yaw rate across intervals; each new VCS must still be exact.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(34);
    for case in cases() {
        let p = &case.preset;
        let dt = case.dt.0 * 2.0;
        let mut s = VesselState::new(Vec2::zeros(), 0.0, 0.6 * p.speed_max);
        for step in 0..2000 {
            let vcs = ReachableSet::new(p, &s, dt)
                .unwrap()
                .vcs(Vec2::zeros())
                .unwrap();
            // Mostly hard turns to one side, sometimes anything.
            let (u1, u2) = if step % 7 == 0 {
                (rng.random(), rng.random())
            } else {
                (rng.random(), 1.0 - 0.05 * rng.random::<f64>())
            };
            let v = vcs.sample(u1, u2);
            let cmd = Command::from_velocity_over_ground(v, Vec2::zeros(), s.heading);
            let end = advance(p, &s, &cmd, dt, Vec2::zeros()).unwrap();
            assert!((end.speed - cmd.speed).abs() <= SPEED_TOL);
            if cmd.speed > 1e-6 {
                assert!(wrap_pi(end.heading - direction_angle(v)).abs() <= HEADING_TOL);
            }
            end.validate(p)
                .unwrap_or_else(|e| panic!("step {step}: {e}"));
            s = end;
        }
    }
}

#[test]
fn advance_is_bit_for_bit_deterministic() {
    let p = VesselPreset::usv();
    let run = || {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut s = VesselState::new(Vec2::zeros(), 0.2, 2.0);
        for _ in 0..200 {
            let vcs = ReachableSet::new(&p, &s, 1.0)
                .unwrap()
                .vcs(Vec2::zeros())
                .unwrap();
            let v = vcs.sample(rng.random(), rng.random());
            let cmd = Command::from_velocity_over_ground(v, Vec2::zeros(), s.heading);
            s = advance(&p, &s, &cmd, 1.0, Vec2::new(0.1, 0.0)).unwrap();
        }
        s
    };
    let (a, b) = (run(), run());
    assert_eq!(a.position.x.to_bits(), b.position.x.to_bits());
    assert_eq!(a.position.y.to_bits(), b.position.y.to_bits());
    assert_eq!(a.heading.to_bits(), b.heading.to_bits());
    assert_eq!(a.yaw_rate.to_bits(), b.yaw_rate.to_bits());
}
