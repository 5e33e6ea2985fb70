//! Bad situations are named errors.

use super::*;

#[test]
fn named_rejections() {
    let t0 = "/targetShips/0";
    type Edit = Box<dyn FnOnce(&mut Value)>;
    let cases: Vec<(&str, Edit)> = vec![
        (
            "targetShips[0].static.dimensions.length: must be > 0, found -3",
            Box::new(|v| {
                v.pointer_mut("/targetShips/0/static/dimensions/length")
                    .map(|x| *x = json!(-3.0))
                    .unwrap()
            }),
        ),
        (
            "ownShip.static.dimensions.width: must be > 0, found 0",
            Box::new(|v| v["ownShip"]["static"]["dimensions"]["width"] = json!(0)),
        ),
        (
            "ownShip: missing required field",
            Box::new(|v| remove(v, "ownShip")),
        ),
        (
            "targetShip: unknown field",
            Box::new(|v| v["targetShip"] = json!([])),
        ),
        (
            "ownShip.initial.speed: unknown field",
            Box::new(|v| v["ownShip"]["initial"]["speed"] = json!(3)),
        ),
        (
            "targetShips[0].waypoints[1].leg.speed: unknown field",
            Box::new(|v| v["targetShips"][0]["waypoints"][1]["leg"]["speed"] = json!(3)),
        ),
        (
            "ownShip.static.dimensions.lenght: unknown field",
            Box::new(|v| v["ownShip"]["static"]["dimensions"]["lenght"] = json!(3)),
        ),
        (
            "ownShip.waypoints[0].position.east: unknown field",
            Box::new(|v| v["ownShip"]["waypoints"][0]["position"]["east"] = json!(0)),
        ),
        (
            "targetShips[0].waypoints[1].position.lat: must be in [-90, 90] degrees, found 91",
            Box::new(|v| v["targetShips"][0]["waypoints"][1]["position"]["lat"] = json!(91.0)),
        ),
        (
            "ownShip.waypoints[0].position.lon: missing required field",
            Box::new(|v| remove(&mut v["ownShip"]["waypoints"][0]["position"], "lon")),
        ),
        (
            "ownShip.waypoints[0].position.latitude: given as both lat and latitude",
            Box::new(|v| v["ownShip"]["waypoints"][0]["position"]["latitude"] = json!(58.0)),
        ),
        (
            "targetShips[0].waypoints: needs at least 1 waypoint",
            Box::new(|v| v["targetShips"][0]["waypoints"] = json!([])),
        ),
        (
            "targetShips[0].waypoints: missing required field",
            Box::new(|v| remove(&mut v["targetShips"][0], "waypoints")),
        ),
        (
            "targetShips[0].waypoints: expected an array, found an object",
            Box::new(|v| v["targetShips"][0]["waypoints"] = json!({})),
        ),
        (
            "targetShips[0].static.id: missing required field",
            Box::new(|v| remove(&mut v["targetShips"][0]["static"], "id")),
        ),
        (
            "targetShips[0].static.id: must be an integer in [0, 4294967296] or a string, found -1",
            Box::new(|v| v["targetShips"][0]["static"]["id"] = json!(-1)),
        ),
        (
            "ownShip.initial.heading: must be in [0, 360] degrees, found 400",
            Box::new(|v| v["ownShip"]["initial"]["heading"] = json!(400.0)),
        ),
        (
            "ownShip.initial.navStatus: must be a string or an integer in [0, 15], found 16",
            Box::new(|v| v["ownShip"]["initial"]["navStatus"] = json!(16)),
        ),
        (
            "targetShips[0].waypoints[0].leg.sog: must be in [0, 100] kn, found -1",
            Box::new(|v| v["targetShips"][0]["waypoints"][0]["leg"]["sog"] = json!(-1.0)),
        ),
        (
            "ownShip.static.dimensions.length: must equal a + b = 80, found 90",
            Box::new(|v| v["ownShip"]["static"]["dimensions"]["length"] = json!(90.0)),
        ),
        (
            "ownShip.static.length: given both here and in static.dimensions",
            Box::new(|v| v["ownShip"]["static"]["length"] = json!(80.0)),
        ),
        (
            "ownShip.static.dimensions: missing required field",
            Box::new(|v| remove(&mut v["ownShip"]["static"], "dimensions")),
        ),
        (
            "ownShip.static.pathType: `bezier` paths are not supported",
            Box::new(|v| v["ownShip"]["static"]["pathType"] = json!("bezier")),
        ),
        (
            "targetShips: expected an array, found an object",
            Box::new(|v| v["targetShips"] = json!({})),
        ),
        (
            "ownShip.waypoints[0].position: own ship's start is the frame origin and must be within 85",
            Box::new(|v| v["ownShip"]["waypoints"][0]["position"]["lat"] = json!(88.0)),
        ),
        (
            "targetShips[0].waypoints[1].position: 557 km from own ship's start",
            Box::new(|v| v["targetShips"][0]["waypoints"][1]["position"]["lat"] = json!(63.76)),
        ),
        (
            "title: expected a string, found a number",
            Box::new(|v| v["title"] = json!(1)),
        ),
        (
            "environment: expected an object, found an array",
            Box::new(|v| v["environment"] = json!([])),
        ),
        (
            "targetShips[0]: starts in collision with ownShip: centre distance 0.0 m < 49.9 m",
            Box::new(move |v| {
                let p = v["ownShip"]["waypoints"][0]["position"].clone();
                *v.pointer_mut(&format!("{t0}/waypoints/0/position"))
                    .unwrap() = p;
            }),
        ),
        (
            "targetShips[1]: starts in collision with targetShips[0]",
            Box::new(|v| {
                let t = v["targetShips"][0].clone();
                v["targetShips"].as_array_mut().unwrap().push(t);
            }),
        ),
        (
            "ownShip.waypoints[1].leg.sog: missing; no leg speed and no initial.sog",
            Box::new(|v| {
                for w in v["ownShip"]["waypoints"].as_array_mut().unwrap() {
                    remove(w, "leg");
                }
            }),
        ),
        (
            "ownShip.waypoints[0].leg.sog: missing; the start speed needs initial.sog",
            Box::new(|v| {
                let wps = v["ownShip"]["waypoints"].as_array_mut().unwrap();
                wps.truncate(1);
                remove(&mut wps[0], "leg");
            }),
        ),
        (
            "targetShips[0].initial.cog: missing; needed because the waypoints do not define a course",
            Box::new(|v| {
                remove(&mut v["targetShips"][0]["initial"], "heading");
                v["targetShips"][0]["waypoints"]
                    .as_array_mut()
                    .unwrap()
                    .truncate(1);
            }),
        ),
        (
            "document: expected an object, found an array",
            Box::new(|v| *v = json!([])),
        ),
    ];
    for (want, edit) in cases {
        let got = reject(edit);
        assert!(got.starts_with(want), "want `{want}...`, got `{got}`");
    }
}

