//! The world: target behaviours do what they say, events fire exactly when they should, per-pair
//! CPA agrees with the geometry crate, stepping is deterministic, and the spatial index finds
//! what brute force finds.

mod common;

use common::*;
use proptest::prelude::*;
use searoom_sim::angle::{unit, wrap_pi};
use searoom_sim::geometry::{cpa, d_safe};
use searoom_sim::scenario::{AvoidanceCone, Behaviour, Bounds, NonCompliance, StaticObstacle};
use searoom_sim::{
    Command, CurrentConfig, CurrentVariation, Encounter, HashGrid, OtherBody, Pose, SensorConfig,
    Vec2, VesselPreset, WindConfig, World, colreg::assess,
};

const HOLD_NORTH: Command = Command {
    speed: 3.0,
    heading: NORTH,
};

fn deg(x: f64) -> f64 {
    x.to_radians()
}

fn usv_radius() -> f64 {
    VesselPreset::usv().collision_radius()
}

/// Runs `steps` intervals with own ship holding north, calling `f` after each.
fn run(world: &mut World, steps: usize, mut f: impl FnMut(&World)) {
    for _ in 0..steps {
        world.step(HOLD_NORTH);
        f(world);
    }
}

#[test]
fn give_way_target_turns_early_to_starboard_and_passes_astern() {
    // Target from the west heading east: own ship (northbound) is on its starboard bow.
    let sc = scenario(vec![target([-300.0, 300.0], EAST, 3.0, colreg())], vec![]);
    let mut w = World::new(&sc, 1).unwrap();
    let (mut lo, mut hi, mut min_range) = (0.0f64, 0.0f64, f64::INFINITY);
    let mut crossing = None;
    let mut prev_x = -300.0;
    let mut step = 0;
    run(&mut w, 400, |w| {
        step += 1;
        let ev = w.events();
        assert!(!ev.collided());
        let t = &w.targets()[0];
        let off = wrap_pi(t.state.heading - EAST);
        (lo, hi) = (lo.min(off), hi.max(off));
        min_range = min_range.min(ev.pairs()[0].range);
        let x = t.state.position.x;
        if prev_x < 0.0 && x >= 0.0 {
            crossing = Some((t.state.position.y, w.own().state.position.y));
        }
        prev_x = x;
        if step == 1 {
            let e = w.traffic().agents()[0].engagements();
            assert_eq!(e.len(), 1);
            assert_eq!(e[0].tracker.role(), Encounter::CrossingGiveWay);
            assert_eq!(ev.pairs()[0].encounter, Encounter::CrossingStandOn);
        }
        if step == 10 {
            assert!(off < -deg(15.0), "early: {} deg by 10 s", off.to_degrees());
        }
    });
    assert!(lo < -deg(30.0), "clear starboard turn: {}", lo.to_degrees());
    assert!(hi < deg(0.5), "never to port: {}", hi.to_degrees());
    let (ty, oy) = crossing.expect("the target crosses own ship's track");
    assert!(ty < oy - 50.0, "astern of own ship: {ty} vs {oy}");
    assert!(
        min_range > 2.0 * usv_radius() + 50.0,
        "min range {min_range}"
    );
    let end = wrap_pi(w.targets()[0].state.heading - EAST);
    assert!(
        end.abs() < deg(2.0),
        "resumed its course: {}",
        end.to_degrees()
    );
}

