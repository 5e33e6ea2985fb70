//! Fixtures, layouts, files and formats import as trafficgen wrote them.

use super::*;

#[test]
fn every_generated_fixture_imports_as_requested() {
    let all = generated();
    assert!(all.len() >= 6, "fixtures missing: {}", all.len());
    let settings = read_json(&fixtures().join("inputs/settings.json"));
    let situation_s = f(&settings["situationLength"]) * 60.0;
    for (stem, file, input) in &all {
        let text = serde_json::to_string(file).unwrap();
        let s = TrafficSituation::from_json_str(&text).unwrap_or_else(|e| panic!("{stem}: {e}"));
        assert!(is_traffic_situation(file), "{stem}");
        assert_eq!(s.layout, Layout::FirstWaypoint, "{stem}");
        assert_eq!(s.trafficgen_version.as_deref(), Some("0.9.1"));
        assert_eq!(s.schema_version.as_deref(), Some("0.2.0"));
        assert_eq!(s.title.as_deref(), input["title"].as_str());

        // Own ship against the trafficgen input it was generated from.
        let init = &input["ownShip"]["initial"];
        let own = &s.own_ship;
        let own_sog_kn = f(&init["sog"]);
        assert_eq!(own.position, Vec2::zeros(), "{stem}");
        assert!(close(own.speed_mps, own_sog_kn * KNOT_MPS, 1e-12), "{stem}");
        let cog = compass_deg_to_enu_rad(f(&init["cog"]));
        assert!(angle_diff(own.course_rad, cog) < 1e-6, "{stem}: own course");
        assert!(angle_diff(own.heading_rad, compass_deg_to_enu_rad(f(&init["heading"]))) < 1e-9);
        assert_eq!(own.length_m, 80.0);
        assert_eq!(own.beam_m, 14.0);
        assert_eq!(own.name, "SEAROOM OWN");
        // trafficgen puts waypoint 1 one situation length ahead at its own knot (0.5144 m/s).
        assert_eq!(own.waypoints.len(), 2);
        let leg = own_sog_kn * 0.5144 * situation_s;
        let want = leg * Vec2::new(cog.cos(), cog.sin());
        assert!(
            (own.waypoints[1] - want).norm() < 0.05,
            "{stem}: {:?} vs {want:?}",
            own.waypoints[1]
        );
        assert_eq!(own.leg_speeds_mps, vec![own.speed_mps]);

        let encounters = input["encounters"].as_array().unwrap();
        assert_eq!(
            s.target_ships.len(),
            encounters.len(),
            "{stem}: trafficgen dropped one"
        );
        for (i, (t, enc)) in s.target_ships.iter().zip(encounters).enumerate() {
            let what = format!("{stem} target {i}");
            let kind = enc["desiredEncounterType"].as_str().unwrap();
            // Speed: relativeSpeed x own speed, rounded by trafficgen to 0.1 m/s then 0.1 kn.
            let want_kn = f(&enc["relativeSpeed"]) * own_sog_kn;
            assert!(close(t.speed_mps / KNOT_MPS, want_kn, 0.2), "{what}: speed");
            assert_eq!(t.leg_speeds_mps, vec![t.speed_mps]);
            // Heading as written agrees with the course of its waypoints.
            assert!(
                angle_diff(t.heading_rad, t.course_rad).to_degrees() < 0.02,
                "{what}"
            );
            assert_eq!(t.name, format!("target_ship_{}", i + 1));
            // Requested relative bearing (beta, degrees from own ship's course).
            let beta = relative_bearing_deg(own, t);
            let d = (beta - f(&enc["beta"])).rem_euclid(360.0);
            assert!(
                d.min(360.0 - d) < 0.6,
                "{what}: beta {beta} vs {}",
                enc["beta"]
            );
            // Both reach the same point after vectorTime (maxMeetingDistance is 0).
            let c = cpa(t.position - own.position, own.velocity() - t.velocity()).unwrap();
            let vector_s = f(&enc["vectorTime"]) * 60.0;
            assert!(
                close(c.tcpa, vector_s, 0.01 * vector_s),
                "{what}: tcpa {}",
                c.tcpa
            );
            assert!(c.dcpa < 60.0, "{what}: dcpa {}", c.dcpa);
            // The sector trafficgen was asked for, at the start.
            assert_eq!(trafficgen_sector(own, t), kind, "{what}");
            let course_diff = angle_diff(own.course_rad, t.course_rad).to_degrees();
            match kind {
                "head-on" => assert!(course_diff > 170.0, "{what}: {course_diff}"),
                "overtaking-stand-on" | "overtaking-give-way" => {
                    assert!(course_diff < 67.5, "{what}: {course_diff}")
                }
                _ => {}
            }
        }
    }
}

#[test]
fn generated_sizes_come_from_the_target_files() {
    for (stem, folder) in [
        ("head_on", "targets_small/pilot"),
        ("multi_ship", "targets_large/tanker"),
    ] {
        let file =
            std::fs::read_to_string(fixtures().join(format!("generated/{stem}.json"))).unwrap();
        let s = TrafficSituation::from_json_str(&file).unwrap();
        let st = read_json(&fixtures().join(format!("inputs/{folder}.json")));
        for t in &s.target_ships {
            assert_eq!(t.length_m, f(&st["dimensions"]["length"]));
            assert_eq!(t.beam_m, f(&st["dimensions"]["width"]));
            assert_eq!(t.ship_type.as_deref(), st["shipType"].as_str());
            assert_eq!(t.nav_status.as_deref(), Some("Under way using engine"));
        }
        let mut ids: Vec<_> = s.target_ships.iter().map(|t| t.id.clone()).collect();
        ids.dedup();
        assert_eq!(ids.len(), s.target_ships.len());
    }
}

