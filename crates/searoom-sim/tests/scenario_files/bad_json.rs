//! Bad JSON scenarios and text, named by field.

use super::*;

type Mutation = fn(&mut Value);

/// Each bad file: what is changed, the field path reported and a fragment of the reason.
const JSON_TABLE: &[(&str, Mutation, &str, &str)] = &[
    (
        "unknown root field",
        |v| v["colour"] = json!(1),
        "colour",
        "unknown field `colour`",
    ),
    (
        "unknown nested field",
        |v| v["targets"][0]["ship"]["colour"] = json!(1),
        "targets[0].ship.colour",
        "unknown field",
    ),
    (
        "unknown obstacle field",
        |v| v["obstacles"][6]["height"] = json!(1),
        "obstacles[6]",
        "unknown field `height`",
    ),
    (
        "missing root field",
        |v| {
            v.as_object_mut().unwrap().remove("time_limit");
        },
        "time_limit",
        "required field missing",
    ),
    (
        "missing nested field",
        |v| {
            v["own_ship"]["ship"]
                .as_object_mut()
                .unwrap()
                .remove("heading");
        },
        "own_ship.ship.heading",
        "required field missing",
    ),
    (
        "missing obstacle field",
        |v| {
            v["obstacles"][6].as_object_mut().unwrap().remove("radius");
        },
        "obstacles[6].radius",
        "required field missing",
    ),
    (
        "negative length",
        |v| v["targets"][1]["ship"]["length"] = json!(-3.0),
        "targets[1].ship.length",
        "> 0",
    ),
    (
        "zero beam",
        |v| v["targets"][1]["ship"]["beam"] = json!(0.0),
        "targets[1].ship.beam",
        "> 0",
    ),
    (
        "huge length",
        |v| v["targets"][0]["ship"]["length"] = json!(1e6),
        "targets[0].ship.length",
        "at most 1e5",
    ),
    (
        "negative radius",
        |v| v["obstacles"][6]["radius"] = json!(-1.0),
        "obstacles[6].radius",
        "> 0",
    ),
    (
        "zero goal radius",
        |v| v["own_ship"]["goal_radius"] = json!(0.0),
        "own_ship.goal_radius",
        "> 0",
    ),
    (
        "negative time limit",
        |v| v["time_limit"] = json!(-5.0),
        "time_limit",
        "> 0",
    ),
    (
        "dt over the time limit",
        |v| {
            v["dt"] = json!(60.0);
            v["time_limit"] = json!(30.0);
        },
        "dt",
        "must not exceed time_limit",
    ),
    (
        "dt beyond an hour",
        |v| v["dt"] = json!(1e9),
        "dt",
        "must be in [1e-3, 3600] s",
    ),
    (
        "unknown preset",
        |v| v["own_ship"]["ship"]["preset"] = json!("dinghy"),
        "own_ship.ship.preset",
        "unknown preset \"dinghy\"",
    ),
    (
        "custom preset missing",
        |v| v["own_ship"]["ship"]["preset"] = json!("custom"),
        "own_ship.ship.custom",
        "required",
    ),
    (
        "custom preset with a named one",
        |v| {
            v["own_ship"]["ship"]["custom"] =
                serde_json::to_value(searoom_sim::VesselPreset::usv()).unwrap()
        },
        "own_ship.ship.custom",
        "only allowed",
    ),
    (
        "bad custom preset",
        |v| {
            let mut p = serde_json::to_value(searoom_sim::VesselPreset::usv()).unwrap();
            p["beam"] = json!(-1.0);
            v["own_ship"]["ship"]["preset"] = json!("custom");
            v["own_ship"]["ship"]["custom"] = p;
        },
        "own_ship.ship.custom.beam",
        "> 0",
    ),
    (
        "too fast",
        |v| v["own_ship"]["ship"]["speed"] = json!(9.0),
        "own_ship.ship.speed",
        "speed_max",
    ),
    (
        "negative speed",
        |v| v["targets"][0]["ship"]["speed"] = json!(-1.0),
        "targets[0].ship.speed",
        ">= 0",
    ),
    (
        "wrong type",
        |v| v["own_ship"]["ship"]["heading"] = json!("north"),
        "own_ship.ship.heading",
        "invalid type: string \"north\", expected f64",
    ),
    (
        "wrong container",
        |v| v["targets"] = json!({}),
        "targets",
        "invalid type: map, expected a sequence",
    ),
    (
        "short position",
        |v| v["own_ship"]["goal"] = json!([1.0]),
        "own_ship.goal",
        "invalid length 1",
    ),
    (
        "unknown behaviour",
        |v| v["targets"][0]["behaviour"] = json!({"kind": "drifting"}),
        "targets[0].behaviour.kind",
        "unknown variant `drifting`",
    ),
    (
        "no waypoints",
        |v| v["targets"][0]["behaviour"] = json!({"kind": "waypoints", "waypoints": []}),
        "targets[0].behaviour.waypoints",
        "at least 1",
    ),
    (
        "negative route speed",
        |v| {
            v["targets"][0]["behaviour"] =
                json!({"kind": "waypoints", "waypoints": [[0.0, 1.0]], "speed": -2.0})
        },
        "targets[0].behaviour.speed",
        "> 0",
    ),
    (
        "unknown non-compliance",
        |v| v["targets"][0]["behaviour"] = json!({"kind": "non_compliant", "mode": "drunk"}),
        "targets[0].behaviour",
        "unknown variant `drunk`",
    ),
    (
        "far waypoint",
        |v| v["targets"][0]["behaviour"] = json!({"kind": "colreg", "waypoints": [[0.0, 1e8]]}),
        "targets[0].behaviour.waypoints[0]",
        "within 1e7",
    ),
    (
        "target on own ship",
        |v| v["targets"][0]["ship"]["position"] = v["own_ship"]["ship"]["position"].clone(),
        "targets[0].ship.position",
        "starts in collision with own_ship",
    ),
    (
        "targets on each other",
        |v| v["targets"][1]["ship"]["position"] = v["targets"][0]["ship"]["position"].clone(),
        "targets[1].ship.position",
        "starts in collision with targets[0]",
    ),
    (
        "own ship on a buoy",
        |v| v["own_ship"]["ship"]["position"] = v["obstacles"][6]["center"].clone(),
        "own_ship.ship.position",
        "starts in collision with obstacles[6]",
    ),
    (
        "target on a buoy",
        |v| v["targets"][2]["ship"]["position"] = v["obstacles"][6]["center"].clone(),
        "targets[2].ship.position",
        "starts in collision with obstacles[6]",
    ),
    (
        "goal on a buoy",
        |v| v["own_ship"]["goal"] = v["obstacles"][6]["center"].clone(),
        "own_ship.goal",
        "lies inside obstacles[6]",
    ),
    (
        "duplicate id",
        |v| v["targets"][1]["ship"]["id"] = v["targets"][0]["ship"]["id"].clone(),
        "targets[1].ship.id",
        "duplicate id",
    ),
    (
        "non-convex polygon",
        |v| v["obstacles"][4]["vertices"] = json!([[0, 0], [10, 0], [5, 1], [10, 10], [0, 10]]),
        "obstacles[4].vertices",
        "convex",
    ),
    (
        "star polygon",
        |v| {
            // A pentagram: every turn is to the left, but it winds twice.
            let star: Vec<[f64; 2]> = (0..5)
                .map(|i| {
                    let a = std::f64::consts::TAU * f64::from(i * 2 % 5) / 5.0;
                    [1e4 + 50.0 * a.cos(), 1e4 + 50.0 * a.sin()]
                })
                .collect();
            v["obstacles"][4]["vertices"] = json!(star);
        },
        "obstacles[4].vertices",
        "convex",
    ),
    (
        "clockwise polygon",
        |v| v["obstacles"][4]["vertices"] = json!([[0, 0], [0, 10], [10, 10], [10, 0]]),
        "obstacles[4].vertices",
        "counter-clockwise",
    ),
    (
        "two-vertex polygon",
        |v| v["obstacles"][4]["vertices"] = json!([[0, 0], [0, 10]]),
        "obstacles[4].vertices",
        "at least 3",
    ),
    (
        "empty disc chain",
        |v| v["obstacles"][0]["points"] = json!([]),
        "obstacles[0].points",
        "at least 1",
    ),
    (
        "disc chain of dust",
        |v| v["obstacles"][0]["radius"] = json!(1e-3),
        "obstacles[0].radius",
        "100000 discs",
    ),
    (
        "far own ship",
        |v| v["own_ship"]["ship"]["position"] = json!([1e300, 0.0]),
        "own_ship.ship.position",
        "within 1e7 m",
    ),
    (
        "far obstacle",
        |v| v["obstacles"][6]["center"] = json!([0.0, -2e7]),
        "obstacles[6].center",
        "within 1e7 m",
    ),
    (
        "own ship out of bounds",
        |v| v["bounds"] = json!({"min": [1e6, 1e6], "max": [2e6, 2e6]}),
        "own_ship.ship.position",
        "inside bounds",
    ),
    (
        "inverted bounds",
        |v| v["bounds"] = json!({"min": [10.0, 10.0], "max": [-10.0, 20.0]}),
        "bounds",
        "south-west",
    ),
    (
        "sensor dropout",
        |v| v["sensor"]["dropout"] = json!(2.0),
        "sensor.dropout",
        "[0, 1]",
    ),
    (
        "negative sensor range",
        |v| v["sensor"]["range"] = json!(-1.0),
        "sensor.range",
        "> 0",
    ),
    (
        "stern sector",
        |v| v["colreg"]["stern_sector_deg"] = json!(200.0),
        "colreg.stern_sector_deg",
        "between 90 and 180",
    ),
    (
        "negative d_min",
        |v| v["colreg"]["d_min"] = json!(-1.0),
        "colreg.d_min",
        ">= 0",
    ),
    (
        "negative leeway",
        |v| v["disturbances"]["wind"]["leeway"] = json!(-1.0),
        "disturbances.wind.leeway",
        "must be in [0, 1]",
    ),
    (
        "zero tidal period",
        |v| v["disturbances"]["current"]["variation"]["period"] = json!(0.0),
        "disturbances.current.variation.period",
        "must be in [1e-3, 1e6] s",
    ),
    (
        "own ship as an array",
        |v| {
            let ship = v["own_ship"]["ship"].clone();
            let goal = v["own_ship"]["goal"].clone();
            v["own_ship"] = json!([ship, goal, 10.0]);
        },
        "own_ship",
        "not an array",
    ),
    (
        "sensor as an empty array",
        |v| v["sensor"] = json!([]),
        "sensor",
        "not an array",
    ),
    (
        "target as an array",
        |v| {
            let ship = v["targets"][0]["ship"].clone();
            v["targets"][0] = json!([ship, {"kind": "anchored"}]);
        },
        "targets[0]",
        "must be an object",
    ),
    (
        "negative seed",
        |v| v["seed"] = json!(-3),
        "seed",
        "must be >= 0",
    ),
    (
        "seed not digits",
        |v| v["seed"] = json!("12a"),
        "seed",
        "decimal digits",
    ),
    (
        "seed too big",
        |v| v["seed"] = json!("99999999999999999999"),
        "seed",
        "below 2^64",
    ),
    (
        "fractional seed",
        |v| v["seed"] = json!(1.5),
        "seed",
        "invalid type: floating point",
    ),
];

