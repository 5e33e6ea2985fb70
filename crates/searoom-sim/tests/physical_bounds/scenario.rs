//! Every scenario, shield and environment bound holds at the bound and names the field beyond.

use super::*;

/// `(pointer, value at the bound, value beyond it, field path, text of the range)`.
fn scenario_bounds() -> Vec<(&'static str, Value, Value, &'static str, &'static str)> {
    let usv = serde_json::to_value(searoom_sim::VesselPreset::usv()).unwrap();
    let custom = |field: &str, x: f64| {
        let mut p = usv.clone();
        p[field] = json!(x);
        p
    };
    vec![
        (
            "/disturbances/current",
            json!({"velocity": [100.0, -100.0]}),
            json!({"velocity": [1e200, 0.0]}),
            "disturbances.current.velocity[0]",
            "100 m/s",
        ),
        (
            "/disturbances/current",
            json!({"velocity": [0.0, 0.0],
                "variation": {"kind": "sinusoid", "amplitude": [100.0, 0.0], "period": 1e6}}),
            json!({"velocity": [0.0, 0.0],
                "variation": {"kind": "sinusoid", "amplitude": [0.0, 0.0], "period": 1e7}}),
            "disturbances.current.variation.period",
            "[1e-3, 1e6] s",
        ),
        (
            "/disturbances/current",
            json!({"velocity": [0.0, 0.0],
                "variation": {"kind": "ornstein_uhlenbeck", "sigma": 100.0,
                              "time_constant": 1.0}}),
            json!({"velocity": [0.0, 0.0],
                "variation": {"kind": "ornstein_uhlenbeck", "sigma": 1e300,
                              "time_constant": 1.0}}),
            "disturbances.current.variation.sigma",
            "100 m/s",
        ),
        (
            "/disturbances/wind",
            calm_wind("velocity", -150.0),
            calm_wind("velocity", 1e200),
            "disturbances.wind.velocity[1]",
            "150 m/s",
        ),
        (
            "/disturbances/wind",
            calm_wind("gust_sigma", 150.0),
            calm_wind("gust_sigma", 1e300),
            "disturbances.wind.gust_sigma",
            "150 m/s",
        ),
        (
            "/disturbances/wind",
            calm_wind("leeway", 1.0),
            calm_wind("leeway", 1.5),
            "disturbances.wind.leeway",
            "[0, 1]",
        ),
        (
            "/disturbances/wind",
            calm_wind("gust_time_constant", 1e6),
            calm_wind("gust_time_constant", 1e300),
            "disturbances.wind.gust_time_constant",
            "[1e-3, 1e6] s",
        ),
        (
            "/sensor/velocity_sigma",
            json!(100.0),
            json!(1e200),
            "sensor.velocity_sigma",
            "100 m/s",
        ),
        (
            "/sensor/position_sigma",
            json!(1e4),
            json!(1e5),
            "sensor.position_sigma",
            "1e4 m",
        ),
        (
            "/sensor/range",
            json!(1e8),
            json!(1e9),
            "sensor.range",
            "1e8 m",
        ),
        ("/time_limit", json!(1e6), json!(1e7), "time_limit", "1e6 s"),
        ("/dt", json!(1e-3), json!(1e-4), "dt", "[1e-3, 3600] s"),
        (
            "/own_ship/ship/heading",
            json!(-1e3),
            json!(1e4),
            "own_ship.ship.heading",
            "1e3 rad",
        ),
        (
            "/colreg/t_max",
            json!(1e6),
            json!(1e-4),
            "colreg.t_max",
            "[1e-3, 1e6] s",
        ),
        (
            "/colreg/release_range",
            json!(1e8),
            json!(1e9),
            "colreg.release_range",
            "1e8 m",
        ),
        (
            "/colreg/release_time",
            json!(1e6),
            json!(1e7),
            "colreg.release_time",
            "1e6 s",
        ),
        (
            "/own_ship/ship/custom",
            custom("speed_max", 100.0),
            custom("speed_max", 1e200),
            "own_ship.ship.custom.speed_max",
            "[0.01, 100] m/s",
        ),
        (
            "/own_ship/ship/custom",
            custom("accel_max", 100.0),
            custom("accel_max", 1e3),
            "own_ship.ship.custom.accel_max",
            "100 m/s^2",
        ),
        (
            "/own_ship/ship/custom",
            custom("nomoto_t", 1e6),
            custom("nomoto_t", 1e300),
            "own_ship.ship.custom.nomoto_t",
            "[1e-3, 1e6] s",
        ),
        (
            "/own_ship/ship/custom",
            custom("substep", 1.2),
            custom("substep", 1e4),
            "own_ship.ship.custom.substep",
            "[1e-3, 3600] s",
        ),
        // Sub-steps longer than the yaw lag would make the integration diverge.
        (
            "/own_ship/ship/custom",
            custom("substep", 1.2),
            custom("substep", 1.3),
            "own_ship.ship.custom.substep",
            "nomoto_t",
        ),
        // A phase or a decay divides by these: a subnormal one gave NaN.
        (
            "/disturbances/current",
            json!({"velocity": [0.0, 0.0],
                "variation": {"kind": "sinusoid", "amplitude": [1.0, 0.0], "period": 1e-3}}),
            json!({"velocity": [0.0, 0.0],
                "variation": {"kind": "sinusoid", "amplitude": [1.0, 0.0], "period": 5e-324}}),
            "disturbances.current.variation.period",
            "[1e-3, 1e6] s",
        ),
        (
            "/disturbances/wind",
            calm_wind("gust_time_constant", 1e-3),
            calm_wind("gust_time_constant", 1e-300),
            "disturbances.wind.gust_time_constant",
            "[1e-3, 1e6] s",
        ),
        (
            "/own_ship/ship/custom",
            custom("nomoto_t", 0.05),
            custom("nomoto_t", 5e-324),
            "own_ship.ship.custom.nomoto_t",
            "[1e-3, 1e6] s",
        ),
        (
            "/targets/0/behaviour",
            json!({"kind": "waypoints", "waypoints": [[0.0, 0.0]], "speed": 100.0,
                "lookahead": 1e8}),
            json!({"kind": "waypoints", "waypoints": [[0.0, 0.0]], "speed": 1e200}),
            "targets[0].behaviour.speed",
            "100 m/s",
        ),
        (
            "/targets/0/behaviour",
            json!({"kind": "colreg", "horizon": 1e6}),
            json!({"kind": "colreg", "horizon": 1e300}),
            "targets[0].behaviour.horizon",
            "1e6 s",
        ),
    ]
}