#[test]
fn stand_on_target_keeps_course_and_speed_until_rule_17() {
    // Target from the east heading west: own ship is on its port bow, so it stands on; own
    // ship (the give-way vessel) does not act.
    let sc = scenario(vec![target([300.0, 300.0], WEST, 3.0, colreg())], vec![]);
    let mut w = World::new(&sc, 1).unwrap();
    let trigger = w.config().traffic.stand_on_act_tcpa;
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    let mut first_action = None;
    for k in 1..=300 {
        let tcpa_before = w.events().pairs()[0].tcpa;
        let ev = w.step(HOLD_NORTH);
        assert!(!ev.collided(), "step {k}");
        let t = &w.targets()[0];
        let off = wrap_pi(t.state.heading - WEST);
        if first_action.is_none() && tcpa_before > trigger + 1e-6 {
            assert!(off.abs() < 1e-9, "step {k}: heading changed before Rule 17");
            assert!((t.state.speed - 3.0).abs() < 1e-9);
            let e = w.traffic().agents()[0].engagements();
            assert_eq!(e[0].tracker.role(), Encounter::CrossingStandOn);
            assert!(!e[0].acting);
        } else if first_action.is_none() && off.abs() > 1e-6 {
            first_action = Some((k, tcpa_before));
        }
        (lo, hi) = (lo.min(off), hi.max(off));
    }
    let (_, tcpa) = first_action.expect("the stand-on ship acts");
    assert!(
        tcpa <= trigger && tcpa > trigger - 2.0,
        "acted at tcpa {tcpa}"
    );
    assert!(lo < -deg(20.0), "acts to starboard: {}", lo.to_degrees());
    assert!(hi < deg(0.5), "never to port: {}", hi.to_degrees());
}

#[test]
fn head_on_compliant_pair_turns_to_starboard_and_passes_port_to_port() {
    for cone in [AvoidanceCone::Vo, AvoidanceCone::Ivo, AvoidanceCone::Hivo] {
        let b = Behaviour::Colreg {
            cone,
            horizon: None,
            waypoints: vec![],
        };
        // Far from own ship (beyond the awareness range): only the pair matters.
        let sc = scenario(
            vec![
                target([-3000.0, 0.0], NORTH, 3.0, b.clone()),
                target([-3000.0, 1000.0], SOUTH, 3.0, b),
            ],
            vec![],
        );
        let mut w = World::new(&sc, 1).unwrap();
        let (mut a_lo, mut b_lo, mut a_hi, mut b_hi) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut abeam = None;
        let mut min_range = f64::INFINITY;
        run(&mut w, 500, |w| {
            let ev = w.events();
            assert!(ev.traffic_collisions().is_empty(), "{cone:?}");
            let (a, b) = (&w.targets()[0].state, &w.targets()[1].state);
            let (oa, ob) = (wrap_pi(a.heading - NORTH), wrap_pi(b.heading - SOUTH));
            (a_lo, a_hi, b_lo, b_hi) = (a_lo.min(oa), a_hi.max(oa), b_lo.min(ob), b_hi.max(ob));
            min_range = min_range.min((a.position - b.position).norm());
            if abeam.is_none() && b.position.y <= a.position.y {
                abeam = Some(a.position.x - b.position.x);
            }
        });
        assert!(
            a_lo < -deg(10.0) && b_lo < -deg(10.0),
            "{cone:?}: both to starboard"
        );
        assert!(
            a_hi < deg(0.5) && b_hi < deg(0.5),
            "{cone:?}: neither to port"
        );
        let sep = abeam.expect("they pass");
        assert!(
            sep > 0.0,
            "{cone:?}: port to port (northbound to the east): {sep}"
        );
        assert!(
            min_range > 2.0 * usv_radius() + 20.0,
            "{cone:?}: {min_range}"
        );
    }
}

fn route_scenario(cyclic: bool, current: [f64; 2]) -> searoom_sim::Scenario {
    let b = Behaviour::Waypoints {
        waypoints: vec![[-1800.0, 0.0], [-1800.0, 200.0], [-2000.0, 200.0]],
        speed: Some(3.0),
        lookahead: None,
        cyclic,
    };
    let mut sc = scenario(vec![target([-2000.0, 0.0], EAST, 3.0, b)], vec![]);
    sc.disturbances.current = CurrentConfig {
        velocity: current,
        variation: CurrentVariation::Constant,
    };
    sc
}

