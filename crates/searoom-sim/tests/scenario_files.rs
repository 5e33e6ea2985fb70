//! Scenario files: exact JSON and TOML round trips over generated scenarios, a table of bad
//! files each rejected at its field with its reason, the file entry point, and never-panic
//! properties over arbitrary bytes, arbitrary JSON and mutated valid files.
//!
//! The properties honour `PROPTEST_CASES`.

use proptest::prelude::*;
use searoom_sim::scenario::families::{Family, FamilyParams, TargetBehaviour, generate};
use searoom_sim::scenario::{MAX_FILE_BYTES, detect_format};
use searoom_sim::{FileFormat, Scenario, ScenarioError, load_scenario_file, save_scenario_file};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

fn params(rough: bool, behaviour: u8, large: bool, n_ships: usize) -> FamilyParams {
    FamilyParams {
        n_ships,
        imazu_case: None,
        rough,
        behaviour: [
            TargetBehaviour::ConstantVelocity,
            TargetBehaviour::Colreg,
            TargetBehaviour::Mixed,
        ][usize::from(behaviour % 3)],
        own_preset: if large { "large_ship" } else { "usv" }.into(),
    }
}

/// A scenario with every kind of obstacle, behaviours, disturbances and a sensor range:
/// obstacles 0-3 are disc chains, 4-5 polygons (4 the quay), 6 on buoys; target 3 is anchored.
fn rich() -> Scenario {
    generate(Family::Harbour, 11, &params(true, 2, false, 8)).unwrap()
}

fn rich_json() -> Value {
    serde_json::to_value(rich()).unwrap()
}

fn assert_round_trips(s: &Scenario) {
    let json = s.to_json_string();
    let back = Scenario::from_json_str(&json).unwrap();
    assert_eq!(&back, s);
    assert_eq!(back.to_json_string(), json);
    let toml = s.to_toml_string().unwrap();
    let back = Scenario::from_toml_str(&toml).unwrap();
    assert_eq!(&back, s, "{toml}");
    assert_eq!(back.to_toml_string().unwrap(), toml);
}

proptest! {
    #[test]
    fn generated_scenarios_round_trip_exactly(
        family in 0..Family::ALL.len(),
        seed in any::<u64>(),
        rough in any::<bool>(),
        behaviour in 0..3u8,
        large in any::<bool>(),
        n_ships in 1..40usize,
    ) {
        let s = generate(Family::ALL[family], seed, &params(rough, behaviour, large, n_ships)).unwrap();
        assert_round_trips(&s);
    }
}

#[test]
fn extreme_seeds_round_trip_in_both_formats() {
    for seed in [0, 1, i64::MAX as u64, i64::MAX as u64 + 1, u64::MAX] {
        let s = generate(Family::HeadOn, seed, &FamilyParams::default()).unwrap();
        assert_round_trips(&s);
        let toml = s.to_toml_string().unwrap();
        // Above i64::MAX the seed is a decimal string, the only form TOML can hold.
        assert_eq!(
            toml.contains(&format!("seed = \"{seed}\"")),
            seed > i64::MAX as u64
        );
    }
}

#[test]
fn odd_text_round_trips_in_both_formats() {
    let mut s = generate(Family::Imazu, 3, &FamilyParams::default()).unwrap();
    for name in [
        "",
        "[[[[[[[[[[".repeat(20).as_str(),
        "a\"b\\c\n\t\u{1f6a2} 'q' # = {x}",
        "\u{0}\u{7f}",
    ] {
        s.name = name.to_string();
        s.targets[0].ship.name = Some(format!("{name}!"));
        assert_round_trips(&s);
    }
}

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

fn expect_err(result: Result<Scenario, ScenarioError>, what: &str, path: &str, fragment: &str) {
    match result {
        Ok(_) => panic!("{what}: accepted"),
        Err(e) => {
            assert_eq!(e.path, path, "{what}: {e}");
            assert!(
                e.reason.contains(fragment),
                "{what}: {e:?} lacks {fragment:?}"
            );
            assert!(e.to_string().starts_with(path));
        }
    }
}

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

/// `text` with `key = ...` in `[section]` (`""`: the root table) set to `value`.
fn toml_set(text: &str, section: &str, key: &str, value: &str) -> String {
    let mut current = String::new();
    let mut done = false;
    let lines: Vec<String> = text
        .lines()
        .map(|line| {
            if let Some(h) = line.strip_prefix('[') {
                current = h.trim_matches(|c| c == '[' || c == ']').to_string();
            } else if !done && current == section && line.starts_with(&format!("{key} = ")) {
                done = true;
                return format!("{key} = {value}");
            }
            line.to_string()
        })
        .collect();
    assert!(done, "no {key} in [{section}]");
    lines.join("\n")
}

