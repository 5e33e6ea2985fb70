//! The observation: length, padding, mask and danger order.

use super::*;

#[test]
fn observation_has_its_length_padding_and_mask() {
    let sc = scenario(
        vec![
            target([100.0, 400.0], WEST, 2.0, cv()),
            target([-200.0, 100.0], EAST, 2.0, cv()),
            // Beyond the sensing range: not observed.
            target([0.0, 3000.0], SOUTH, 2.0, cv()),
        ],
        vec![],
    );
    let cfg = EnvConfig {
        k_obstacles: 4,
        ..EnvConfig::default()
    };
    let (mut env, mut obs) = make(&sc, cfg, Unshielded);
    assert_eq!(obs.len(), observation_len(4));
    assert_eq!(obs.len(), OWN_FEATURES + 4 * SLOT_FEATURES);
    assert_eq!(feature_names(4).len(), obs.len());
    for _ in 0..3 {
        let mask = feature("mask");
        assert_eq!(slot(&obs, 0)[mask], 1.0);
        assert_eq!(slot(&obs, 1)[mask], 1.0);
        assert!(slot(&obs, 2).iter().all(|&x| x == 0.0));
        assert!(slot(&obs, 3).iter().all(|&x| x == 0.0));
        assert!(
            obs.iter()
                .all(|x| x.is_finite() && (-1.0..=1.0).contains(x))
        );
        env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    }
    // Own features: at 3 m/s of 5, goal dead ahead.
    let (mut env, obs) = make(&sc, EnvConfig::default(), Unshielded);
    assert_eq!(env.sensing_range(), 1000.0, "the USV scale's release range");
    assert!((obs[0] - 0.6).abs() < 1e-6, "own_speed {}", obs[0]);
    assert!(obs[2].abs() < 1e-6 && (obs[3] - 1.0).abs() < 1e-6);
    assert!((obs[4] - 1.0).abs() < 1e-6, "goal distance starts at 1");
    let mut short = vec![0.0; 5];
    assert!(matches!(
        env.reset(&sc, 0, &mut short),
        Err(EnvError::ObservationLength { .. })
    ));
}

#[test]
fn most_dangerous_obstacle_comes_first() {
    // A: near but passing wide and opening; B: far but dead on a collision course; a buoy off
    // the track, nearer than B.
    let sc = scenario(
        vec![
            target([120.0, 60.0], EAST, 3.0, cv()),
            target([0.0, 800.0], SOUTH, 3.0, cv()),
        ],
        vec![StaticObstacle::Disc {
            center: [-150.0, 300.0],
            radius: 5.0,
        }],
    );
    let (_env, obs) = continuous(&sc);
    let (rx, ry, st) = (feature("rel_x"), feature("rel_y"), feature("is_static"));
    let first = slot(&obs, 0);
    assert!(
        (first[rx] - 0.8).abs() < 1e-6 && first[ry].abs() < 1e-6,
        "collision course first: {first:?}"
    );
    assert_eq!(first[feature("in_vo")], 1.0);
    assert_eq!(first[feature("head_on")], 1.0);
    // Then the rest by gap: the opening ship at 134 m, then the buoy at 335 m.
    let second = slot(&obs, 1);
    assert!((second[ry] - -0.12).abs() < 1e-6, "{second:?}");
    assert_eq!(second[st], 0.0);
    assert_eq!(second[feature("in_vo")], 0.0);
    let third = slot(&obs, 2);
    assert_eq!(third[st], 1.0);
    assert!((third[ry] - 0.15).abs() < 1e-6 && (third[rx] - 0.3).abs() < 1e-6);
}
