//! Scenarios at the extremes of every range step finitely.

use super::*;

// ------------------------------------------------------------------ random scenarios in range

/// A value in `[0, max]`: 0, the bound, or log-uniform over twelve decades below it.
fn upto(max: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        2 => Just(max),
        6 => (-12.0..0.0f64).prop_map(move |e| max * 10f64.powf(e)),
    ]
}

fn signed_upto(max: f64) -> impl Strategy<Value = f64> {
    (upto(max), any::<bool>()).prop_map(|(x, neg)| if neg { -x } else { x })
}

/// A value in `(0, max]` above `min`.
fn within(min: f64, max: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(min),
        1 => Just(max),
        4 => (min.log10()..max.log10()).prop_map(|e| 10f64.powf(e)),
    ]
}

#[derive(Debug, Clone)]
struct Extremes {
    family: &'static str,
    current: [f64; 2],
    variation: u8,
    amplitude: f64,
    period: f64,
    wind: [f64; 2],
    leeway: f64,
    gust_sigma: f64,
    gust_tau: f64,
    position_sigma: f64,
    velocity_sigma: f64,
    dropout: f64,
    range: f64,
    dt: f64,
    action_period: f64,
    horizon: f64,
    accel: f64,
    inflation: u8,
    seed: u64,
    /// Own ship's custom preset, when drawn: speed_max, accel, decel, surge lag, K, T,
    /// rudder, yaw-rate fraction, sub-step fraction.
    preset: Option<[f64; 9]>,
}

fn preset() -> impl Strategy<Value = Option<[f64; 9]>> {
    let p = (
        within(0.01, 100.0),
        within(1e-3, 100.0),
        within(1e-3, 100.0),
        within(1e-3, 1e6),
        within(1e-3, 10.0),
        within(1e-3, 1e6),
        within(1e-3, std::f64::consts::FRAC_PI_2),
        prop_oneof![Just(1.0), 0.001..1.0f64],
        prop_oneof![Just(1.0), 0.001..1.0f64],
    )
        .prop_map(|t| [t.0, t.1, t.2, t.3, t.4, t.5, t.6, t.7, t.8]);
    prop_oneof![1 => Just(None), 1 => p.prop_map(Some)]
}

fn extremes() -> impl Strategy<Value = Extremes> {
    (
        (
            prop::sample::select(vec![
                "head_on",
                "multi_ship",
                "harbour",
                "crossing_stand_on",
            ]),
            (signed_upto(100.0), signed_upto(100.0)),
            0u8..3,
            upto(100.0),
            within(1e-3, 1e6),
            (signed_upto(150.0), signed_upto(150.0)),
            prop_oneof![Just(0.0), Just(1.0), 0.0..1.0f64],
            upto(150.0),
            within(1e-3, 1e6),
        ),
        (
            upto(1e4),
            upto(100.0),
            prop_oneof![Just(0.0), Just(1.0), 0.0..1.0f64],
            within(1.0, 1e8),
            within(1e-3, 3600.0),
            within(1e-3, 3600.0),
            prop_oneof![Just(f64::INFINITY), within(1e-3, 1e6)],
            upto(100.0),
            0u8..3,
            any::<u64>(),
        ),
        preset(),
    )
        .prop_map(|(a, b, preset)| Extremes {
            family: a.0,
            current: [a.1.0, a.1.1],
            variation: a.2,
            amplitude: a.3,
            period: a.4,
            wind: [a.5.0, a.5.1],
            leeway: a.6,
            gust_sigma: a.7,
            gust_tau: a.8,
            position_sigma: b.0,
            velocity_sigma: b.1,
            dropout: b.2,
            range: b.3,
            dt: b.4,
            action_period: b.5,
            horizon: b.6,
            accel: b.7,
            inflation: b.8,
            seed: b.9,
            preset,
        })
}

fn scenario_of(x: &Extremes) -> Scenario {
    let params = FamilyParams {
        n_ships: 6,
        ..FamilyParams::default()
    };
    let mut s = serde_json::to_value(generate_by_name(x.family, x.seed, &params).unwrap()).unwrap();
    let variation = match x.variation {
        0 => json!({"kind": "constant"}),
        1 => json!({"kind": "sinusoid", "amplitude": [x.amplitude, -x.amplitude],
                    "period": x.period}),
        _ => json!({"kind": "ornstein_uhlenbeck", "sigma": x.amplitude,
                    "time_constant": x.period}),
    };
    s["disturbances"] = json!({
        "current": {"velocity": x.current, "variation": variation},
        "wind": {"velocity": x.wind, "leeway": x.leeway, "gust_sigma": x.gust_sigma,
                 "gust_time_constant": x.gust_tau},
    });
    s["sensor"] = json!({"range": x.range, "position_sigma": x.position_sigma,
                         "velocity_sigma": x.velocity_sigma, "dropout": x.dropout});
    s["dt"] = json!(x.dt);
    let limit = s["time_limit"].as_f64().unwrap().max(x.dt);
    s["time_limit"] = json!(limit);
    // No bounds: drift may carry own ship anywhere.
    s["bounds"] = Value::Null;
    if let Some([speed_max, accel, decel, surge, k, t, rudder, yaw, sub]) = x.preset {
        let substep = (sub * t.min(surge))
            .max(x.dt / 1e5 * (1.0 + 1e-9))
            .min(3600.0);
        if substep >= 1e-3 && substep <= t.min(surge) {
            let yaw_rate_max = (yaw * k * rudder).min(10.0);
            let ship = &mut s["own_ship"]["ship"];
            ship["preset"] = json!("custom");
            ship["custom"] = json!({
                "length": 4.0, "beam": 1.6, "speed_min": 0.0, "speed_max": speed_max,
                "accel_max": accel, "decel_max": decel, "surge_time_constant": surge,
                "nomoto_k": k, "nomoto_t": t, "rudder_max": rudder,
                "yaw_rate_max": yaw_rate_max, "substep": substep,
            });
            let speed = ship["speed"].as_f64().unwrap().min(speed_max);
            ship["speed"] = json!(speed);
        }
    }
    Scenario::from_json_str(&s.to_string()).unwrap()
}

