//! The encounter sector agrees with trafficgen's.

use super::*;

#[test]
fn sector_helper_can_tell_the_sides_apart() {
    let ship = |x: f64, y: f64, course_deg: f64| ImportedShip {
        id: String::new(),
        name: String::new(),
        ship_type: None,
        nav_status: None,
        length_m: 10.0,
        beam_m: 3.0,
        init_delay_s: 0.0,
        position: Vec2::new(x, y),
        heading_rad: compass_deg_to_enu_rad(course_deg),
        speed_mps: 5.0,
        course_rad: compass_deg_to_enu_rad(course_deg),
        waypoints: vec![Vec2::new(x, y)],
        leg_speeds_mps: vec![],
    };
    let own = ship(0.0, 0.0, 0.0);
    assert_eq!(trafficgen_sector(&own, &ship(0.0, 5e3, 180.0)), "head-on");
    assert_eq!(
        trafficgen_sector(&own, &ship(3e3, 3e3, 270.0)),
        "crossing-give-way"
    );
    assert_eq!(
        trafficgen_sector(&own, &ship(-3e3, 3e3, 90.0)),
        "crossing-stand-on"
    );
    assert_eq!(
        trafficgen_sector(&own, &ship(0.0, -1e3, 0.0)),
        "overtaking-stand-on"
    );
    assert_eq!(
        trafficgen_sector(&own, &ship(0.0, 1e3, 0.0)),
        "overtaking-give-way"
    );
}
