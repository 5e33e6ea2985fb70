//! Mutated situations import or fail by name, never panic.

use super::*;

// ---------------------------------------------------------------- property tests

/// What an accepted situation always satisfies.
fn check_invariants(s: &TrafficSituation) -> Result<(), TestCaseError> {
    let ships: Vec<&ImportedShip> = std::iter::once(&s.own_ship)
        .chain(&s.target_ships)
        .collect();
    for sh in &ships {
        prop_assert!(sh.length_m > 0.0 && sh.beam_m > 0.0 && sh.length_m.is_finite());
        prop_assert!(sh.speed_mps >= 0.0 && sh.speed_mps.is_finite());
        prop_assert!(sh.heading_rad > -PI && sh.heading_rad <= PI);
        prop_assert!(sh.course_rad > -PI && sh.course_rad <= PI);
        prop_assert!(!sh.waypoints.is_empty());
        prop_assert_eq!(sh.leg_speeds_mps.len(), sh.waypoints.len() - 1);
        prop_assert!(sh.leg_speeds_mps.iter().all(|v| v.is_finite() && *v >= 0.0));
        prop_assert!(
            sh.waypoints
                .iter()
                .chain([&sh.position])
                .all(|p| p.norm() <= MAX_EXTENT_M)
        );
    }
    prop_assert_eq!(s.own_ship.position, Vec2::zeros());
    for (j, b) in ships.iter().enumerate() {
        for a in &ships[..j] {
            if a.init_delay_s == 0.0 && b.init_delay_s == 0.0 {
                let gap = (b.position - a.position).norm() - a.hull_radius_m() - b.hull_radius_m();
                prop_assert!(gap >= -1e-9, "overlap accepted: {}", gap);
            }
        }
    }
    Ok(())
}

fn check_result(r: &Result<TrafficSituation, ImportError>) -> Result<(), TestCaseError> {
    match r {
        Ok(s) => check_invariants(s),
        Err(e) => {
            let text = e.to_string();
            prop_assert!(!text.is_empty());
            if let ImportError::Invalid { field, reason } = e {
                prop_assert!(!reason.is_empty());
                let head = if field.is_empty() {
                    "document"
                } else {
                    field.as_str()
                };
                prop_assert!(text.starts_with(head), "{}", text);
            }
            Ok(())
        }
    }
}

fn arb_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(Value::from),
        any::<f64>()
            .prop_map(|x| serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)),
        prop_oneof![
            Just(-1.0),
            Just(0.0),
            Just(1e308),
            Just(90.000001),
            Just(360.5)
        ]
        .prop_map(Value::from),
        "[a-zA-Z]{0,8}".prop_map(Value::String),
    ];
    let keys = prop_oneof![
        Just("ownShip".to_owned()),
        Just("targetShips".to_owned()),
        Just("static".to_owned()),
        Just("initial".to_owned()),
        Just("waypoints".to_owned()),
        Just("position".to_owned()),
        Just("lat".to_owned()),
        Just("lon".to_owned()),
        Just("leg".to_owned()),
        Just("sog".to_owned()),
        Just("id".to_owned()),
        Just("dimensions".to_owned()),
        Just("length".to_owned()),
        Just("width".to_owned()),
        "[a-z]{1,6}",
    ];
    leaf.prop_recursive(6, 96, 8, move |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map(keys.clone(), inner, 0..6)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

/// Every node's JSON pointer.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| pointers(x, format!("{at}/{k}"), out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| pointers(x, format!("{at}/{i}"), out)),
        _ => {}
    }
    out.push(at);
}

#[derive(Debug, Clone)]
enum Mutation {
    Replace(Value),
    Delete,
    AddKey(String, Value),
    Scale(f64),
}

fn arb_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        arb_json().prop_map(Mutation::Replace),
        Just(Mutation::Delete),
        ("[a-zA-Z]{1,8}", arb_json()).prop_map(|(k, v)| Mutation::AddKey(k, v)),
        prop_oneof![Just(-1.0), Just(0.0), Just(1e-9), Just(1e6), Just(1.0001)]
            .prop_map(Mutation::Scale),
    ]
}

fn mutate(doc: &mut Value, target: &str, m: Mutation) {
    let (parent, last) = target.rsplit_once('/').unwrap_or(("", ""));
    match m {
        Mutation::Replace(v) => {
            if let Some(x) = doc.pointer_mut(target) {
                *x = v;
            }
        }
        Mutation::Scale(k) => {
            if let Some(x) = doc.pointer_mut(target) {
                if let Some(n) = x.as_f64().and_then(|n| serde_json::Number::from_f64(n * k)) {
                    *x = Value::Number(n);
                }
            }
        }
        Mutation::Delete => match doc.pointer_mut(parent) {
            Some(Value::Object(m)) => {
                m.remove(last);
            }
            Some(Value::Array(a)) => {
                if let Ok(i) = last.parse::<usize>() {
                    if i < a.len() {
                        a.remove(i);
                    }
                }
            }
            _ => {}
        },
        Mutation::AddKey(k, v) => {
            if let Some(Value::Object(m)) = doc.pointer_mut(target) {
                m.insert(k, v);
            }
        }
    }
}

const TEXT_SPLICES: &[&str] = &[
    "NaN",
    "-Infinity",
    "1e999",
    "-0",
    "null",
    "\"",
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "\\u0000",
    "\u{feff}",
    "\"ownShip\":{}",
    "99999999999999999999999",
];

proptest! {
    #![proptest_config(ProptestConfig::default())]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        check_result(&TrafficSituation::from_slice(&bytes))?;
    }

    #[test]
    fn arbitrary_json_never_panics(v in arb_json(), wrap in any::<bool>()) {
        let v = if wrap { json!({"ownShip": v}) } else { v };
        check_result(&TrafficSituation::from_value(&v))?;
        check_result(&TrafficSituation::from_json_str(&v.to_string()))?;
    }

    #[test]
    fn mutated_situations_never_panic(
        which in 0..3usize,
        edits in prop::collection::vec((any::<prop::sample::Index>(), arb_mutation()), 1..4),
    ) {
        let mut doc: Value = serde_json::from_str([HEAD_ON, MULTI, LEGACY][which]).unwrap();
        for (ix, m) in edits {
            let mut ps = Vec::new();
            pointers(&doc, String::new(), &mut ps);
            let at = ps[ix.index(ps.len())].clone();
            mutate(&mut doc, &at, m);
        }
        check_result(&TrafficSituation::from_value(&doc))?;
    }

    #[test]
    fn spliced_text_never_panics(
        which in 0..3usize,
        edits in prop::collection::vec((any::<prop::sample::Index>(), 0..TEXT_SPLICES.len(), 0..8usize), 1..4),
    ) {
        let mut text = [HEAD_ON, MULTI, LEGACY][which].to_owned();
        for (ix, splice, cut) in edits {
            let mut at = ix.index(text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            let mut end = (at + cut).min(text.len());
            while !text.is_char_boundary(end) {
                end += 1;
            }
            text.replace_range(at..end, TEXT_SPLICES[splice]);
        }
        check_result(&TrafficSituation::from_json_str(&text))?;
    }
}