#[test]
fn collision_radius_is_the_half_diagonal() {
    // Own 80 x 14 and pilot 18 x 5: discs of 40.61 m and 9.34 m. Place the target just outside,
    // then just inside, their sum due north.
    let sum = HULL_RADIUS.radius(80.0, 14.0) + HULL_RADIUS.radius(18.0, 5.0);
    assert!(close(
        sum,
        0.5 * (80f64.hypot(14.0) + 18f64.hypot(5.0)),
        1e-12
    ));
    let s = TrafficSituation::from_json_str(HEAD_ON).unwrap();
    for (gap, ok) in [(0.05, true), (-0.05, false)] {
        let at = s.frame.to_geo(Vec2::new(0.0, sum + gap));
        let mut v = head_on();
        v["targetShips"][0]["waypoints"][0]["position"] =
            json!({"lat": at.lat_deg, "lon": at.lon_deg});
        let r = TrafficSituation::from_value(&v);
        assert_eq!(r.is_ok(), ok, "gap {gap}: {r:?}");
    }
    // A delayed ship is not there yet.
    let mut v = head_on();
    v["targetShips"][0]["waypoints"][0] = v["ownShip"]["waypoints"][0].clone();
    v["targetShips"][0]["static"]["initDelay"] = json!(60.0);
    assert_eq!(
        TrafficSituation::from_value(&v).unwrap().target_ships[0].init_delay_s,
        60.0
    );
}

#[test]
fn non_finite_numbers_are_named() {
    let cases = [
        (
            r#""sog": 12.1"#,
            r#""sog": NaN"#,
            "targetShips[0].waypoints[0].leg.sog: must be a finite number, found NaN",
        ),
        (
            r#""length": 18.0"#,
            r#""length": -Infinity"#,
            "targetShips[0].static.dimensions.length: must be a finite number, found -Infinity",
        ),
        (
            r#""heading": 0.0"#,
            r#""heading": 1e999"#,
            "ownShip.initial.heading: must be a finite number, found 1e999",
        ),
        // Even in a field searoom ignores.
        (
            r#""id": 2,"#,
            r#""id": 2, "sogMax": Infinity,"#,
            "targetShips[0].static.sogMax: must be a finite number, found Infinity",
        ),
    ];
    for (from, to, want) in cases {
        assert!(HEAD_ON.contains(from), "{from}");
        let text = HEAD_ON.replacen(from, to, 1);
        let err = TrafficSituation::from_json_str(&text)
            .unwrap_err()
            .to_string();
        assert_eq!(err, want);
    }
    // Inside strings the same letters are just text.
    let text = HEAD_ON.replacen(r#""title": "HO""#, r#""title": "NaN \" Infinity 1e999""#, 1);
    let s = TrafficSituation::from_json_str(&text).unwrap();
    assert_eq!(s.title.as_deref(), Some("NaN \" Infinity 1e999"));
}

#[test]
fn syntax_errors_say_where() {
    let cut = &HEAD_ON[..HEAD_ON.len() / 2];
    assert!(
        matches!(TrafficSituation::from_json_str(cut), Err(ImportError::Syntax { line, .. }) if line > 1)
    );
    let bad = [b'{', 0xff, b'}'];
    let e = TrafficSituation::from_slice(&bad).unwrap_err();
    assert!(
        matches!(
            e,
            ImportError::Syntax {
                line: 1,
                column: 2,
                ..
            }
        ),
        "{e:?}"
    );
    let deep = "[".repeat(100_000);
    assert!(matches!(
        TrafficSituation::from_json_str(&deep),
        Err(ImportError::Syntax { .. })
    ));
}

#[test]
fn deep_values_built_in_code_are_refused() {
    let mut deep = json!(1.0);
    for _ in 0..100 {
        deep = json!([deep]);
    }
    let mut v = head_on();
    v["environment"] = json!({ "x": deep });
    let e = TrafficSituation::from_value(&v).unwrap_err().to_string();
    assert!(
        e.starts_with("environment.x[0]") && e.ends_with("nested deeper than 64 levels"),
        "{e}"
    );
}