#[test]
fn los_follower_reaches_its_waypoints_in_order() {
    for current in [[0.0, 0.0], [0.3, -0.4]] {
        let sc = route_scenario(false, current);
        let mut w = World::new(&sc, 1).unwrap();
        let wps: Vec<Vec2> = w.traffic().route(0).to_vec();
        let mut best = [f64::INFINITY; 3];
        run(&mut w, 400, |w| {
            let p = w.targets()[0].state.position;
            let next = w.traffic().agents()[0].next_waypoint().unwrap_or(3);
            for (i, wp) in wps.iter().enumerate() {
                // Only count a waypoint while it is the one being steered for (or just passed).
                if i + 1 >= next {
                    best[i] = best[i].min((p - wp).norm());
                }
            }
        });
        for (i, d) in best.iter().enumerate() {
            assert!(
                *d < 8.5,
                "current {current:?}: waypoint {i} missed by {d} m"
            );
        }
        assert!(w.traffic().agents()[0].route_done());
    }
    // A cyclic route starts again.
    let mut w = World::new(&route_scenario(true, [0.0, 0.0]), 1).unwrap();
    let mut seq = vec![0];
    run(&mut w, 800, |w| {
        let n = w.traffic().agents()[0].next_waypoint().unwrap();
        if *seq.last().unwrap() != n {
            seq.push(n);
        }
    });
    assert!(seq.len() >= 5 && seq[..5] == [0, 1, 2, 0, 1], "{seq:?}");
}

#[test]
fn anchored_target_stays_put() {
    let mut sc = scenario(
        vec![target([-500.0, 500.0], EAST, 2.0, Behaviour::Anchored)],
        vec![],
    );
    sc.disturbances.current.velocity = [0.5, 0.2];
    let mut w = World::new(&sc, 1).unwrap();
    run(&mut w, 100, |w| {
        let t = &w.targets()[0];
        assert_eq!(t.state.position, Vec2::new(-500.0, 500.0));
        assert_eq!((t.state.speed, t.velocity), (0.0, Vec2::zeros()));
    });
    // Own ship drifts with the current.
    let want = Vec2::new(50.0, 320.0);
    assert!((w.own().state.position - want).norm() < 1e-8);
}

#[test]
fn wrong_way_target_turns_to_port() {
    let b = Behaviour::NonCompliant {
        mode: NonCompliance::WrongWay,
    };
    let sc = scenario(vec![target([-300.0, 300.0], EAST, 3.0, b)], vec![]);
    let mut w = World::new(&sc, 1).unwrap();
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for _ in 0..60 {
        if w.step(HOLD_NORTH).collided() {
            break;
        }
        let off = wrap_pi(w.targets()[0].state.heading - EAST);
        (lo, hi) = (lo.min(off), hi.max(off));
    }
    assert!(hi > deg(20.0), "turns to port: {}", hi.to_degrees());
    assert!(lo > -deg(0.5), "never to starboard: {}", lo.to_degrees());
}

#[test]
fn ignoring_target_holds_course_into_a_collision_named_by_id() {
    let b = Behaviour::NonCompliant {
        mode: NonCompliance::Ignore,
    };
    let mut t = target([-300.0, 300.0], EAST, 3.0, b);
    t.ship.id = Some(42);
    let sc = scenario(vec![t], vec![]);
    let mut w = World::new(&sc, 1).unwrap();
    let mut hit = None;
    for k in 1..=150 {
        let ev = w.step(HOLD_NORTH);
        if let Some(c) = ev.collisions().first() {
            hit = Some((k, c.other));
            break;
        }
        assert!(w.targets()[0].state.heading.abs() < 1e-12);
    }
    let (k, other) = hit.expect("they collide");
    assert_eq!(other, OtherBody::Target { index: 0, id: 42 });
    assert!((95..=100).contains(&k), "at step {k}");
}

/// The first step `k` at which `start - speed * k` falls below `threshold`.
fn first_below(start: f64, speed: f64, threshold: f64) -> u64 {
    ((start - threshold) / speed).floor() as u64 + 1
}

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

