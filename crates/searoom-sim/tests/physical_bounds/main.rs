//! Physical ranges of the configuration (`searoom_sim::bounds`): each bound accepted at the
//! bound and rejected beyond it with the field's path and the range in the message, and steps
//! over random scenarios anywhere inside the ranges never failing and never emitting a
//! non-finite reward, observation or info value.

use proptest::prelude::*;
use searoom_sim::{
    Action, Env, EnvConfig, EnvError, FamilyParams, Scenario, Shield, ShieldConfig,
    generate_by_name,
};
use serde_json::{Value, json};

mod extremes;
mod scenario;

fn head_on() -> Value {
    serde_json::to_value(generate_by_name("head_on", 3, &FamilyParams::default()).unwrap()).unwrap()
}

fn calm_wind(field: &str, value: f64) -> Value {
    let mut w = json!({"velocity": [0.0, 0.0], "leeway": 0.03, "gust_sigma": 0.0,
                       "gust_time_constant": 10.0});
    match field {
        "velocity" => w["velocity"][1] = json!(value),
        f => w[f] = json!(value),
    }
    w
}

/// Sets `value` at the JSON pointer `at` (creating the objects on the way) and parses.
fn with(at: &str, value: Value) -> Result<Scenario, searoom_sim::ScenarioError> {
    let mut s = head_on();
    let mut node = &mut s;
    let keys: Vec<&str> = at.trim_start_matches('/').split('/').collect();
    for (i, k) in keys.iter().enumerate() {
        let last = i + 1 == keys.len();
        node = match k.parse::<usize>() {
            Ok(n) => &mut node[n],
            Err(_) => {
                if node.get(*k).is_none() || node[*k].is_null() {
                    node[*k] = if last { Value::Null } else { json!({}) };
                }
                &mut node[*k]
            }
        };
    }
    *node = value;
    Scenario::from_json_str(&s.to_string())
}
