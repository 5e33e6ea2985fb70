//! Mutated scenarios: every outcome is a named error or a scenario that steps finitely.

use super::*;

/// The outcome of reading untrusted text: accepted scenarios are valid and round-trip,
/// rejections carry a reason.
fn check_outcome(result: Result<Scenario, ScenarioError>) {
    match result {
        Ok(s) => {
            s.validate().unwrap();
            assert_eq!(Scenario::from_json_str(&s.to_json_string()).unwrap(), s);
            assert_eq!(
                Scenario::from_toml_str(&s.to_toml_string().unwrap()).unwrap(),
                s
            );
            steps_finitely(&s);
        }
        Err(e) => {
            assert!(!e.reason.is_empty());
            let _ = e.to_string();
        }
    }
}

/// An accepted scenario is within the physical ranges: a few shielded steps succeed and emit
/// finite values (a world may still refuse it, with an error).
fn steps_finitely(s: &Scenario) {
    use searoom_sim::{Action, Env, EnvConfig, Shield, ShieldConfig};
    let shield = Shield::new(ShieldConfig::default()).unwrap();
    let mut env = Env::new(EnvConfig::default(), shield).unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    if env.reset(s, 1, &mut obs).is_err() {
        return;
    }
    for k in 0..4 {
        let a = Action::Continuous([0.5, if k % 2 == 0 { 1.0 } else { -1.0 }]);
        let out = env.step(a, &mut obs).unwrap();
        assert!(
            out.reward.is_finite() && out.events.goal_distance.is_finite(),
            "{out:?}"
        );
        assert!(obs.iter().all(|x| x.is_finite()), "{obs:?}");
        if out.terminated || out.truncated {
            break;
        }
    }
}

const KEYS: &[&str] = &[
    "name",
    "family",
    "seed",
    "own_ship",
    "ship",
    "goal",
    "goal_radius",
    "targets",
    "behaviour",
    "kind",
    "obstacles",
    "disturbances",
    "sensor",
    "colreg",
    "time_limit",
    "dt",
    "bounds",
    "min",
    "max",
    "preset",
    "position",
    "heading",
    "speed",
    "length",
    "beam",
    "id",
    "radius",
    "center",
    "points",
    "vertices",
    "waypoints",
    "custom",
    "current",
    "wind",
    "velocity",
    "variation",
];

const WORDS: &[&str] = &[
    "usv",
    "large_ship",
    "custom",
    "constant_velocity",
    "waypoints",
    "colreg",
    "non_compliant",
    "anchored",
    "disc",
    "disc_chain",
    "polygon",
    "ignore",
    "wrong_way",
    "hivo",
    "sinusoid",
    "constant",
    "",
    "18446744073709551615",
];

fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        any::<i64>().prop_map(Value::from),
        any::<u64>().prop_map(Value::from),
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(Value::from),
        (-1e4..1e4f64).prop_map(Value::from),
        prop::sample::select(WORDS).prop_map(Value::from),
        "[a-z_]{0,12}".prop_map(Value::from),
    ]
}

fn any_json() -> impl Strategy<Value = Value> {
    leaf().prop_recursive(6, 96, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..8).prop_map(Value::Array),
            prop::collection::vec((prop::sample::select(KEYS), inner), 0..8).prop_map(|kv| {
                Value::Object(kv.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
            }),
        ]
    })
}

/// Every node's JSON pointer.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| pointers(x, format!("{at}/{i}"), out)),
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| pointers(x, format!("{at}/{k}"), out)),
        _ => {}
    }
    out.push(at);
}

const SPECIAL: &[f64] = &[
    0.0,
    -0.0,
    -1.0,
    1.0,
    1e-300,
    5e-324,
    1e300,
    -1e300,
    1.7976931348623157e308,
    9.99e6,
    1.0001e7,
    -1e7,
    1e5,
    100_000.000_1,
];

fn mutate(v: &mut Value, pick: usize, op: u8, new: Value, key: &str, special: f64) {
    let mut all = Vec::new();
    pointers(v, String::new(), &mut all);
    let at = all[pick % all.len()].clone();
    let (parent, last) = match at.rfind('/') {
        Some(i) => (at[..i].to_string(), at[i + 1..].to_string()),
        None => (String::new(), String::new()),
    };
    match op % 6 {
        0 => *v.pointer_mut(&at).unwrap() = new,
        1 => *v.pointer_mut(&at).unwrap() = Value::from(special),
        2 => match v.pointer_mut(&parent) {
            Some(Value::Object(m)) => {
                m.remove(&last);
            }
            Some(Value::Array(a)) if !a.is_empty() => {
                a.remove(last.parse::<usize>().unwrap_or(0).min(a.len() - 1));
            }
            _ => {}
        },
        3 => {
            if let Some(Value::Object(m)) = v.pointer_mut(&at) {
                m.insert(key.to_string(), new);
            }
        }
        4 => {
            if let Some(Value::Array(a)) = v.pointer_mut(&parent)
                && let Some(x) = a.first().cloned()
            {
                a.push(x);
            }
        }
        _ => {
            if let Some(Value::Number(n)) = v.pointer_mut(&at).map(|x| x.clone()) {
                let x = n.as_f64().unwrap_or(0.0);
                *v.pointer_mut(&at).unwrap() = Value::from(-x);
            }
        }
    }
}

const TOML_BYTES: &[u8] = b"[]{}=\"',.0123456789-+_naife \n#ex";

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        check_outcome(Scenario::from_json_str(&text));
        check_outcome(Scenario::from_toml_str(&text));
    }

    #[test]
    fn arbitrary_json_never_panics(v in any_json()) {
        check_outcome(Scenario::from_json_str(&v.to_string()));
        if let Ok(toml) = toml::to_string(&v) {
            check_outcome(Scenario::from_toml_str(&toml));
        }
    }

    #[test]
    fn mutated_scenarios_never_panic(
        family in 0..Family::ALL.len(),
        seed in any::<u64>(),
        edits in prop::collection::vec(
            (any::<usize>(), any::<u8>(), leaf(), prop::sample::select(KEYS), prop::sample::select(SPECIAL)),
            1..5,
        ),
    ) {
        let s = generate(Family::ALL[family], seed, &params(seed % 2 == 0, (seed % 3) as u8, false, 3)).unwrap();
        let mut v = serde_json::to_value(&s).unwrap();
        for (pick, op, new, key, special) in edits {
            mutate(&mut v, pick, op, new, key, special);
        }
        check_outcome(Scenario::from_json_str(&v.to_string()));
        if let Ok(toml) = toml::to_string(&v) {
            check_outcome(Scenario::from_toml_str(&toml));
        }
    }

    #[test]
    fn mutated_toml_text_never_panics(
        family in 0..Family::ALL.len(),
        seed in any::<u64>(),
        edits in prop::collection::vec((any::<usize>(), 0..3u8, prop::sample::select(TOML_BYTES)), 1..8),
    ) {
        let s = generate(Family::ALL[family], seed, &params(true, 2, false, 2)).unwrap();
        let mut text = s.to_toml_string().unwrap().into_bytes();
        for (at, op, b) in edits {
            let i = at % (text.len() + 1);
            match op {
                0 => text.insert(i, b),
                1 if i < text.len() => { text.remove(i); }
                _ if i < text.len() => text[i] = b,
                _ => {}
            }
        }
        check_outcome(Scenario::from_toml_str(&String::from_utf8_lossy(&text)));
    }
}
