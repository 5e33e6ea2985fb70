//! Traffic situations written by the real trafficgen tool load through the one scenario entry
//! point and start as the COLREG encounter trafficgen was asked for, by searoom's classifier.

use std::path::PathBuf;

use searoom_sim::colreg::{Encounter, Pose, classify};
use searoom_sim::scenario::trafficgen::TrafficSituation;
use searoom_sim::scenario::{
    Behaviour, FileFormat, Scenario, ShipSpec, detect_format, load_scenario_file,
};
use serde_json::Value;

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/trafficgen")
}

fn pose(ship: &ShipSpec) -> Pose {
    let dir = searoom_sim::Vec2::new(ship.heading.cos(), ship.heading.sin());
    Pose {
        position: ship.position(),
        heading: ship.heading,
        velocity: dir * ship.speed,
    }
}

fn requested(kind: &str) -> Encounter {
    // trafficgen names roles from own ship's side: "overtaking-stand-on" is own ship being
    // overtaken (it stands on), "overtaking-give-way" is own ship overtaking.
    match kind {
        "head-on" => Encounter::HeadOn,
        "crossing-give-way" => Encounter::CrossingGiveWay,
        "crossing-stand-on" => Encounter::CrossingStandOn,
        "overtaking-stand-on" => Encounter::Overtaken,
        "overtaking-give-way" => Encounter::Overtaking,
        other => panic!("unknown encounter type {other}"),
    }
}

fn generated() -> Vec<(PathBuf, Value)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(fixtures().join("generated")).unwrap() {
        let path = entry.unwrap().path();
        let stem = path.file_name().unwrap().to_owned();
        let input = fixtures().join("inputs/situations").join(stem);
        let input: Value = serde_json::from_str(&std::fs::read_to_string(input).unwrap()).unwrap();
        out.push((path, input));
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

#[test]
fn situations_are_detected_and_loaded_as_scenarios() {
    let all = generated();
    assert!(all.len() >= 6);
    for (path, input) in &all {
        let text = std::fs::read_to_string(path).unwrap();
        assert_eq!(
            detect_format(path, &text),
            FileFormat::TrafficSituation,
            "{path:?}"
        );
        let s = load_scenario_file(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
        let imported = TrafficSituation::from_json_str(&text).unwrap();
        assert_eq!(s.targets.len(), imported.target_ships.len());
        assert_eq!(
            s.targets.len(),
            input["encounters"].as_array().unwrap().len()
        );
        // The 80 m own ship takes the large-ship parameters with the file's size.
        assert_eq!(s.own_ship.ship.length, Some(80.0), "{path:?}");
        assert_eq!(s.dt, 5.0);
        let goal = imported.own_ship.waypoints.last().unwrap();
        assert_eq!(s.own_ship.goal, [goal.x, goal.y]);
        for (t, it) in s.targets.iter().zip(&imported.target_ships) {
            assert_eq!(t.ship.position, [it.position.x, it.position.y]);
            assert_eq!(t.ship.speed, it.speed_mps);
            match &t.behaviour {
                Behaviour::Waypoints { waypoints, .. } => {
                    assert_eq!(waypoints.len(), it.waypoints.len() - 1)
                }
                Behaviour::ConstantVelocity => assert_eq!(it.waypoints.len(), 1),
                other => panic!("unexpected behaviour {other:?}"),
            }
        }
        // The scenario is data like any other: it survives a JSON round trip.
        assert_eq!(Scenario::from_json_str(&s.to_json_string()).unwrap(), s);
    }
}

#[test]
fn requested_encounters_come_out_of_searooms_classifier() {
    let mut checked = 0;
    for (path, input) in generated() {
        let s = load_scenario_file(&path).unwrap();
        let own = pose(&s.own_ship.ship);
        let encounters = input["encounters"].as_array().unwrap();
        for (t, enc) in s.targets.iter().zip(encounters) {
            let want = requested(enc["desiredEncounterType"].as_str().unwrap());
            let got = classify(&own, &pose(&t.ship), &s.colreg);
            assert_eq!(got, want, "{path:?} target {:?}", t.ship.id);
            checked += 1;
        }
    }
    // Every encounter type trafficgen offers appears in the fixtures.
    assert!(checked >= 8, "{checked}");
}

#[test]
fn legacy_layout_loads_too() {
    let path = fixtures().join("legacy/crossing_give_way_2024.json");
    let s = load_scenario_file(&path).unwrap();
    assert!(!s.targets.is_empty());
    let own = pose(&s.own_ship.ship);
    assert_eq!(
        classify(&own, &pose(&s.targets[0].ship), &s.colreg),
        Encounter::CrossingGiveWay
    );
}

#[test]
fn a_bad_situation_names_the_field() {
    let path = fixtures().join("generated/head_on.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["targetShips"][0]["static"]["dimensions"]["length"] = Value::from(-3.0);
    let dir = std::env::temp_dir().join(format!("searoom-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(&bad, serde_json::to_string(&v).unwrap()).unwrap();
    let err = load_scenario_file(&bad).unwrap_err();
    assert_eq!(err.path, "targetShips[0].static.dimensions.length", "{err}");
    std::fs::remove_dir_all(dir).ok();
}