fn busy_scenario() -> searoom_sim::Scenario {
    let mut targets = Vec::new();
    for i in 0..12 {
        let a = i as f64 * 0.52;
        let pos = [600.0 * a.cos(), 400.0 + 600.0 * a.sin()];
        let heading = a + std::f64::consts::PI + 0.1 * (i % 3) as f64;
        let b = match i % 6 {
            0 => Behaviour::ConstantVelocity,
            1 => colreg(),
            2 => Behaviour::Colreg {
                cone: AvoidanceCone::Ivo,
                horizon: Some(120.0),
                waypoints: vec![[0.0, 400.0], [300.0, 900.0]],
            },
            3 => Behaviour::Waypoints {
                waypoints: vec![[0.0, 400.0], [-300.0, 0.0]],
                speed: None,
                lookahead: None,
                cyclic: true,
            },
            4 => Behaviour::NonCompliant {
                mode: NonCompliance::WrongWay,
            },
            _ => Behaviour::Anchored,
        };
        targets.push(target(pos, heading, 2.0 + 0.1 * i as f64, b));
    }
    let obstacles = vec![
        StaticObstacle::Disc {
            center: [100.0, 200.0],
            radius: 6.0,
        },
        StaticObstacle::Polygon {
            vertices: vec![[-200.0, 600.0], [-150.0, 600.0], [-150.0, 650.0]],
        },
    ];
    let mut sc = scenario(targets, obstacles);
    sc.disturbances.current = CurrentConfig {
        velocity: [0.2, -0.1],
        variation: CurrentVariation::OrnsteinUhlenbeck {
            sigma: 0.05,
            time_constant: 100.0,
        },
    };
    sc.disturbances.wind = WindConfig {
        velocity: [3.0, 1.0],
        gust_sigma: 1.0,
        ..Default::default()
    };
    sc.sensor = SensorConfig::rough();
    sc
}

#[test]
fn pair_cpa_matches_the_geometry_of_the_true_states() {
    let sc = busy_scenario();
    let mut w = World::new(&sc, 3).unwrap();
    for _ in 0..150 {
        w.step(HOLD_NORTH);
        let own = w.own();
        let v_own = unit(own.state.heading) * own.state.speed + w.drift();
        assert_eq!(w.events().pairs().len(), w.targets().len());
        for (i, (t, pr)) in w.targets().iter().zip(w.events().pairs()).enumerate() {
            let v_t = if w.traffic().is_anchored(i) {
                Vec2::zeros()
            } else {
                unit(t.state.heading) * t.state.speed + w.target_drift_now()
            };
            let p = t.state.position - own.state.position;
            let want = cpa(p, v_own - v_t).unwrap();
            assert!((pr.tcpa - want.tcpa).abs() <= 1e-9 * (1.0 + want.tcpa.abs()));
            assert!((pr.dcpa - want.dcpa).abs() <= 1e-9 * (1.0 + want.dcpa));
            assert!((pr.range - p.norm()).abs() <= 1e-9 * p.norm());
            assert_eq!(pr.encounter, w.trackers()[i].role());
            assert_eq!((pr.index, pr.id), (i, t.id));
            // The bearing and sector worked out on demand are those of the full assessment.
            let pose = |s: &searoom_sim::world::Ship| Pose {
                position: s.state.position,
                heading: s.state.heading,
                velocity: s.velocity,
            };
            let a = assess(&pose(own), &pose(t), w.colreg());
            assert_eq!(w.bearing_deg(i), a.bearing_deg);
            assert_eq!(w.course_difference_deg(i), a.course_difference_deg);
            assert_eq!(w.sector(i), a.sector);
        }
    }
}