#[test]
fn bad_json_scenarios_name_the_field_and_the_reason() {
    let base = rich_json();
    Scenario::from_json_str(&base.to_string()).unwrap();
    for (what, mutate, path, fragment) in JSON_TABLE {
        let mut v = base.clone();
        mutate(&mut v);
        expect_err(
            Scenario::from_json_str(&v.to_string()),
            what,
            path,
            fragment,
        );
        // The same document as TOML fails the same way (TOML has no nulls; none are used).
        if let Ok(toml) = toml::to_string(&v) {
            expect_err(Scenario::from_toml_str(&toml), what, path, fragment);
        }
    }
}

#[test]
fn bad_json_text_is_named() {
    let text = rich().to_json_string();
    let swap = |from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        text.replacen(from, to, 1)
    };
    let time_limit = format!("\"time_limit\": {:?}", rich().time_limit);
    let rows: Vec<(&str, String, &str, &str)> = vec![
        // JSON has no NaN or infinity: an overflowing exponent is the way to try one.
        (
            "huge exponent",
            swap(&time_limit, "\"time_limit\": 1e999"),
            "time_limit",
            "number out of range",
        ),
        (
            "negative huge exponent",
            swap("\"goal_radius\": 10.0", "\"goal_radius\": -1e999"),
            "own_ship.goal_radius",
            "number out of range",
        ),
        (
            "NaN literal",
            swap(&time_limit, "\"time_limit\": NaN"),
            "time_limit",
            "JSON: expected value",
        ),
        (
            "Infinity literal",
            swap("\"goal_radius\": 10.0", "\"goal_radius\": Infinity"),
            "own_ship.goal_radius",
            "JSON: expected value",
        ),
        (
            "duplicate key",
            text.replacen('{', "{\"name\": \"twice\",", 1),
            "name",
            "given twice",
        ),
        ("empty", String::new(), "", "JSON: EOF"),
        (
            "not an object",
            "[1, 2]".into(),
            "",
            "a scenario is an object",
        ),
        (
            "trailing text",
            format!("{text} {{}}"),
            "",
            "JSON: trailing characters",
        ),
    ];
    for (what, text, path, fragment) in rows {
        expect_err(Scenario::from_json_str(&text), what, path, fragment);
    }
    let cut = Scenario::from_json_str(&text[..text.len() / 2]).unwrap_err();
    assert!(cut.reason.starts_with("JSON: EOF while parsing"), "{cut}");
    // Deep nesting where serde must descend (a tagged enum buffers its content) hits
    // serde_json's recursion limit, not the stack.
    let deep = format!(
        "{{\"obstacles\": [{{\"kind\": \"disc\", \"center\": {}1{}}}]}}",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let e = Scenario::from_json_str(&deep).unwrap_err();
    assert!(e.reason.contains("recursion limit"), "{e}");
}
