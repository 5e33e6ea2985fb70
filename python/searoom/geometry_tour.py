"""Worked examples of searoom's velocity-obstacle geometry: ``python -m searoom.geometry_tour``.

Frame: x east, y north; headings in degrees counter-clockwise from east (so north is 90).
"""

from __future__ import annotations

import math

import numpy as np

import searoom
from searoom import geometry as g


def _vec(v: np.ndarray | tuple[float, float]) -> str:
    return f"({v[0]:7.3f}, {v[1]:7.3f})"


def _num(x: float, digits: int = 6) -> str:
    return "inf" if math.isinf(x) else f"{x:.{digits}f}"


def _heading_deg(v: np.ndarray) -> float:
    return math.degrees(math.atan2(v[1], v[0]))


def _title(text: str) -> None:
    print(f"\n{text}\n{'-' * len(text)}")


def ttc_cpa_table() -> None:
    _title("Time to collision and CPA (r = 2 m)")
    rows = [((10, 0), (2, 0)), ((10, 1), (2, 0)), ((10, 3), (2, 0)), ((1.5, 0), (2, 0)),
            ((10, 0), (0, 0)), ((10, 0), (-1, 0))]  # fmt: skip
    print(f"{'p (m)':>12} {'v (m/s)':>10} {'ttc (s)':>10} {'tcpa (s)':>9} {'dcpa (m)':>9}")
    for p, v in rows:
        tcpa, dcpa = g.cpa(p, v)
        ttc = g.time_to_collision(p, v, 2.0)
        print(f"{p!s:>12} {v!s:>10} {_num(ttc):>10} {tcpa:9.3f} {dcpa:9.3f}")
    ps = np.array([p for p, _ in rows], dtype=float)
    vs = np.array([v for _, v in rows], dtype=float)
    batch = g.time_to_collision_batch(ps, vs, 2.0)
    print(f"batched over the same {len(rows)} rows: {np.array2string(batch, precision=6)}")


def cones() -> None:
    _title("Cone legs and truncation")
    c = g.Cone.rcc((10, 0), 5)
    assert c.left_leg is not None and c.right_leg is not None and c.half_angle is not None
    print(
        f"p = (10, 0), r = 5: half-angle {math.degrees(c.half_angle):.1f} deg, "
        f"left leg {_vec(c.left_leg)}, right leg {_vec(c.right_leg)}"
    )
    c = g.Cone.rcc((10, 0), 2, horizon=2.0)
    assert c.cutoff is not None
    centre, radius = c.cutoff
    print(f"p = (10, 0), r = 2, horizon 2 s: cut-off disc centre {_vec(centre)}, radius {radius}")
    for v in [(4.5, 0.0), (3.5, 0.0)]:
        verdict = "forbidden" if c.contains(v) else "allowed"
        print(f"  v = {v}: ttc {g.time_to_collision((10, 0), v, 2):.3f} s -> {verdict}")


def membership() -> None:
    _title("VO, IVO and HIVO membership (target nearly dead ahead, closing)")
    p, v_r, v_o, r = (-20.0, 200.0), (0.0, 5.0), (0.0, -5.0), 30.0
    print(f"p = {p} m, own velocity {v_r} m/s, target velocity {v_o} m/s, r = {r} m")
    print(f"{'candidate u (m/s)':>20} {'VO':>6} {'IVO':>6} {'HIVO':>6}  HIVO tests")
    hivo = g.VelocityObstacle.hivo(p, v_r, v_o, r)
    for u in [(0.0, 5.0), (1.0, 5.0), (2.0, 5.0), (-2.0, 5.0), (-4.0, 5.0), (0.0, -1.0)]:
        flags = [g.in_vo(u, p, v_o, r), g.in_ivo(u, p, v_r, v_o, r), g.in_hivo(u, p, v_r, v_o, r)]
        marks = " ".join(f"{'in' if f else '-':>6}" for f in flags)
        print(f"{u!s:>20} {marks}  {hivo.selected(u)}")
    print("A velocity in the VO but not the IVO is safe only if the target reciprocates.")