fn check_finite(out: &searoom_sim::StepOutcome, obs: &[f32]) -> Result<(), TestCaseError> {
    prop_assert!(out.reward.is_finite(), "reward {}", out.reward);
    for t in out
        .terms
        .as_array()
        .into_iter()
        .chain(out.raw_terms.as_array())
    {
        prop_assert!(t.is_finite(), "term {t} in {:?}", out.raw_terms);
    }
    prop_assert!(obs.iter().all(|x| x.is_finite()), "observation {obs:?}");
    let e = &out.events;
    prop_assert!(e.goal_distance.is_finite() && e.time.is_finite(), "{e:?}");
    // +inf is the documented "none" of these; never NaN or -inf.
    for x in [
        e.min_clearance,
        e.min_dcpa,
        out.filter.min_ttc_before,
        out.filter.min_ttc_after,
    ] {
        prop_assert!(x.is_finite() || x == f64::INFINITY, "{x} in {out:?}");
    }
    let f = &out.filter;
    for x in [
        f.commanded.x,
        f.commanded.y,
        f.executed.x,
        f.executed.y,
        f.correction,
    ] {
        prop_assert!(x.is_finite(), "{f:?}");
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("SEAROOM_PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(48),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Anywhere inside the physical ranges a step succeeds and every value it emits is finite.
    #[test]
    fn steps_stay_finite_anywhere_in_the_accepted_ranges(x in extremes(), actions in prop::collection::vec((-1.0..=1.0f64, -1.0..=1.0f64), 30)) {
        let sc = scenario_of(&x);
        let shield = ShieldConfig {
            action_period: x.action_period,
            horizon: x.horizon,
            obstacle_accel_max: x.accel,
            inflation: [
                searoom_sim::Inflation::None,
                searoom_sim::Inflation::DSafe,
                searoom_sim::Inflation::Adaptive,
            ][x.inflation as usize],
            ..ShieldConfig::default()
        };
        let mut env = Env::new(EnvConfig::default(), Shield::new(shield).unwrap()).unwrap();
        let mut obs = vec![0.0; env.observation_len()];
        env.reset(&sc, x.seed, &mut obs).unwrap();
        prop_assert!(obs.iter().all(|v| v.is_finite()));
        for (a, b) in actions {
            let out = env.step(Action::Continuous([a, b]), &mut obs);
            let out = match out {
                Ok(o) => o,
                Err(e) => return Err(TestCaseError::fail(format!("step failed: {e} in {x:?}"))),
            };
            check_finite(&out, &obs)?;
            if out.terminated || out.truncated {
                prop_assert!(matches!(
                    env.step(Action::Continuous([0.0, 0.0]), &mut obs),
                    Err(EnvError::EpisodeOver)
                ));
                break;
            }
        }
    }
}

#[test]
fn a_release_range_too_small_for_the_observation_scale_is_named() {
    // The default sensing range is the scenario's release range: below 1 m it cannot be the
    // observation's distance scale.
    let sc = with("/colreg/release_range", json!(0.5)).unwrap();
    let mut env = Env::new(
        EnvConfig::default(),
        Shield::new(ShieldConfig::default()).unwrap(),
    )
    .unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    let e = env.reset(&sc, 1, &mut obs).unwrap_err().to_string();
    assert!(
        e.contains("sensing_range") && e.contains("release_range"),
        "{e}"
    );
    let config = EnvConfig {
        sensing_range: Some(1.0),
        ..EnvConfig::default()
    };
    let mut env = Env::new(config, Shield::new(ShieldConfig::default()).unwrap()).unwrap();
    env.reset(&sc, 1, &mut obs).unwrap();
    let out = env.step(Action::Continuous([0.0, 0.0]), &mut obs).unwrap();
    assert!(out.reward.is_finite() && obs.iter().all(|x| x.is_finite()));
}
