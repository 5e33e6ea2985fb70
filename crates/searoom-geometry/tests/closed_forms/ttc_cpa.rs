//! Time to collision and CPA tables.

use super::*;

#[test]
fn ttc_table() {
    let rows = [
        (v(10.0, 0.0), v(2.0, 0.0), 4.0),
        (v(10.0, 1.0), v(2.0, 0.0), 4.133975),
        (v(10.0, 3.0), v(2.0, 0.0), f64::INFINITY),
        (v(1.5, 0.0), v(2.0, 0.0), 0.0),
        (v(10.0, 0.0), v(0.0, 0.0), f64::INFINITY),
        (v(10.0, 0.0), v(-1.0, 0.0), f64::INFINITY),
    ];
    for (p, vel, want) in rows {
        let got = time_to_collision(p, vel, 2.0).unwrap();
        if want.is_infinite() {
            assert!(got.is_infinite() && got > 0.0, "p={p:?} v={vel:?}: {got}");
        } else {
            assert!(close(got, want, 1e-6), "p={p:?} v={vel:?}: {got} != {want}");
        }
    }
}

#[test]
fn ttc_row_two_by_hand() {
    // (10 - 2t)^2 + 1 = 4  =>  t = 5 - sqrt(3)/2.
    let got = time_to_collision(v(10.0, 1.0), v(2.0, 0.0), 2.0).unwrap();
    assert!(close(got, 5.0 - 3f64.sqrt() / 2.0, 1e-12));
}

#[test]
fn cpa_table() {
    let rows = [
        (v(10.0, 0.0), v(2.0, 0.0), 5.0, 0.0),
        (v(10.0, 1.0), v(2.0, 0.0), 5.0, 1.0),
        (v(10.0, 3.0), v(2.0, 0.0), 5.0, 3.0),
        (v(10.0, 0.0), v(0.0, 0.0), 0.0, 10.0),
        (v(10.0, 0.0), v(-1.0, 0.0), -10.0, 10.0),
    ];
    for (p, vel, tcpa, dcpa) in rows {
        let c = cpa(p, vel).unwrap();
        assert!(close(c.tcpa, tcpa, 1e-12), "tcpa {p:?} {vel:?}: {}", c.tcpa);
        assert!(close(c.dcpa, dcpa, 1e-12), "dcpa {p:?} {vel:?}: {}", c.dcpa);
    }
}

#[test]
fn diverging_cpa_is_negative_and_min_distance_is_current() {
    let c = cpa(v(10.0, 0.0), v(-1.0, 0.0)).unwrap();
    assert!(c.tcpa < 0.0);
    assert!(close(
        min_distance(v(10.0, 0.0), v(-1.0, 0.0), 100.0).unwrap(),
        10.0,
        1e-12
    ));
    // Converging but the horizon ends before the CPA: distance at the horizon.
    assert!(close(
        min_distance(v(10.0, 0.0), v(2.0, 0.0), 2.0).unwrap(),
        6.0,
        1e-12
    ));
    assert!(close(
        min_distance(v(10.0, 1.0), v(2.0, 0.0), f64::INFINITY).unwrap(),
        1.0,
        1e-12
    ));
}
