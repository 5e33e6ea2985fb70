//! Scenario families: each encounter family classifies as its namesake at the start over
//! thousands of seeds, the Imazu data agree with their geometry, generation is deterministic
//! and the options leave the geometry alone.

use searoom_sim::angle::{relative_bearing, unit};
use searoom_sim::colreg::{Encounter, Pose, assess, classify};
use searoom_sim::scenario::families::{
    FAMILIES, Family, FamilyParams, IMAZU_CASES, MAX_SHIPS, MIXED_WEIGHTS, TargetBehaviour,
    generate, generate_by_name, imazu_encounter,
};
use searoom_sim::{Behaviour, Scenario, ShipSpec, StaticObstacle, Vec2};

fn pose(s: &ShipSpec) -> Pose {
    Pose {
        position: s.position(),
        heading: s.heading,
        velocity: unit(s.heading) * s.speed,
    }
}

fn params(preset: &str) -> FamilyParams {
    FamilyParams {
        own_preset: preset.into(),
        ..FamilyParams::default()
    }
}

const ENCOUNTERS: [Family; 5] = [
    Family::HeadOn,
    Family::CrossingGiveWay,
    Family::CrossingStandOn,
    Family::Overtaking,
    Family::Overtaken,
];

#[test]
fn encounter_families_classify_as_their_namesake() {
    for (preset, seeds) in [("usv", 2000u64), ("large_ship", 500)] {
        let p = params(preset);
        for family in ENCOUNTERS {
            let want = family.encounter().unwrap();
            for seed in 0..seeds {
                let s = generate(family, seed, &p).unwrap();
                assert_eq!(s.targets.len(), 1);
                assert_eq!(s.own_ship.ship.preset, preset);
                let (own, target) = (pose(&s.own_ship.ship), pose(&s.targets[0].ship));
                let a = assess(&own, &target, &s.colreg);
                assert_eq!(
                    a.encounter(),
                    want,
                    "{preset} {} seed {seed}: bearing {:.2}, course difference {:.2}, {:?}",
                    family.name(),
                    a.bearing_deg,
                    a.course_difference_deg,
                    a.cpa
                );
                // Clear of every sector boundary: a degree of yaw either way keeps the class.
                for yaw in [-1.0f64, 1.0] {
                    let turned = Pose {
                        heading: own.heading + yaw.to_radians(),
                        ..own
                    };
                    assert_eq!(classify(&turned, &target, &s.colreg), want, "{seed} {yaw}");
                }
                // The designed geometry: risk well inside the gate.
                assert!(a.cpa.dcpa <= 0.2 * s.colreg.d_min + 1e-6, "{:?}", a.cpa);
                assert!(a.cpa.tcpa > 0.0 && 4.0 * a.cpa.tcpa <= s.time_limit + 1e-6);
            }
        }
    }
}

#[test]
fn rough_and_behaviour_options_keep_the_geometry_and_the_class() {
    for family in ENCOUNTERS {
        for seed in 0..200 {
            let plain = generate(family, seed, &FamilyParams::default()).unwrap();
            let rough = generate_by_name(
                &format!("{}_rough", family.name()),
                seed,
                &FamilyParams::default(),
            )
            .unwrap();
            let colreg = generate(
                family,
                seed,
                &FamilyParams {
                    behaviour: TargetBehaviour::Colreg,
                    ..FamilyParams::default()
                },
            )
            .unwrap();
            assert_eq!(plain.own_ship, rough.own_ship);
            assert_eq!(plain.own_ship, colreg.own_ship);
            for (a, b) in plain.targets.iter().zip(&rough.targets) {
                assert_eq!(a, b);
            }
            for (a, b) in plain.targets.iter().zip(&colreg.targets) {
                assert_eq!(a.ship, b.ship);
                assert!(matches!(b.behaviour, Behaviour::Colreg { .. }));
            }
            assert!(rough.sensor.is_noisy() && rough.sensor.range.is_some());
            assert!(!plain.sensor.is_noisy());
            assert_ne!(rough.disturbances, plain.disturbances);
            assert_ne!(rough.disturbances.current.velocity, [0.0, 0.0]);
            assert_ne!(rough.disturbances.wind.velocity, [0.0, 0.0]);
            // Through the water the class is that of the canonical scenario.
            let want = family.encounter().unwrap();
            let (o, t) = (pose(&rough.own_ship.ship), pose(&rough.targets[0].ship));
            assert_eq!(classify(&o, &t, &rough.colreg), want);
        }
    }
}

