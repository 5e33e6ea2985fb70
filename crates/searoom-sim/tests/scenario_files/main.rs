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

mod bad_json;
mod bad_toml;
mod files;
mod fuzzing;
mod round_trips;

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
