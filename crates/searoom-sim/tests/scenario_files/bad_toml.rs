//! Bad TOML, named by field.

use super::*;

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