#[test]
fn imazu_data_match_their_geometry() {
    for preset in ["usv", "large_ship"] {
        for case in 1..=22u8 {
            let p = FamilyParams {
                imazu_case: Some(case),
                ..params(preset)
            };
            let s = generate(Family::Imazu, 7, &p).unwrap();
            let data = IMAZU_CASES[usize::from(case - 1)];
            let n = match case {
                1..=4 => 1,
                5..=12 => 2,
                _ => 3,
            };
            assert_eq!(s.targets.len(), n, "case {case}");
            assert_eq!(data.len(), n);
            let own = pose(&s.own_ship.ship);
            // Own ship heads north.
            assert!((own.heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
            let mut tcpa = None;
            for (t, d) in s.targets.iter().zip(data) {
                let target = pose(&t.ship);
                let b = relative_bearing(own.position, own.heading, target.position).to_degrees();
                let diff = (b - d.bearing_deg).rem_euclid(360.0);
                assert!(
                    diff.min(360.0 - diff) < 1e-6,
                    "case {case}: bearing {b} vs {}",
                    d.bearing_deg
                );
                let course = searoom_sim::angle::enu_to_compass(t.ship.heading).to_degrees();
                let diff = (course - d.course_deg).rem_euclid(360.0);
                assert!(
                    diff.min(360.0 - diff) < 1e-6,
                    "case {case}: course {course}"
                );
                assert!((t.ship.speed - s.own_ship.ship.speed * d.speed_ratio).abs() < 1e-9);
                // Every ship reaches the common point at the same time.
                let a = assess(&own, &target, &s.colreg);
                assert!(a.cpa.dcpa < 1e-6, "case {case}: {:?}", a.cpa);
                let t0 = *tcpa.get_or_insert(a.cpa.tcpa);
                assert!((a.cpa.tcpa - t0).abs() < 1e-6);
                assert!(a.risk);
            }
            if let Some(want) = imazu_encounter(case) {
                let a = assess(&own, &pose(&s.targets[0].ship), &s.colreg);
                assert_eq!(a.encounter(), want, "{preset} case {case}");
            }
        }
    }
    // Cases 1-4 whatever the seed and options.
    for seed in 0..500 {
        for case in 1..=4u8 {
            let p = FamilyParams {
                imazu_case: Some(case),
                behaviour: TargetBehaviour::Mixed,
                rough: seed % 2 == 0,
                ..FamilyParams::default()
            };
            let s = generate(Family::Imazu, seed, &p).unwrap();
            let e = classify(
                &pose(&s.own_ship.ship),
                &pose(&s.targets[0].ship),
                &s.colreg,
            );
            assert_eq!(Some(e), imazu_encounter(case));
        }
    }
    // Without a case the seed draws one, and every case turns up.
    let mut seen = [false; 22];
    for seed in 0..400 {
        let s = generate(Family::Imazu, seed, &FamilyParams::default()).unwrap();
        let case: usize = s
            .name
            .split("case ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        seen[case - 1] = true;
    }
    assert!(seen.iter().all(|x| *x));
}

fn geometry(s: &Scenario) -> String {
    serde_json::to_string(&(&s.own_ship, &s.targets, &s.obstacles)).unwrap()
}

#[test]
fn same_seed_same_scenario_different_seeds_differ() {
    for name in FAMILIES {
        for preset in ["usv", "large_ship"] {
            let p = params(preset);
            let mut seen = std::collections::HashSet::new();
            for seed in [0, 1, 2, 3, 42, 1 << 40, u64::MAX] {
                let a = generate_by_name(name, seed, &p).unwrap();
                let b = generate_by_name(name, seed, &p).unwrap();
                assert_eq!(a, b, "{name} {seed}");
                assert_eq!(a.to_json_string(), b.to_json_string());
                assert_eq!(a.family.as_deref(), Some(*name));
                assert_eq!(a.seed, Some(seed));
                a.validate().unwrap();
                // Imazu with no case draws one; the same case twice has the same geometry.
                if *name != "imazu" {
                    assert!(
                        seen.insert(geometry(&a)),
                        "{name} seed {seed} repeats a geometry"
                    );
                }
            }
        }
    }
}

#[test]
fn every_family_validates_over_many_seeds() {
    for family in Family::ALL {
        for seed in 0..300 {
            let p = FamilyParams {
                behaviour: TargetBehaviour::Mixed,
                rough: seed % 3 == 0,
                ..FamilyParams::default()
            };
            let s = generate(family, seed, &p).unwrap();
            s.validate().unwrap();
            let own = s.own_ship.ship.position();
            assert!(s.bounds.unwrap().contains(own));
        }
    }
}

#[test]
fn multi_ship_places_n_ships_some_at_risk() {
    for n in [1usize, 8, 64, MAX_SHIPS] {
        let p = FamilyParams {
            n_ships: n,
            ..FamilyParams::default()
        };
        let s = generate(Family::MultiShip, 5, &p).unwrap();
        assert_eq!(s.targets.len(), n);
        let own = pose(&s.own_ship.ship);
        let risky = s
            .targets
            .iter()
            .filter(|t| classify(&own, &pose(&t.ship), &s.colreg) != Encounter::None)
            .count();
        if n >= 8 {
            // Crowds spread out in time by k = sqrt(n / 8), beyond the risk horizon for most of
            // them: about two in three of a 1/k share are at risk at the start.
            let spread = (n as f64 / 8.0).sqrt();
            let expected = 2.0 / 3.0 * n as f64 / spread;
            assert!(
                risky as f64 >= expected / 3.0 && risky < n,
                "{risky} of {n} at risk, about {expected:.0} expected"
            );
        }
    }
    assert_eq!(
        generate(Family::MultiShip, 5, &FamilyParams::default())
            .unwrap()
            .targets
            .len(),
        8
    );
}

#[test]
fn harbour_has_a_narrow_passage_structures_and_traffic() {
    for seed in 0..300 {
        for preset in ["usv", "large_ship"] {
            let s = generate(Family::Harbour, seed, &params(preset)).unwrap();
            let chains = s
                .obstacles
                .iter()
                .filter(|o| matches!(o, StaticObstacle::DiscChain { .. }))
                .count();
            let polygons = s
                .obstacles
                .iter()
                .filter(|o| matches!(o, StaticObstacle::Polygon { .. }))
                .count();
            let buoys = s
                .obstacles
                .iter()
                .filter(|o| matches!(o, StaticObstacle::Disc { .. }))
                .count();
            assert_eq!((chains, polygons), (4, 2));
            assert!((4..=7).contains(&buoys));
            assert_eq!(s.targets.len(), 4);
            assert_eq!(
                s.targets
                    .iter()
                    .filter(|t| t.behaviour == Behaviour::Anchored)
                    .count(),
                1
            );
            // The breakwater ends: the gap between them is the passage, a few ship beams wide.
            let ends: Vec<Vec2> = s.obstacles[..2]
                .iter()
                .map(|o| match o {
                    StaticObstacle::DiscChain { points, radius } => (points, *radius),
                    _ => unreachable!(),
                })
                .enumerate()
                .map(|(i, (p, _))| {
                    let q = if i == 0 { p[p.len() - 1] } else { p[0] };
                    Vec2::new(q[0], q[1])
                })
                .collect();
            let StaticObstacle::DiscChain { radius, .. } = &s.obstacles[0] else {
                unreachable!()
            };
            let width = (ends[1] - ends[0]).norm() - 2.0 * radius;
            let beam = if preset == "usv" { 1.6 } else { 25.0 };
            let k = if preset == "usv" { 1.0 } else { 37.5 };
            assert!(
                width >= 25.0 * k - 1e-6 && width <= 50.0 * k + 1e-6,
                "{width}"
            );
            assert!(width > 5.0 * beam);
            // The passage centre is clear by half its width.
            let centre = (ends[0] + ends[1]) * 0.5;
            for o in &s.obstacles {
                assert!(o.signed_distance(centre) >= 0.5 * width - 1e-6);
            }
            // Own ship heads for the passage; the goal lies beyond it.
            let own = s.own_ship.ship.position();
            let to_gap = centre - own;
            assert!((to_gap.y.atan2(to_gap.x) - s.own_ship.ship.heading).abs() < 1e-9);
            let goal = Vec2::new(s.own_ship.goal[0], s.own_ship.goal[1]);
            assert!((goal - own).norm() > (centre - own).norm());
        }
    }
}

#[test]
fn mixed_follows_its_weights() {
    let total: f64 = MIXED_WEIGHTS.iter().map(|(_, w)| w).sum();
    assert!((total - 1.0).abs() < 1e-12);
    let n = 4000;
    let mut counts = std::collections::HashMap::new();
    for seed in 0..n {
        let s = generate(Family::Mixed, seed, &FamilyParams::default()).unwrap();
        assert_eq!(s.family.as_deref(), Some("mixed"));
        let drawn = s
            .name
            .split(": ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .to_string();
        *counts.entry(drawn).or_insert(0usize) += 1;
    }
    for (family, w) in MIXED_WEIGHTS {
        let f = counts.get(family.name()).copied().unwrap_or(0) as f64 / n as f64;
        // Four standard errors at most.
        let se = (w * (1.0 - w) / n as f64).sqrt();
        assert!((f - w).abs() < 4.0 * se, "{}: {f} vs {w}", family.name());
    }
}

#[test]
fn mixed_behaviour_mixes() {
    let p = FamilyParams {
        behaviour: TargetBehaviour::Mixed,
        n_ships: 200,
        ..FamilyParams::default()
    };
    let s = generate(Family::MultiShip, 3, &p).unwrap();
    let count = |f: fn(&Behaviour) -> bool| s.targets.iter().filter(|t| f(&t.behaviour)).count();
    let cv = count(|b| *b == Behaviour::ConstantVelocity);
    let colreg = count(|b| matches!(b, Behaviour::Colreg { .. }));
    let non = count(|b| matches!(b, Behaviour::NonCompliant { .. }));
    assert_eq!(cv + colreg + non, 200);
    assert!((50..=110).contains(&cv) && (50..=110).contains(&colreg) && (20..=60).contains(&non));
}

#[test]
fn bad_names_and_params_are_named() {
    let e = generate_by_name("head-on", 1, &FamilyParams::default()).unwrap_err();
    assert_eq!(e.path, "family");
    for name in FAMILIES {
        assert!(e.reason.contains(name), "{e}");
    }
    assert!(e.reason.contains("_rough"));
    assert!(
        generate_by_name("mixed_rough", 1, &FamilyParams::default())
            .unwrap()
            .sensor
            .is_noisy()
    );
    assert!(generate_by_name("_rough", 1, &FamilyParams::default()).is_err());
    let cases: [(FamilyParams, &str, &str); 5] = [
        (
            FamilyParams {
                n_ships: 0,
                ..FamilyParams::default()
            },
            "params.n_ships",
            "1..=1024",
        ),
        (
            FamilyParams {
                n_ships: 1025,
                ..FamilyParams::default()
            },
            "params.n_ships",
            "found 1025",
        ),
        (
            FamilyParams {
                imazu_case: Some(0),
                ..FamilyParams::default()
            },
            "params.imazu_case",
            "1..=22",
        ),
        (
            FamilyParams {
                imazu_case: Some(23),
                ..FamilyParams::default()
            },
            "params.imazu_case",
            "23",
        ),
        (
            params("dinghy"),
            "params.own_preset",
            "unknown preset \"dinghy\"",
        ),
    ];
    for (p, path, reason) in cases {
        let e = generate(Family::HeadOn, 1, &p).unwrap_err();
        assert_eq!(e.path, path);
        assert!(e.reason.contains(reason), "{e}");
    }
    // Params are data too: closed, with defaults.
    let p: FamilyParams = serde_json::from_str(r#"{"n_ships": 3, "behaviour": "colreg"}"#).unwrap();
    assert_eq!(
        (p.n_ships, p.behaviour, p.own_preset.as_str()),
        (3, TargetBehaviour::Colreg, "usv")
    );
    assert!(serde_json::from_str::<FamilyParams>(r#"{"ships": 3}"#).is_err());
}

#[test]
fn rogue_behaviour_draws_a_seeded_moment_in_the_first_quarter() {
    let p = FamilyParams {
        behaviour: TargetBehaviour::Rogue,
        n_ships: 50,
        ..FamilyParams::default()
    };
    for family in [Family::HeadOn, Family::MultiShip, Family::Harbour] {
        for seed in 0..20 {
            let s = generate(family, seed, &p).unwrap();
            let plain = generate(
                family,
                seed,
                &FamilyParams {
                    n_ships: 50,
                    ..FamilyParams::default()
                },
            )
            .unwrap();
            let mut moments = Vec::new();
            for (t, base) in s.targets.iter().zip(&plain.targets) {
                assert_eq!(t.ship, base.ship, "the geometry is the seed's");
                match (&t.behaviour, &base.behaviour) {
                    (Behaviour::Rogue { turn_at }, Behaviour::ConstantVelocity) => {
                        let f = turn_at / s.time_limit;
                        assert!((0.05..=0.25).contains(&f), "{f}");
                        moments.push(*turn_at);
                    }
                    (a, b) => assert_eq!(a, b, "only moving targets turn rogue"),
                }
            }
            assert!(!moments.is_empty());
            assert_eq!(generate(family, seed, &p).unwrap(), s, "reproducible");
        }
    }
    // A moment out of its domain is named.
    let mut s = generate(Family::HeadOn, 1, &p).unwrap();
    s.targets[0].behaviour = Behaviour::Rogue { turn_at: -1.0 };
    let e = s.validate().unwrap_err();
    assert_eq!(e.path, "targets[0].behaviour.turn_at");
}
