//! Step events: collisions, near misses, goal, bounds, time limit, traffic collisions.

use super::*;

#[test]
fn collision_and_near_miss_fire_exactly_when_they_should() {
    // Own ship runs north at 3 m/s straight at an anchored target 100 m ahead.
    let sc = scenario(
        vec![target([0.0, 100.0], SOUTH, 0.0, Behaviour::Anchored)],
        vec![],
    );
    let mut w = World::new(&sc, 1).unwrap();
    let r_or = 2.0 * usv_radius();
    let a = VesselPreset::usv().accel_max;
    let thr = d_safe(r_or, 3.0, w.config().near_miss_time, a).unwrap();
    let (near_from, hit_at) = (first_below(100.0, 3.0, thr), first_below(100.0, 3.0, r_or));
    assert!(near_from < hit_at);
    for k in 1..=hit_at {
        let ev = w.step(HOLD_NORTH);
        assert_eq!(ev.collided(), k == hit_at, "collision at step {k}");
        let near = !ev.near_misses().is_empty();
        assert_eq!(near, k >= near_from && k < hit_at, "near miss at step {k}");
        if near {
            let m = ev.near_misses()[0];
            assert_eq!(m.other, OtherBody::Target { index: 0, id: 1 });
            assert!((m.d_safe - thr).abs() < 1e-9 && m.distance < thr);
        }
    }
}

#[test]
fn obstacle_collisions_and_near_misses_name_the_obstacle() {
    let r = usv_radius();
    let cases: Vec<(StaticObstacle, f64)> = vec![
        // (obstacle, distance from own centre at start to its outline along the track)
        (
            StaticObstacle::Disc {
                center: [0.0, 100.0],
                radius: 5.0,
            },
            95.0,
        ),
        (
            StaticObstacle::DiscChain {
                points: vec![[-32.0, 100.0], [32.0, 100.0]], // a disc at x = 0
                radius: 4.0,
            },
            96.0,
        ),
        (
            StaticObstacle::Polygon {
                vertices: vec![[-10.0, 100.0], [10.0, 100.0], [10.0, 120.0], [-10.0, 120.0]],
            },
            100.0,
        ),
    ];
    for (obstacle, gap0) in cases {
        let far = StaticObstacle::Disc {
            center: [500.0, 500.0],
            radius: 1.0,
        };
        let sc = scenario(vec![], vec![far, obstacle.clone()]);
        let mut w = World::new(&sc, 1).unwrap();
        let reach = d_safe(r, 3.0, w.config().near_miss_time, 0.0).unwrap();
        let (near_from, hit_at) = (first_below(gap0, 3.0, reach), first_below(gap0, 3.0, r));
        for k in 1..=hit_at {
            let ev = w.step(HOLD_NORTH);
            let hit = ev.collisions();
            assert_eq!(hit.len(), usize::from(k == hit_at), "{obstacle:?} step {k}");
            if let Some(c) = hit.first() {
                assert_eq!(c.other, OtherBody::Obstacle { index: 1 });
            }
            let near = ev.near_misses();
            assert_eq!(
                near.len(),
                usize::from(k >= near_from && k < hit_at),
                "{obstacle:?} step {k}"
            );
        }
    }
}

#[test]
fn goal_bounds_and_time_limit_fire_exactly_when_they_should() {
    let mut sc = scenario(vec![], vec![]);
    sc.own_ship.goal = [0.0, 50.0];
    sc.own_ship.goal_radius = 9.0; // reached once y >= 41, at 13.67 s
    sc.bounds = Some(Bounds {
        min: [-100.0, -100.0],
        max: [100.0, 61.0], // left once y > 61, at 20.33 s
    });
    sc.time_limit = 30.5;
    let mut w = World::new(&sc, 1).unwrap();
    assert!(!w.events().goal_reached());
    for k in 1..=31u64 {
        let ev = w.step(HOLD_NORTH);
        let y = 3.0 * k as f64;
        assert_eq!(ev.goal_reached(), (41.0..=59.0).contains(&y), "step {k}");
        assert_eq!(ev.out_of_bounds(), y > 61.0, "step {k}");
        assert_eq!(ev.time_limit(), k >= 31, "step {k}");
        assert_eq!(ev.step(), k);
        assert!((ev.goal_distance() - (50.0 - y).abs()).abs() < 1e-9);
    }
}

#[test]
fn traffic_collisions_are_reported() {
    let sc = scenario(
        vec![
            target([-1000.0, 0.0], EAST, 3.0, Behaviour::ConstantVelocity),
            target([-900.0, 0.0], WEST, 2.0, Behaviour::ConstantVelocity),
        ],
        vec![],
    );
    let mut w = World::new(&sc, 1).unwrap();
    let mut seen = false;
    run(&mut w, 25, |w| {
        if let Some(c) = w.events().traffic_collisions().first() {
            assert_eq!(c.target, 0);
            assert_eq!(c.other, OtherBody::Target { index: 1, id: 2 });
            seen = true;
        }
    });
    assert!(seen);
}