#[test]
fn every_scenario_bound_holds_at_the_bound_and_names_the_field_beyond_it() {
    for (at, ok, bad, field, range) in scenario_bounds() {
        let custom = at.ends_with("/custom");
        let set = |v: Value| {
            if custom {
                let mut s = head_on();
                s["own_ship"]["ship"]["preset"] = json!("custom");
                s["own_ship"]["ship"]["custom"] = v;
                Scenario::from_json_str(&s.to_string())
            } else {
                with(at, v)
            }
        };
        if let Err(e) = set(ok.clone()) {
            panic!("{at} = {ok} is at the bound and must be accepted: {e}");
        }
        let e = set(bad.clone()).expect_err(at);
        assert_eq!(e.path, field, "{at} = {bad}: {e}");
        assert!(
            e.reason.contains(range),
            "{field}: {:?} does not state {range}",
            e.reason
        );
    }
}

#[test]
fn counts_of_ships_obstacles_and_chain_discs_are_bounded() {
    // The start check is quadratic in the ships: a million targets would hang it.
    let mut s = head_on();
    let t = s["targets"][0].clone();
    let far = |i: usize| {
        let mut t = t.clone();
        t["ship"]["id"] = json!(i + 10);
        t["ship"]["position"] = json!([(i % 100) as f64 * 50.0 + 5000.0, (i / 100) as f64 * 50.0]);
        t
    };
    s["targets"] = Value::Array((0..1024).map(far).collect());
    Scenario::from_json_str(&s.to_string()).unwrap();
    s["targets"] = Value::Array((0..1025).map(far).collect());
    let e = Scenario::from_json_str(&s.to_string()).unwrap_err();
    assert_eq!(e.path, "targets", "{e}");
    assert!(e.reason.contains("1024"), "{e}");
    // Chains within their own bound each, beyond it together.
    let chain = json!({"kind": "disc_chain", "points": [[-9e6, 9e6], [9e6, 9e6]], "radius": 200.0});
    let mut s = head_on();
    s["obstacles"] = json!([chain.clone()]);
    Scenario::from_json_str(&s.to_string()).unwrap();
    s["obstacles"] = json!([chain.clone(), chain]);
    let e = Scenario::from_json_str(&s.to_string()).unwrap_err();
    assert_eq!(e.path, "obstacles", "{e}");
    assert!(e.reason.contains("100000"), "{e}");
}

