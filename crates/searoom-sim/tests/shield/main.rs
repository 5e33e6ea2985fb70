//! The shield: pass-through, minimal correction, held-constant safety against the true hulls,
//! monotone inflation, COLREG manoeuvres, Rule 17, the report's figures, allocation-freedom,
//! and a closed loop over seeded encounters, shielded and not.

use std::f64::consts::{FRAC_PI_2, PI};

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use searoom_sim::geometry::{ConeKind, Vcs, VelocityObstacle};
use searoom_sim::shield::{
    ContactDisc, Inflation, ManoeuvreConfig, OwnKinematics, Shield, ShieldConfig, ShieldMode,
    StaticDisc,
};
use searoom_sim::{
    ColregConfig, Command, Encounter, EncounterTracker, Pose, TrackCovariance, Vec2, VesselPreset,
    VesselState, advance, vcs,
};

mod closed_loop;
mod colreg;
mod manoeuvre;
mod selection;

fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

fn det(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

fn config(mode: ShieldMode, inflation: Inflation, colreg: bool) -> ShieldConfig {
    ShieldConfig {
        mode,
        inflation,
        colreg,
        ..ShieldConfig::default()
    }
}

/// Own USV at the origin heading north at 3 m/s, and its one-second VCS.
fn own_usv() -> (OwnKinematics, Vcs) {
    let preset = VesselPreset::usv();
    let state = VesselState::new(v(0.0, 0.0), FRAC_PI_2, 3.0);
    let own = OwnKinematics {
        position: state.position,
        velocity_over_ground: state.velocity_over_ground(Vec2::zeros()),
        radius: preset.collision_radius(),
    };
    (own, vcs(&preset, &state, 1.0, Vec2::zeros()).unwrap())
}

fn contact(px: f64, py: f64, vx: f64, vy: f64, radius: f64) -> ContactDisc {
    ContactDisc {
        position: v(px, py),
        velocity: v(vx, vy),
        radius,
        covariance: TrackCovariance::EXACT,
    }
}

/// Reference TTC of the hull discs (textbook quadratic; grazing and missing give `inf`).
fn ref_ttc(p: Vec2, w: Vec2, r: f64) -> f64 {
    let (a, b, c) = (w.dot(&w), p.dot(&w), p.dot(&p) - r * r);
    if c <= 0.0 {
        return 0.0;
    }
    if a < 1e-18 || b <= 0.0 || b * b - a * c <= 0.0 {
        return f64::INFINITY;
    }
    (b - (b * b - a * c).sqrt()) / a
}

/// Smallest centre distance of straight-line relative motion over `[0, t_end]`, sampled finely
/// and refined at the analytic CPA.
fn brute_min_distance(p: Vec2, w: Vec2, t_end: f64) -> f64 {
    let n = 20_000;
    let mut best = p.norm();
    for k in 0..=n {
        let t = t_end * k as f64 / n as f64;
        best = best.min((p - w * t).norm());
    }
    let a = w.dot(&w);
    if a > 0.0 {
        let t = (p.dot(&w) / a).clamp(0.0, t_end);
        best = best.min((p - w * t).norm());
    }
    best
}

/// A random scene around own USV: contacts aimed near own ship, a few statics.
fn random_scene(rng: &mut Xoshiro256PlusPlus) -> (Vec<ContactDisc>, Vec<StaticDisc>) {
    let n = rng.random_range(1..6);
    let contacts = (0..n)
        .map(|_| {
            let t_hit = rng.random_range(20.0..150.0);
            let heading = rng.random_range(-PI..PI);
            let speed = rng.random_range(0.0..6.0);
            let vel = v(heading.cos(), heading.sin()) * speed;
            let meet = v(0.0, 3.0) * t_hit + v(rng.random_range(-20.0..20.0), 0.0);
            ContactDisc {
                position: meet - vel * t_hit,
                velocity: vel,
                radius: rng.random_range(2.0..30.0),
                covariance: TrackCovariance::EXACT,
            }
        })
        .filter(|c| c.position.norm() > c.radius + 40.0)
        .collect();
    let statics = (0..rng.random_range(0..3))
        .map(|_| StaticDisc {
            center: v(rng.random_range(-30.0..30.0), rng.random_range(60.0..400.0)),
            radius: rng.random_range(1.0..10.0),
        })
        .collect();
    (contacts, statics)
}

/// Cone membership; on a HIVO's line of sight (to rounding) the selection may take the limit
/// from either side (the closure of eq. 3), so there only both cones together forbid.
fn forbidden(cone: &VelocityObstacle, u: Vec2) -> bool {
    match cone {
        VelocityObstacle::Hivo(h) => {
            let (p, w) = (h.vo.relative_position(), u - h.vo.apex());
            if det(p, w).abs() <= 1e-7 * p.norm() * (1.0 + w.norm()) {
                h.vo.contains(u) && h.ivo().contains(u)
            } else {
                cone.contains(u)
            }
        }
        _ => cone.contains(u),
    }
}

/// Own USV heading north at 3 m/s; a ship from port heading east at 3 m/s, both reaching
/// (0, 450) at t = 150 s. Returns, per step, (tcpa, report) while the role is stand-on.
fn stand_on_run(colreg: bool) -> Vec<(f64, searoom_sim::ShieldReport)> {
    let preset = VesselPreset::usv();
    let mut state = VesselState::new(v(0.0, 0.0), FRAC_PI_2, 3.0);
    let mut target = contact(-450.0, 450.0, 3.0, 0.0, 10.0);
    let mut shield = Shield::new(config(ShieldMode::Vo, Inflation::DSafe, colreg)).unwrap();
    let mut out = Vec::new();
    for _ in 0..200 {
        let own = OwnKinematics {
            position: state.position,
            velocity_over_ground: state.velocity_over_ground(Vec2::zeros()),
            radius: preset.collision_radius(),
        };
        let vcs = vcs(&preset, &state, 1.0, Vec2::zeros()).unwrap();
        // The policy would rather turn hard to port.
        let command = v(-1.0, 3.0);
        let r = shield
            .filter(
                command,
                &own,
                &vcs,
                &[target],
                &[],
                &[Some(Encounter::CrossingStandOn)],
            )
            .unwrap();
        let p = target.position - own.position;
        let w = own.velocity_over_ground - target.velocity;
        out.push((p.dot(&w) / w.norm_squared(), r));
        let cmd = Command::from_velocity_over_ground(r.executed, Vec2::zeros(), state.heading);
        state = advance(&preset, &state, &cmd, 1.0, Vec2::zeros()).unwrap();
        target.position += target.velocity;
        let gap = (target.position - state.position).norm();
        assert!(gap > preset.collision_radius() + 10.0, "collision");
    }
    out
}

#[derive(Debug, Clone, Copy)]
struct Target {
    position: Vec2,
    velocity: Vec2,
    radius: f64,
}

/// Seeded head-on, crossing (both sides) and overtaking setups: own USV heading north at
/// 3 m/s, the target on a near-collision course meeting it 60-200 s ahead.
fn setup(seed: u64) -> Target {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let kind = seed % 4;
    let (heading, speed) = match kind {
        0 => (
            -FRAC_PI_2 + rng.random_range(-0.1..0.1),
            rng.random_range(1.0..5.0),
        ),
        1 => (PI + rng.random_range(-0.6..0.6), rng.random_range(1.0..5.0)), // from starboard
        2 => (rng.random_range(-0.6..0.6), rng.random_range(1.0..5.0)),      // from port
        _ => (
            FRAC_PI_2 + rng.random_range(-0.1..0.1),
            rng.random_range(0.5..1.5),
        ),
    };
    let velocity = v(heading.cos(), heading.sin()) * speed;
    let t_meet = rng.random_range(60.0..200.0);
    let radius = rng.random_range(2.0..15.0);
    let miss = rng.random_range(-1.0..1.0) * (radius + 2.0);
    let meet = v(miss, 3.0 * t_meet);
    Target {
        position: meet - velocity * t_meet,
        velocity,
        radius,
    }
}

#[derive(Debug, Default)]
struct Tally {
    collisions: usize,
    collisions_without_infeasible: usize,
    episodes_with_infeasible: usize,
    interventions: usize,
    rules_relaxed: usize,
    steps: usize,
    /// Per setup kind (head-on, crossing from starboard, from port, overtaking): collisions,
    /// episodes with an infeasible step, steps with the rules relaxed.
    by_kind: [[usize; 3]; 4],
}

/// Smallest distance between two straight segments of simultaneous motion over one step.
fn segment_min_distance(p0: Vec2, p1: Vec2, q0: Vec2, q1: Vec2) -> f64 {
    let (d, w) = (q0 - p0, (q1 - q0) - (p1 - p0));
    let a = w.norm_squared();
    let t = if a > 0.0 {
        (-d.dot(&w) / a).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (d + w * t).norm()
}

fn closed_loop(mode: ShieldMode, inflation: Inflation, episodes: u64) -> Tally {
    let preset = VesselPreset::usv();
    let colreg = ColregConfig::default();
    let mut tally = Tally::default();
    let mut shield = Shield::with_capacity(config(mode, inflation, true), 1).unwrap();
    for seed in 0..episodes {
        let mut target = setup(seed);
        shield.reset();
        let mut state = VesselState::new(v(0.0, 0.0), FRAC_PI_2, 3.0);
        let mut tracker = EncounterTracker::new();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1000 + seed);
        let (mut collided, mut infeasible) = (false, false);
        let goal = v(0.0, 3000.0);
        for _ in 0..260 {
            let vel = state.velocity_over_ground(Vec2::zeros());
            let own = OwnKinematics {
                position: state.position,
                velocity_over_ground: vel,
                radius: preset.collision_radius(),
            };
            let role = tracker.observe(
                &Pose {
                    position: state.position,
                    heading: state.heading,
                    velocity: vel,
                },
                &Pose {
                    position: target.position,
                    heading: target.velocity.y.atan2(target.velocity.x),
                    velocity: target.velocity,
                },
                &colreg,
                1.0,
            );
            // Goal seeking at cruise speed with some heading noise.
            let to_goal = goal - state.position;
            let h = to_goal.y.atan2(to_goal.x) + rng.random_range(-0.15..0.15);
            let command = v(h.cos(), h.sin()) * 3.0;
            let vcs = vcs(&preset, &state, 1.0, Vec2::zeros()).unwrap();
            let contacts = [ContactDisc {
                position: target.position,
                velocity: target.velocity,
                radius: target.radius,
                covariance: TrackCovariance::EXACT,
            }];
            let r = shield
                .filter(command, &own, &vcs, &contacts, &[], &[Some(role)])
                .unwrap();
            tally.steps += 1;
            tally.interventions += r.intervened as usize;
            tally.rules_relaxed += r.rules_relaxed as usize;
            tally.by_kind[(seed % 4) as usize][2] += r.rules_relaxed as usize;
            infeasible |= r.infeasible;
            let cmd = Command::from_velocity_over_ground(r.executed, Vec2::zeros(), state.heading);
            let next = advance(&preset, &state, &cmd, 1.0, Vec2::zeros()).unwrap();
            let t_next = target.position + target.velocity;
            let d = segment_min_distance(state.position, next.position, target.position, t_next);
            collided |= d < preset.collision_radius() + target.radius;
            state = next;
            target.position = t_next;
        }
        tally.collisions += collided as usize;
        tally.collisions_without_infeasible += (collided && !infeasible) as usize;
        tally.episodes_with_infeasible += infeasible as usize;
        tally.by_kind[(seed % 4) as usize][0] += collided as usize;
        tally.by_kind[(seed % 4) as usize][1] += infeasible as usize;
    }
    tally
}

fn manoeuvre_config() -> ShieldConfig {
    ShieldConfig {
        colreg_manoeuvre: Some(ManoeuvreConfig::default()),
        ..ShieldConfig::default()
    }
}

fn vcs_of(state: &VesselState) -> Vcs {
    vcs(&VesselPreset::usv(), state, 1.0, Vec2::zeros()).unwrap()
}