fn history(seed: u64) -> Vec<u64> {
    let sc = busy_scenario();
    let mut w = World::new(&sc, seed).unwrap();
    let mut out = Vec::new();
    for k in 0..200 {
        let cmd = Command {
            speed: 2.5 + (k % 7) as f64 * 0.1,
            heading: NORTH + 0.3 * ((k / 20) as f64).sin(),
        };
        let ev = w.step(cmd);
        out.push(ev.collisions().len() as u64);
        out.push(ev.near_misses().len() as u64);
        out.push(ev.traffic_collisions().len() as u64);
        for p in ev.pairs() {
            out.extend([p.tcpa.to_bits(), p.dcpa.to_bits(), p.encounter as u64]);
        }
        for s in w.ships() {
            let st = s.state;
            out.extend([
                st.position.x.to_bits(),
                st.position.y.to_bits(),
                st.heading.to_bits(),
                st.speed.to_bits(),
                st.yaw_rate.to_bits(),
            ]);
        }
        for c in w.contacts() {
            out.extend([
                c.index as u64,
                c.position.x.to_bits(),
                c.velocity.y.to_bits(),
            ]);
        }
    }
    out
}

#[test]
fn same_seed_same_history_bit_for_bit_and_seeds_differ_under_noise() {
    let a = history(11);
    assert_eq!(a, history(11));
    assert_ne!(a, history(12));
}

#[test]
fn velocity_commands_reach_what_the_vcs_admits() {
    let mut sc = scenario(vec![], vec![]);
    sc.disturbances.current.velocity = [0.4, -0.3];
    let mut w = World::new(&sc, 1).unwrap();
    for k in 0..20 {
        let vcs = w.own_vcs().unwrap();
        let target = vcs.sample(0.3 + 0.03 * k as f64, 0.9 - 0.04 * k as f64);
        w.step_velocity(target);
        let own = w.own();
        let v = unit(own.state.heading) * own.state.speed + sc_current(&sc);
        assert!((v - target).norm() < 1e-8, "step {k}: {v:?} vs {target:?}");
    }
}

fn sc_current(sc: &searoom_sim::Scenario) -> Vec2 {
    let c = sc.disturbances.current.velocity;
    Vec2::new(c[0], c[1])
}

proptest! {
    #[test]
    fn grid_neighbours_match_brute_force(
        pts in prop::collection::vec((-500.0f64..500.0, -500.0f64..500.0), 0..120),
        cell in 1.0f64..300.0,
        center in (-600.0f64..600.0, -600.0f64..600.0),
        radius in 0.0f64..400.0,
    ) {
        let pts: Vec<Vec2> = pts.into_iter().map(|(x, y)| Vec2::new(x, y)).collect();
        let mut grid = HashGrid::new(pts.len(), cell);
        grid.rebuild(&pts);
        let c = Vec2::new(center.0, center.1);
        let mut got = Vec::new();
        grid.within(&pts, c, radius, &mut got);
        let want: Vec<usize> =
            (0..pts.len()).filter(|&i| (pts[i] - c).norm() <= radius).collect();
        prop_assert_eq!(got, want);
        let mut count = vec![0u32; pts.len()];
        grid.for_each_candidate(c, radius, |i| count[i] += 1);
        prop_assert!(count.iter().all(|&n| n <= 1), "a point reported twice");
    }
}

#[test]
fn constant_velocity_target_moves_as_the_dynamics_say() {
    let mut sc = scenario(
        vec![target(
            [-800.0, 200.0],
            0.3,
            2.5,
            Behaviour::ConstantVelocity,
        )],
        vec![],
    );
    sc.disturbances.current.velocity = [0.2, -0.3];
    let mut w = World::new(&sc, 1).unwrap();
    let preset = VesselPreset::usv();
    let mut s = w.targets()[0].state;
    let drift = Vec2::new(0.2, -0.3);
    for _ in 0..50 {
        w.step(HOLD_NORTH);
        s = searoom_sim::advance(&preset, &s, &Command::hold(&s), 1.0, drift).unwrap();
        let t = w.targets()[0].state;
        assert!((t.position - s.position).norm() < 1e-9);
        // `advance` rounds the held heading by an ulp or two; the closed form keeps it.
        assert!((t.heading - s.heading).abs() < 1e-12 && (t.speed - s.speed).abs() < 1e-12);
    }
}