#[test]
fn bad_toml_is_named() {
    let text = rich().to_toml_string().unwrap();
    Scenario::from_toml_str(&text).unwrap();
    let rows: Vec<(&str, String, &str, &str)> = vec![
        (
            "nan",
            toml_set(&text, "", "time_limit", "nan"),
            "time_limit",
            "finite",
        ),
        (
            "inf",
            toml_set(&text, "", "time_limit", "+inf"),
            "time_limit",
            "finite",
        ),
        (
            "-inf heading",
            toml_set(&text, "own_ship.ship", "heading", "-inf"),
            "own_ship.ship.heading",
            "finite",
        ),
        (
            "nan goal radius",
            toml_set(&text, "own_ship", "goal_radius", "nan"),
            "own_ship.goal_radius",
            "finite",
        ),
        (
            "nan in a vector",
            toml_set(&text, "disturbances.current", "velocity", "[nan, 0.0]"),
            "disturbances.current.velocity[0]",
            "finite",
        ),
        (
            "inf in a position",
            toml_set(&text, "own_ship.ship", "position", "[0.0, inf]"),
            "own_ship.ship.position",
            "finite",
        ),
        (
            "nan sensor sigma",
            toml_set(&text, "sensor", "position_sigma", "nan"),
            "sensor.position_sigma",
            "finite",
        ),
        (
            "nan d_min",
            toml_set(&text, "colreg", "d_min", "nan"),
            "colreg.d_min",
            "finite",
        ),
        (
            "unknown root key",
            format!("colour = 1\n{text}"),
            "colour",
            "unknown field",
        ),
        (
            "unknown nested key",
            toml_set(&text, "colreg", "d_min", "100.0\nrisk = 2"),
            "colreg.risk",
            "unknown field",
        ),
        (
            "missing key",
            text.replacen("time_limit = ", "# time_limit = ", 1),
            "time_limit",
            "required field missing",
        ),
        (
            "negative seed",
            toml_set(&text, "", "seed", "-1"),
            "seed",
            ">= 0",
        ),
        (
            "string for a number",
            toml_set(&text, "", "dt", "\"1\""),
            "dt",
            "invalid type",
        ),
        ("syntax", format!("{text}\nname = "), "", "TOML:"),
        (
            "duplicate key",
            format!("name = \"a\"\n{text}"),
            "",
            "TOML:",
        ),
        (
            "deep arrays",
            format!("a = {}1{}\n", "[".repeat(100_000), "]".repeat(100_000)),
            "",
            "TOML: cannot recurse further",
        ),
        (
            "deep inline tables",
            format!("a = {}1{}\n", "{b = ".repeat(100_000), "}".repeat(100_000)),
            "",
            "TOML: cannot recurse further",
        ),
    ];
    for (what, text, path, fragment) in rows {
        expect_err(Scenario::from_toml_str(&text), what, path, fragment);
    }
}

fn scratch_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("searoom-scenario-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn files_load_and_save_by_extension_and_content() {
    let dir = scratch_dir("files");
    let s = rich();
    for name in ["a.json", "b.toml", "c.TOML", "d.JSON"] {
        let path = dir.join(name);
        save_scenario_file(&path, &s).unwrap();
        assert_eq!(load_scenario_file(&path).unwrap(), s, "{name}");
        assert_eq!(Scenario::from_path(&path).unwrap(), s);
    }
    assert!(
        std::fs::read_to_string(dir.join("b.toml"))
            .unwrap()
            .contains("time_limit = ")
    );
    // Without a known extension the text decides.
    std::fs::write(dir.join("e"), s.to_json_string()).unwrap();
    std::fs::write(dir.join("f.scenario"), s.to_toml_string().unwrap()).unwrap();
    std::fs::write(
        dir.join("g.txt"),
        format!("\u{feff}\n  {}", s.to_json_string()),
    )
    .unwrap();
    for name in ["e", "f.scenario", "g.txt"] {
        assert_eq!(load_scenario_file(dir.join(name)).unwrap(), s, "{name}");
    }
    assert_eq!(
        detect_format(Path::new("x"), " {"),
        FileFormat::ScenarioJson
    );
    assert_eq!(
        detect_format(Path::new("x"), "name = 1"),
        FileFormat::ScenarioToml
    );
    assert_eq!(
        detect_format(Path::new("x.toml"), "{"),
        FileFormat::ScenarioToml
    );
    // A TOML file named .json is read as JSON, and says so.
    std::fs::write(dir.join("h.json"), s.to_toml_string().unwrap()).unwrap();
    assert!(
        load_scenario_file(dir.join("h.json"))
            .unwrap_err()
            .reason
            .starts_with("JSON:")
    );

    let missing = load_scenario_file(dir.join("missing.json")).unwrap_err();
    assert!(missing.reason.starts_with("cannot read"), "{missing}");
    std::fs::write(dir.join("bin.json"), [0x7b, 0xff, 0xfe, 0x7d]).unwrap();
    assert!(
        load_scenario_file(dir.join("bin.json"))
            .unwrap_err()
            .reason
            .contains("not UTF-8")
    );
    let big = vec![b' '; MAX_FILE_BYTES as usize + 1];
    std::fs::write(dir.join("big.json"), big).unwrap();
    assert!(
        load_scenario_file(dir.join("big.json"))
            .unwrap_err()
            .reason
            .contains("larger than")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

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
