//! Micro-benchmarks of the hot paths: cone membership, TTC, CPA and safe-velocity selection.

#![allow(missing_docs)]

use std::f64::consts::FRAC_PI_2;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use searoom_geometry::{
    Cone, ConeKind, KinematicLimits, SelectionScratch, Vcs, Vec2, VelocityObstacle, Wedge, cpa,
    safe_velocity, safe_velocity_with_rules, time_to_collision,
};

fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

/// Own ship at the origin heading north at 5 m/s; VCS of a 3 s decision interval.
fn own_vcs() -> (Vec2, Vcs) {
    let limits = KinematicLimits {
        speed_min: 0.0,
        speed_max: 8.0,
        accel_max: 0.3,
        decel_max: 0.6,
        yaw_rate_max: 0.15,
    };
    let vcs = Vcs::from_limits(FRAC_PI_2, 5.0, &limits, 3.0, v(0.0, 0.0)).unwrap();
    (v(0.0, 5.0), vcs)
}

/// `n` ships in a harbour approach: one head-on and one crossing from starboard (both put the
/// command inside their cones), the rest spread around at 300-3000 m (deterministic).
fn traffic(n: usize, kind: ConeKind, v_r: Vec2) -> Vec<VelocityObstacle> {
    traffic_states(n)
        .into_iter()
        .map(|(p, v_o)| VelocityObstacle::new(kind, p, v_r, v_o, 60.0, 600.0).unwrap())
        .collect()
}

/// The relative positions and velocities of [`traffic`].
fn traffic_states(n: usize) -> Vec<(Vec2, Vec2)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (p, v_o) = match i {
            0 => (v(15.0, 1200.0), v(0.0, -4.0)),
            1 => (v(900.0, 900.0), v(-5.0, 0.0)),
            _ => {
                let a = 2.399963 * i as f64; // golden angle
                let d = 300.0 + 2700.0 * ((i as f64 * 0.618034) % 1.0);
                let h = 1.3 * i as f64;
                (
                    v(a.cos(), a.sin()) * d,
                    v(h.cos(), h.sin()) * (1.0 + (i % 5) as f64),
                )
            }
        };
        out.push((p, v_o));
    }
    out
}

fn membership(c: &mut Criterion) {
    let vo = Cone::vo(v(15.0, 1200.0), v(0.0, -4.0), 60.0, 600.0).unwrap();
    let hivo =
        VelocityObstacle::hivo(v(15.0, 1200.0), v(0.3, 5.0), v(0.0, -4.0), 60.0, 600.0).unwrap();
    let probes: Vec<Vec2> = (0..64)
        .map(|i| v(-3.0 + 0.1 * i as f64, 5.0 - 0.05 * i as f64))
        .collect();
    c.bench_function("contains/vo (64 probes)", |b| {
        b.iter(|| {
            probes
                .iter()
                .filter(|&&u| black_box(&vo).contains(u))
                .count()
        })
    });
    c.bench_function("contains/hivo (64 probes)", |b| {
        b.iter(|| {
            probes
                .iter()
                .filter(|&&u| black_box(&hivo).contains(u))
                .count()
        })
    });
    c.bench_function("time_to_collision", |b| {
        b.iter(|| time_to_collision(black_box(v(10.0, 1.0)), black_box(v(2.0, 0.0)), 2.0))
    });
    c.bench_function("cpa", |b| {
        b.iter(|| cpa(black_box(v(10.0, 1.0)), black_box(v(2.0, 0.3))))
    });
}

fn selection(c: &mut Criterion) {
    let (v_r, vcs) = own_vcs();
    for kind in [ConeKind::Vo, ConeKind::Hivo] {
        for n in [1usize, 8, 32] {
            let obstacles = traffic(n, kind, v_r);
            let mut scratch = SelectionScratch::with_capacity(n);
            let out = safe_velocity(v_r, &vcs, &obstacles, &mut scratch).unwrap();
            assert!(out.intervened && !out.infeasible, "{kind:?} {n}: {out:?}");
            c.bench_function(&format!("select/{}/{n}/intervene", kind.name()), |b| {
                b.iter(|| {
                    safe_velocity(black_box(v_r), &vcs, black_box(&obstacles), &mut scratch)
                        .unwrap()
                })
            });
            // The fast path: a safe command passes unchanged.
            let safe = out.velocity;
            c.bench_function(&format!("select/{}/{n}/pass", kind.name()), |b| {
                b.iter(|| {
                    safe_velocity(black_box(safe), &vcs, black_box(&obstacles), &mut scratch)
                        .unwrap()
                })
            });
        }
    }
}

/// 8 HIVO cones with passing-side rules for the head-on and the crossing ship.
fn selection_with_rules(c: &mut Criterion) {
    let (v_r, vcs) = own_vcs();
    let obstacles = traffic(8, ConeKind::Hivo, v_r);
    let rules = [
        Wedge::colreg(v(15.0, 1200.0), v(0.0, -4.0)).unwrap(),
        Wedge::colreg(v(900.0, 900.0), v(-5.0, 0.0)).unwrap(),
    ];
    let mut scratch = SelectionScratch::with_capacity(8);
    let out = safe_velocity_with_rules(v_r, &vcs, &obstacles, &rules, &mut scratch).unwrap();
    assert!(out.intervened && !out.infeasible, "{out:?}");
    c.bench_function("select/hivo/8+2rules/intervene", |b| {
        b.iter(|| {
            safe_velocity_with_rules(
                black_box(v_r),
                &vcs,
                black_box(&obstacles),
                &rules,
                &mut scratch,
            )
            .unwrap()
        })
    });
}

/// What a shield pays per contact: building the cone, or only testing whether it can reach
/// the VCS (`may_reach`, which lets it skip building most cones).
fn culling(c: &mut Criterion) {
    let (v_r, vcs) = own_vcs();
    let (center, radius) = vcs.bounding_disc();
    let states = traffic_states(32);
    let mut cones = Vec::with_capacity(states.len());
    c.bench_function("cones/hivo/32/build", |b| {
        b.iter(|| {
            cones.clear();
            for &(p, v_o) in black_box(&states) {
                VelocityObstacle::push_new(&mut cones, ConeKind::Hivo, p, v_r, v_o, 60.0, 600.0)
                    .unwrap();
            }
            cones.len()
        })
    });
    c.bench_function("cones/hivo/32/may_reach", |b| {
        b.iter(|| {
            black_box(&states)
                .iter()
                .filter(|&&(p, v_o)| {
                    VelocityObstacle::may_reach(
                        ConeKind::Hivo,
                        p,
                        v_r,
                        v_o,
                        60.0,
                        600.0,
                        center,
                        radius,
                    )
                })
                .count()
        })
    });
}

criterion_group!(
    benches,
    membership,
    selection,
    selection_with_rules,
    culling
);
criterion_main!(benches);