#[test]
fn colreg_target_keeps_clear_of_a_buoy_on_its_course_and_resumes() {
    let buoy = StaticObstacle::Disc {
        center: [-1700.0, 0.0],
        radius: 5.0,
    };
    let sc = scenario(
        vec![target([-2000.0, 0.0], EAST, 3.0, colreg())],
        vec![buoy],
    );
    let mut w = World::new(&sc, 1).unwrap();
    let mut min_gap = f64::INFINITY;
    run(&mut w, 250, |w| {
        assert!(w.events().traffic_collisions().is_empty());
        let p = w.targets()[0].state.position;
        min_gap = min_gap.min((p - Vec2::new(-1700.0, 0.0)).norm() - 5.0);
    });
    assert!(min_gap > usv_radius(), "cleared the buoy by {min_gap} m");
    let end = wrap_pi(w.targets()[0].state.heading - EAST);
    assert!(
        end.abs() < deg(1.0),
        "back on its heading: {}",
        end.to_degrees()
    );
}

#[test]
fn colreg_target_gives_way_to_another_target() {
    // Far from own ship: A (colreg, northbound) has B (constant velocity, westbound) on its
    // starboard bow, so A gives way and passes astern of B.
    let sc = scenario(
        vec![
            target([-3000.0, 0.0], NORTH, 3.0, colreg()),
            target([-2700.0, 300.0], WEST, 3.0, Behaviour::ConstantVelocity),
        ],
        vec![],
    );
    let mut w = World::new(&sc, 1).unwrap();
    let mut lo = 0.0f64;
    let mut crossing = None;
    run(&mut w, 300, |w| {
        assert!(w.events().traffic_collisions().is_empty());
        let (a, b) = (&w.targets()[0].state, &w.targets()[1].state);
        lo = lo.min(wrap_pi(a.heading - NORTH));
        // When A crosses B's track (y = 300), B must already be past (west of A).
        if crossing.is_none() && a.position.y >= 300.0 {
            crossing = Some(b.position.x - a.position.x);
        }
    });
    assert!(
        lo < -deg(20.0),
        "A turned to starboard: {}",
        lo.to_degrees()
    );
    let behind = crossing.expect("A crosses B's track");
    assert!(behind < -50.0, "A passed astern of B: {behind}");
}

#[test]
fn overtaking_target_keeps_out_of_the_way() {
    // A faster colreg target comes up from astern of own ship (same course).
    let sc = scenario(vec![target([0.0, -300.0], NORTH, 5.0, colreg())], vec![]);
    let mut w = World::new(&sc, 1).unwrap();
    let mut min_range = f64::INFINITY;
    let mut abeam = None;
    let mut step = 0;
    run(&mut w, 400, |w| {
        step += 1;
        assert!(!w.events().collided());
        if step == 1 {
            let e = w.traffic().agents()[0].engagements();
            assert_eq!(e[0].tracker.role(), Encounter::Overtaking);
            assert_eq!(w.events().pairs()[0].encounter, Encounter::Overtaken);
        }
        min_range = min_range.min(w.events().pairs()[0].range);
        let (t, o) = (w.targets()[0].state.position, w.own().state.position);
        if abeam.is_none() && t.y >= o.y {
            abeam = Some(t.x - o.x);
        }
    });
    assert!(
        min_range > 2.0 * usv_radius() + 50.0,
        "min range {min_range}"
    );
    let side = abeam.expect("the target overtakes");
    assert!(
        side > 50.0,
        "passes clear, on own ship's starboard side: {side}"
    );
}