#[test]
fn a_goal_within_the_goal_radius_of_the_start_is_rejected() {
    let s = head_on();
    let start = s["own_ship"]["ship"]["position"].clone();
    let e = with("/own_ship/goal", start).unwrap_err();
    assert_eq!(e.path, "own_ship.goal");
    assert!(e.reason.contains("goal_radius"), "{}", e.reason);
    // Just beyond the radius is a goal.
    let p = s["own_ship"]["ship"]["position"]
        .as_array()
        .unwrap()
        .clone();
    let r = s["own_ship"]["goal_radius"].as_f64().unwrap();
    let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    with("/own_ship/goal", json!([x + r * 1.01, y])).unwrap();
    let e = with("/own_ship/goal", json!([x + r * 0.99, y])).unwrap_err();
    assert_eq!(e.path, "own_ship.goal");
}

#[test]
fn shield_and_env_bounds_name_the_field_and_the_range() {
    let shield = |j: Value| -> Result<Shield, String> {
        let c: ShieldConfig = serde_json::from_value(j).unwrap();
        Shield::new(c).map_err(|e| e.to_string())
    };
    for (ok, bad, field, range) in [
        (
            json!({"action_period": 3600.0}),
            json!({"action_period": 1e200}),
            "shield.action_period",
            "3600 s",
        ),
        (
            json!({"horizon": 1e6}),
            json!({"horizon": 1e7}),
            "shield.horizon",
            "1e6 s",
        ),
        (
            json!({"horizon": 1e-3}),
            json!({"horizon": -1.0}),
            "shield.horizon",
            "1e6 s",
        ),
        (
            json!({"obstacle_accel_max": 100.0}),
            json!({"obstacle_accel_max": 1e300}),
            "shield.obstacle_accel_max",
            "100 m/s^2",
        ),
        (
            json!({"range": 1e8}),
            json!({"range": 1e9}),
            "shield.range",
            "1e8 m",
        ),
        (
            json!({"adaptive_k_df": 1e6}),
            json!({"adaptive_k_df": 1e7}),
            "shield.adaptive_k_df",
            "1e6",
        ),
        (
            json!({"rule17": {"tcpa": 1e6}}),
            json!({"rule17": {"tcpa": 1e300}}),
            "shield.rule17.tcpa",
            "1e6 s",
        ),
    ] {
        shield(ok).unwrap();
        let e = shield(bad).map(|_| ()).unwrap_err();
        assert!(e.contains(field) && e.contains(range), "{e}");
    }
    // An untruncated horizon is meaningful (JSON has no infinity; Rust callers give it).
    let untruncated = ShieldConfig {
        horizon: f64::INFINITY,
        ..ShieldConfig::default()
    };
    Shield::new(untruncated).unwrap();
    let env = |j: Value| -> Result<(), String> {
        let c: EnvConfig = serde_json::from_value(j).unwrap();
        c.validate().map_err(|e| e.to_string())
    };
    for (ok, bad, field, range) in [
        (
            json!({"sensing_range": 1.0}),
            json!({"sensing_range": 1e-300}),
            "sensing_range",
            "[1, 1e8] m",
        ),
        (
            json!({"rewards": {"goal": 1e6}}),
            json!({"rewards": {"goal": 1e300}}),
            "rewards.goal",
            "1e6",
        ),
        (
            json!({"colreg_rewards": {"clear_turn_deg": 1e-3}}),
            json!({"colreg_rewards": {"clear_turn_deg": 1e-300}}),
            "colreg_rewards.clear_turn_deg",
            "[1e-3, 360] degrees",
        ),
        (
            json!({"colreg_rewards": {"keep_speed_fraction": 1e-3}}),
            json!({"colreg_rewards": {"keep_speed_fraction": 5e-324}}),
            "colreg_rewards.keep_speed_fraction",
            "[1e-3, 1e6]",
        ),
    ] {
        env(ok).unwrap();
        let e = env(bad).unwrap_err();
        assert!(e.contains(field) && e.contains(range), "{e}");
    }
}