def safety_radius() -> None:
    _title("Safety distance (eq. 4) and adaptive radius (eqs. 6-7)")
    r_or, v_or, t, a_o = 30.0, 10.0, 5.0, 0.5
    ds = g.d_safe(r_or, v_or, t, a_o)
    print(f"d_safe(r_or={r_or}, v_or={v_or}, T={t}, a_O_max={a_o}) = {ds:.2f} m")
    print(f"{'d_RO (m)':>9} {'d_c (m)':>8} {'t_c (s)':>8} {'r_safe (m)':>11}")
    for d_ro, t_c in [(2000.0, math.inf), (500.0, 60.0), (150.0, 12.0), (60.0, 2.0), (30.0, 0.0)]:
        d_c = g.collision_distance(d_ro, r_or)
        radius = g.adaptive_safety_radius(r_or, ds, d_c, t_c, t)
        print(f"{d_ro:9.0f} {d_c:8.0f} {_num(t_c, 1):>8} {radius:11.2f}")
    print(f"far and slow -> r_or = {r_or}; close and fast -> d_safe = {ds:.2f}")


def vcs_example() -> g.Vcs:
    _title("Velocity change space")
    vcs = g.Vcs.from_limits(
        heading=math.pi / 2, speed=5.0, speed_min=1.0, speed_max=8.0, accel_max=0.5,
        decel_max=1.0, yaw_rate_max=math.radians(10), dt=3.0,
    )  # fmt: skip
    print(
        f"heading north at 5 m/s, 3 s ahead: speeds [{vcs.speed_lo}, {vcs.speed_hi}] m/s, "
        f"headings 90 +- {math.degrees(vcs.half_width):.0f} deg"
    )
    for u in [(0.0, 5.0), (0.0, 7.0), (4.0, 3.0)]:
        print(f"  u = {u}: admissible {vcs.contains(u)}, nearest admissible {_vec(vcs.project(u))}")
    samples = vcs.sample(np.random.default_rng(7), 1000)
    print(f"  1000 seeded samples, all admissible: {bool(vcs.contains_batch(samples).all())}")
    return vcs


def selection(vcs: g.Vcs) -> None:
    _title("Safe-velocity selection")
    own_v = (0.0, 5.0)
    cases = {
        "head-on: target 400 m ahead, 10 m to port, heading south at 5 m/s": (
            (-10.0, 400.0),
            (0.0, -5.0),
        ),
        "crossing: target 300 m east and 300 m north, heading west at 5 m/s": (
            (300.0, 300.0),
            (-5.0, 0.0),
        ),
    }
    r, horizon = 50.0, 120.0
    print(f"own ship heading north at 5 m/s; VO with r = {r} m, horizon {horizon} s")
    print("(geometry only: the nearest safe velocity, whichever side; COLREG is the shield's job)")
    for name, (p, v_o) in cases.items():
        obstacle = g.VelocityObstacle.vo(p, v_o, r=r, horizon=horizon)
        u, report = g.safe_velocity(own_v, vcs, [obstacle])
        _, dcpa_cmd = g.cpa(p, np.subtract(own_v, v_o))
        _, dcpa = g.cpa(p, u - np.asarray(v_o))
        print(name)
        print(f"  command {own_v}: ttc {_num(report.min_ttc_command, 1)} s, dcpa {dcpa_cmd:.1f} m")
        print(
            f"  chosen {_vec(u)} m/s: speed {np.hypot(*u):.2f} m/s, "
            f"heading {_heading_deg(u):.1f} deg, dcpa {dcpa:.1f} m"
        )
        print(
            f"  intervened={report.intervened} correction={report.correction:.3f} m/s "
            f"infeasible={report.infeasible} command_admissible={report.command_admissible}"
        )


def main() -> None:
    print(f"searoom {searoom.__version__}: velocity-obstacle geometry, worked examples")
    print("x east, y north; p = p_O - p_R, v = v_R - v_O, r = r_R + r_O")
    ttc_cpa_table()
    cones()
    membership()
    safety_radius()
    selection(vcs_example())


if __name__ == "__main__":
    main()