#[test]
fn targets_drift_with_the_current_unless_configured_not_to() {
    let mut sc = scenario(
        vec![target(
            [-800.0, 200.0],
            EAST,
            2.0,
            Behaviour::ConstantVelocity,
        )],
        vec![],
    );
    sc.disturbances.current.velocity = [0.0, 0.5];
    for drift in [true, false] {
        let config = searoom_sim::WorldConfig {
            targets_drift: drift,
            ..Default::default()
        };
        let mut w = World::with_config(&sc, 1, config).unwrap();
        run(&mut w, 10, |_| {});
        let want = Vec2::new(-780.0, if drift { 205.0 } else { 200.0 });
        let t = &w.targets()[0];
        assert!(
            (t.state.position - want).norm() < 1e-9,
            "{drift}: {:?}",
            t.state.position
        );
        assert_eq!(
            w.target_drift_now(),
            Vec2::new(0.0, if drift { 0.5 } else { 0.0 })
        );
    }
}

#[test]
fn every_family_builds_a_world_that_steps() {
    use searoom_sim::scenario::families::{FAMILIES, FamilyParams, ROUGH_SUFFIX, generate_by_name};
    let params = FamilyParams::default();
    for name in FAMILIES {
        for variant in [name.to_string(), format!("{name}{ROUGH_SUFFIX}")] {
            for seed in 0..4 {
                let sc = generate_by_name(&variant, seed, &params).unwrap();
                let mut w = World::new(&sc, seed).unwrap_or_else(|e| panic!("{variant}: {e}"));
                let hold = Command::hold(&w.own().state);
                let n = w.targets().len();
                for _ in 0..100 {
                    let ev = w.step(hold);
                    assert_eq!(ev.pairs().len(), n);
                    if ev.terminated() {
                        break;
                    }
                }
                for s in w.ships() {
                    let p = s.state.position;
                    assert!(p.x.is_finite() && p.y.is_finite() && s.state.heading.is_finite());
                }
            }
        }
    }
}

#[test]
fn trafficgen_situations_build_worlds_that_step() {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/trafficgen/generated");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let sc = searoom_sim::load_scenario_file(&path).unwrap();
        let mut w = World::new(&sc, 1).unwrap_or_else(|e| panic!("{path:?}: {e}"));
        assert_eq!(w.events().pairs().len(), sc.targets.len());
        let hold = Command::hold(&w.own().state);
        for _ in 0..50 {
            w.step(hold);
        }
        for s in w.ships() {
            assert!(s.state.position.x.is_finite() && s.state.speed.is_finite());
        }
        n += 1;
    }
    assert!(n >= 6, "fixtures found: {n}");
}

#[test]
fn own_vcs_is_that_of_the_present_state_after_every_step() {
    // The reachable set is kept between steps; it must follow the state it was built from.
    let mut sc = scenario(vec![], vec![]);
    sc.disturbances.current = CurrentConfig {
        velocity: [0.3, -0.2],
        variation: CurrentVariation::OrnsteinUhlenbeck {
            sigma: 0.05,
            time_constant: 20.0,
        },
    };
    let mut world = World::new(&sc, 5).unwrap();
    for k in 0..40 {
        let own = world.own().clone();
        let fresh = searoom_sim::vcs(&own.preset, &own.state, world.dt(), world.drift()).unwrap();
        let mut plain = world.clone();
        assert_eq!(world.own_vcs().unwrap(), fresh, "step {k}");
        assert_eq!(world.own_vcs_kept().unwrap(), fresh, "step {k}");
        assert_eq!(world.own_vcs().unwrap(), fresh, "step {k}");
        let turn = if k % 7 < 3 { 0.6 } else { -0.4 };
        let speed = 1.0 + (k % 5) as f64;
        let command = Command {
            speed,
            heading: own.state.heading + turn,
        };
        // The kept reachable set drives the same dynamics as one built afresh.
        world.step(command);
        plain.step(command);
        assert_eq!(world.own().state, plain.own().state, "step {k}");
    }
}