#[test]
fn legacy_layout_imports() {
    let s = TrafficSituation::from_json_str(LEGACY).unwrap();
    assert_eq!(s.layout, Layout::Initial);
    assert_eq!(s.schema_version, None);
    let (own, t) = (&s.own_ship, &s.target_ships[0]);
    assert_eq!(own.id, "3f0c1a52-5a7e-4d55-9a51-0b8f2f7e2c11");
    assert_eq!((own.length_m, own.beam_m), (100.0, 16.0));
    assert_eq!((t.length_m, t.beam_m), (60.0, 10.0));
    assert!(close(own.speed_mps, 10.0 * KNOT_MPS, 1e-12));
    assert!(close(own.course_rad, FRAC_PI_2, 1e-12));
    assert!(close(t.course_rad, PI, 1e-12));
    // The file was written 5 nm east and 5 nm north of own ship (flat-earth, 1e-8 degrees).
    assert!(
        (t.position - Vec2::new(9260.0, 9260.0)).norm() < 0.01,
        "{:?}",
        t.position
    );
    assert!((t.waypoints[1] - Vec2::new(-9260.0, 9260.0)).norm() < 0.01);
    // No legs in this layout: every leg runs at initial.sog.
    assert_eq!(t.leg_speeds_mps, vec![10.0 * KNOT_MPS]);
    let c = cpa(t.position, own.velocity() - t.velocity()).unwrap();
    assert!(close(c.tcpa, 1800.0, 0.5) && c.dcpa < 0.5, "{c:?}");
    assert_eq!(trafficgen_sector(own, t), "crossing-give-way");
}

#[test]
fn schema_example_style_leg_data_and_initial() {
    // maritime-schema 0.2.0's own example style: the start in `initial`, leg speeds on the
    // leg's end waypoint, `leg.data.sog.value` over `leg.sog`.
    let doc = json!({
        "version": "0.2.0",
        "startTime": "2025-06-15T08:30:00Z",
        "ownShip": {
            "static": {"id": 1, "dimensions": {"a": 140.0, "b": 40.0, "c": 16.0, "d": 16.0},
                       "pathType": "rtz", "initDelay": 0.0, "imo": 9876543},
            "initial": {"position": {"lon": 10.59, "lat": 58.61}, "sog": 12.0, "cog": 199.0,
                        "heading": 200.0, "navStatus": 0},
            "waypoints": [
                {"position": {"lon": 10.59, "lat": 58.61}},
                {"position": {"lon": 10.52, "lat": 58.52}, "turnRadius": 0.3,
                 "leg": {"starboardXtd": 0.08, "portsideXtd": 0.08, "sog": 9.0,
                         "data": {"sog": {"value": 10.0, "interpStart": 0.4, "interpMethod": "linear"}}}},
                {"position": {"lon": 10.38, "lat": 58.35}},
                {"position": {"lon": 10.30, "lat": 58.30}, "leg": {"sog": 6.0}}
            ]
        },
        "environment": {"windSpeed": 5.0}
    });
    let s = TrafficSituation::from_value(&doc).unwrap();
    let own = &s.own_ship;
    assert_eq!(s.layout, Layout::Initial);
    assert_eq!((own.length_m, own.beam_m), (180.0, 32.0));
    assert_eq!(own.name, "OS");
    assert_eq!(own.nav_status.as_deref(), Some("0"));
    assert!(close(own.speed_mps, 12.0 * KNOT_MPS, 1e-12));
    let kn: Vec<f64> = own.leg_speeds_mps.iter().map(|v| v / KNOT_MPS).collect();
    assert!(
        kn.iter()
            .zip([10.0, 10.0, 6.0])
            .all(|(a, b)| close(*a, b, 1e-9)),
        "{kn:?}"
    );
    assert!(close(own.course_rad, compass_deg_to_enu_rad(199.0), 1e-12));
    assert!(close(own.heading_rad, compass_deg_to_enu_rad(200.0), 1e-12));
    assert!(s.target_ships.is_empty());
}

#[test]
fn reads_from_path_bytes_and_bom() {
    let path = fixtures().join("generated/head_on.json");
    let a = TrafficSituation::from_path(&path).unwrap();
    let b = TrafficSituation::from_slice(format!("\u{feff}{HEAD_ON}").as_bytes()).unwrap();
    assert_eq!(a, b);
    let missing = TrafficSituation::from_path(fixtures().join("no_such_file.json"));
    assert!(matches!(missing, Err(ImportError::Io { .. })));
}

#[test]
fn refuses_oversized_files() {
    let path = std::env::temp_dir().join(format!("searoom-tg-big-{}.json", std::process::id()));
    let big = vec![b' '; MAX_FILE_BYTES as usize + 1];
    std::fs::write(&path, big).unwrap();
    let r = TrafficSituation::from_path(&path);
    std::fs::remove_file(&path).unwrap();
    assert!(matches!(r, Err(ImportError::TooLarge { .. })), "{r:?}");
}

#[test]
fn detects_the_format() {
    assert!(is_traffic_situation(&serde_json::from_str(LEGACY).unwrap()));
    assert!(is_traffic_situation(&json!({"ownShip": 3})));
    assert!(!is_traffic_situation(&json!({"own_ship": {}})));
    assert!(!is_traffic_situation(&json!([{"ownShip": {}}])));
    assert!(!is_traffic_situation(&json!("ownShip")));
}
