"""searoom.geometry against closed forms and the worked examples of the notes."""

import itertools
import math

import numpy as np
import oracle
import pytest

from searoom import geometry as g
from searoom.exceptions import InvalidArgumentError

INF = math.inf

# The notes' table, all with r = 2: p, v, ttc, tcpa, dcpa (None where the notes leave it open).
TABLE = [
    ((10, 0), (2, 0), 4.0, 5.0, 0.0),
    ((10, 1), (2, 0), 4.133975, 5.0, 1.0),
    ((10, 3), (2, 0), INF, 5.0, 3.0),
    ((1.5, 0), (2, 0), 0.0, None, None),
    ((10, 0), (0, 0), INF, 0.0, 10.0),
    ((10, 0), (-1, 0), INF, -10.0, 10.0),
]


@pytest.mark.parametrize(("p", "v", "ttc", "tcpa", "dcpa"), TABLE)
def test_notes_table(p, v, ttc, tcpa, dcpa):
    p, v = np.array(p, dtype=float), np.array(v, dtype=float)
    got = g.time_to_collision(p, v, 2.0)
    assert isinstance(got, float)
    if math.isinf(ttc):
        assert got == INF
    else:
        assert got == pytest.approx(ttc, abs=1e-6)
    t, d = g.cpa(p, v)
    if tcpa is not None:
        assert (t, d) == pytest.approx((tcpa, dcpa), abs=1e-12)


def test_table_batched_equals_scalar():
    p = np.array([row[0] for row in TABLE], dtype=float)
    v = np.array([row[1] for row in TABLE], dtype=float)
    ttc = g.time_to_collision_batch(p, v, 2.0)
    assert ttc.shape == (len(TABLE),) and ttc.dtype == np.float64
    assert ttc.tolist() == [g.time_to_collision(a, b, 2.0) for a, b in zip(p, v, strict=True)]
    tcpa, dcpa = g.cpa_batch(p, v)
    assert list(zip(tcpa.tolist(), dcpa.tolist(), strict=True)) == [
        g.cpa(a, b) for a, b in zip(p, v, strict=True)
    ]
    # Per-row radii are used per row.
    r = np.array([2.0, 0.5, 3.5, 2.0, 1.0, 1.0])
    assert g.time_to_collision_batch(p, v, r).tolist() == [
        g.time_to_collision(a, b, c) for a, b, c in zip(p, v, r, strict=True)
    ]


def test_vectors_as_sequences_and_arrays():
    expected = g.time_to_collision((10, 1), (2, 0), 2)
    for p in ([10, 1], (10.0, 1.0), np.array([10, 1]), np.array([10, 1], dtype=np.float32)):
        assert g.time_to_collision(p, np.array([2.0, 0.0]), 2) == expected
    assert g.time_to_collision_batch([[10, 1]], [[2, 0]], 2).tolist() == [expected]
    assert g.time_to_collision_batch(
        np.array([[10, 1]], dtype=np.int32), np.array([[2, 0]], dtype=np.float32), np.int64(2)
    ).tolist() == [expected]


def test_empty_batches():
    empty = np.zeros((0, 2))
    assert g.time_to_collision_batch(empty, empty, 1.0).shape == (0,)
    tcpa, dcpa = g.cpa_batch(empty, empty)
    assert tcpa.shape == dcpa.shape == (0,)
    assert g.vo_contains_batch(empty, (10, 0), (0, 0), 1.0).shape == (0,)


def test_batched_outputs_are_fresh_arrays():
    p = np.array([[10.0, 1.0], [10.0, 0.0]])
    v = np.array([[2.0, 0.0], [2.0, 0.0]])
    a = g.time_to_collision_batch(p, v, 2.0)
    b = g.time_to_collision_batch(p, v, 2.0)
    a[:] = -1
    assert b.tolist() == g.time_to_collision_batch(p, v, 2.0).tolist()


def test_min_distance_and_relative():
    assert g.min_distance((10, 1), (2, 0)) == pytest.approx(1.0)
    assert g.min_distance((10, 1), (2, 0), horizon=2.0) == pytest.approx(math.hypot(6, 1))
    p, v = g.relative(p_own=(1, 2), v_own=(3, 4), p_obs=(11, 3), v_obs=(1, 4))
    assert p.tolist() == [10.0, 1.0] and v.tolist() == [2.0, 0.0]


def test_cone_legs_and_half_angle():
    c = g.Cone.rcc((10, 0), 5)
    assert c.half_angle == pytest.approx(math.radians(30))
    assert c.left_leg == pytest.approx([math.sqrt(3) / 2, 0.5])
    assert c.right_leg == pytest.approx([math.sqrt(3) / 2, -0.5])
    assert c.apex.tolist() == [0.0, 0.0]
    assert c.cutoff is None and not c.is_overlap
    # The leg formula of the notes for an arbitrary p.
    p, r = np.array([3.0, 7.0]), 2.5
    c = g.Cone.rcc(p, r)
    n2, ell = p @ p, math.sqrt(p @ p - r * r)
    left = np.array([p[0] * ell - p[1] * r, p[0] * r + p[1] * ell]) / n2
    right = np.array([p[0] * ell + p[1] * r, -p[0] * r + p[1] * ell]) / n2
    assert c.left_leg == pytest.approx(left) and c.right_leg == pytest.approx(right)
    # Left is counter-clockwise of the line of sight.
    det = lambda a, b: a[0] * b[1] - a[1] * b[0]  # noqa: E731
    assert det(p, c.left_leg) > 0 > det(p, c.right_leg)
    # A velocity along a leg grazes: not inside, and its closest approach is exactly r.
    graze = 3.0 * c.left_leg
    assert not c.contains(graze)
    assert g.cpa(p, graze)[1] == pytest.approx(r)
    assert c.contains(3.0 * p / np.linalg.norm(p))


def test_vo_is_rcc_shifted_by_obstacle_velocity():
    p, v_o, r = (40.0, 10.0), (-2.0, 1.0), 8.0
    vo, rcc = g.Cone.vo(p, v_o, r), g.Cone.rcc(p, r)
    assert vo.apex.tolist() == list(v_o)
    assert vo.left_leg == pytest.approx(rcc.left_leg)
    for u in [(1.0, 0.5), (0.0, 1.0), (3.0, 3.0), (-1.0, 1.2)]:
        assert vo.contains(u) == rcc.contains(np.subtract(u, v_o)) == g.in_vo(u, p, v_o, r)


def test_truncation_example():
    # p = (10, 0), r = 2, tau = 2 s: (4.5, 0) reaches the disc at 1.778 s, (3.5, 0) at 2.286 s.
    c = g.Cone.rcc((10, 0), 2, horizon=2.0)
    assert g.time_to_collision((10, 0), (4.5, 0), 2) == pytest.approx(16 / 9)
    assert g.time_to_collision((10, 0), (3.5, 0), 2) == pytest.approx(16 / 7)
    assert c.contains((4.5, 0)) and not c.contains((3.5, 0))
    assert g.in_vo((4.5, 0), (10, 0), (0, 0), 2, horizon=2.0)
    assert not g.in_vo((3.5, 0), (10, 0), (0, 0), 2, horizon=2.0)
    assert g.in_vo((3.5, 0), (10, 0), (0, 0), 2)  # untruncated: forbidden
    centre, radius = c.cutoff
    assert centre.tolist() == [5.0, 0.0] and radius == 1.0
    assert c.time_to_collision((3.5, 0)) == pytest.approx(16 / 7)


def test_ivo_apex_and_truncation_at_twice_the_horizon():
    p, v_r, v_o, r = (10.0, 0.0), (1.0, 2.0), (-1.0, 0.0), 2.0
    c = g.Cone.ivo(p, v_r, v_o, r, horizon=1.0)
    assert c.apex.tolist() == [0.0, 1.0]
    # Eq. 2: u is in the IVO exactly when 2u - v_r - v_o is in the RCC (here truncated at tau).
    rcc = g.Cone.rcc(p, r, horizon=1.0)
    for u in [(4.5, 1.0), (3.5, 1.0), (2.2, 1.0), (4.5, 1.6), (0.0, 0.0)]:
        w = 2 * np.asarray(u) - v_r - v_o
        assert c.contains(u) == rcc.contains(w) == g.in_ivo(u, p, v_r, v_o, r, horizon=1.0)
    # u - apex = (4.5, 0) has ttc 1.78 s <= 2 tau: forbidden; (3.5, 0) has 2.29 s > 2 tau.
    assert g.in_ivo((4.5, 1.0), p, v_r, v_o, r, horizon=1.0)
    assert not g.in_ivo((3.5, 1.0), p, v_r, v_o, r, horizon=1.0)
    centre, radius = c.cutoff
    assert centre == pytest.approx([5.0, 1.0]) and radius == pytest.approx(1.0)


def test_hivo_switches_by_eq3_sign_test():
    # Relative velocity (0, 10) with the target slightly to port: v lies clockwise of p.
    p, v_r, v_o, r = (-20.0, 200.0), (0.0, 5.0), (0.0, -5.0), 30.0
    h = g.VelocityObstacle.hivo(p, v_r, v_o, r)
    assert h.kind == "hivo" and len(h.cones) == 2
    assert h.vo_cone.apex.tolist() == [0.0, -5.0] and h.ivo_cone.apex.tolist() == [0.0, 0.0]
    alpha = math.atan2(p[1], p[0])
    theta = math.atan2(v_r[1] - v_o[1], v_r[0] - v_o[0])
    for u in [(0.0, 5.0), (1.0, 5.0), (-2.0, 5.0), (-4.0, 5.0), (0.0, -1.0), (-1.0, 5.0)]:
        theta_new = math.atan2(u[1] - v_o[1], u[0] - v_o[0])
        expected = "vo" if (theta_new - alpha) * (theta - alpha) <= 0 else "ivo"
        assert h.selected(u) == expected
        cone = h.vo_cone if expected == "vo" else h.ivo_cone
        assert h.contains(u) == cone.contains(u) == g.in_hivo(u, p, v_r, v_o, r)
    # (-2, 5) crosses the line of sight: the full VO applies and forbids it, the IVO would not.
    assert g.in_hivo((-2.0, 5.0), p, v_r, v_o, r) and not g.in_ivo((-2.0, 5.0), p, v_r, v_o, r)
    # On the line of sight the relative velocity itself selects the VO (eq. 3's "<= 0").
    head_on = g.VelocityObstacle.hivo((0.0, 200.0), v_r, v_o, r)
    assert head_on.selected((0.3, 5.0)) == "vo" and head_on.selected((-0.3, 5.0)) == "vo"


def test_velocity_obstacle_constructors_agree():
    args = ((30.0, 40.0), (1.0, 2.0), (-1.0, 0.5), 10.0, 25.0)
    for kind in ("vo", "ivo", "hivo"):
        a = g.VelocityObstacle(kind, *args)
        b = (
            getattr(g.VelocityObstacle, kind)(*args)
            if kind != "vo"
            else g.VelocityObstacle.vo(args[0], args[2], args[3], args[4])
        )
        assert a.kind == b.kind == kind
        for u in [(0.0, 0.0), (1.0, 1.0), (0.5, 2.5), (-2.0, 1.0)]:
            assert a.contains(u) == b.contains(u)
            assert a.time_to_collision(u) == b.time_to_collision(u)
    assert g.VelocityObstacle("vo", *args).ivo_cone is None
    assert g.VelocityObstacle("ivo", *args).vo_cone is None
    assert "hivo" in repr(g.VelocityObstacle("hivo", *args))


def test_overlap_and_degenerate_cones():
    # Overlapping discs: the cone is the half-plane of closing velocities.
    c = g.Cone.vo((1.0, 0.0), (0.0, 0.0), 2.0)
    assert c.is_overlap and c.left_leg is None and c.half_angle is None
    assert c.contains((0.5, 3.0)) and not c.contains((-0.5, 3.0)) and not c.contains((0.0, 3.0))
    assert g.time_to_collision((1.0, 0.0), (0.5, 3.0), 2.0) == 0.0
    # p = 0, r = 0 and a zero horizon forbid nothing.
    for cone in (g.Cone.rcc((0, 0), 2), g.Cone.rcc((10, 0), 0), g.Cone.rcc((10, 0), 2, 0.0)):
        assert not any(cone.contains(u) for u in [(1, 0), (5, 0), (100, 0), (0, 0)])


def test_batched_membership_agrees_with_scalar():
    rng = np.random.default_rng(3)
    u = rng.uniform(-6, 6, (200, 2))
    p = rng.uniform(-50, 50, (200, 2))
    v_r = rng.uniform(-5, 5, (200, 2))
    v_o = rng.uniform(-5, 5, (200, 2))
    r = rng.uniform(0, 20, 200)
    tau = np.where(rng.random(200) < 0.5, np.inf, rng.uniform(0, 30, 200))
    vo = g.vo_contains_batch(u, p, v_o, r, tau)
    ivo = g.ivo_contains_batch(u, p, v_r, v_o, r, tau)
    hivo = g.hivo_contains_batch(u, p, v_r, v_o, r, tau)
    assert vo.dtype == np.bool_ and vo.shape == (200,)
    for i in range(200):
        assert vo[i] == g.in_vo(u[i], p[i], v_o[i], r[i], tau[i])
        assert ivo[i] == g.in_ivo(u[i], p[i], v_r[i], v_o[i], r[i], tau[i])
        assert hivo[i] == g.in_hivo(u[i], p[i], v_r[i], v_o[i], r[i], tau[i])
    assert vo.any() and not vo.all()
    # Broadcasting: many velocities against one obstacle.
    one = g.vo_contains_batch(u, (20.0, 0.0), (1.0, 0.0), 5.0)
    assert one.tolist() == [g.in_vo(x, (20.0, 0.0), (1.0, 0.0), 5.0) for x in u]


def test_d_safe_and_collision_distance():
    assert g.d_safe(30.0, 10.0, 5.0, 0.5) == pytest.approx(30 + 50 + 6.25)
    assert g.d_safe(3.0, 0.0, 0.0, 0.0) == 3.0
    assert g.collision_distance(100.0, 30.0) == 70.0
    assert g.collision_distance(10.0, 30.0) == -20.0


def test_adaptive_radius_limits_and_monotonicity():
    r_or, ds, t = 30.0, 86.25, 5.0
    far = g.adaptive_safety_radius(r_or, ds, 1e6, INF, t)
    close = g.adaptive_safety_radius(r_or, ds, 0.0, 0.0, t)
    assert far == pytest.approx(r_or) and close == pytest.approx(ds)
    radii = [g.adaptive_safety_radius(r_or, ds, d_c, d_c / 10, t) for d_c in (0, 10, 50, 200)]
    assert all(a > b for a, b in itertools.pairwise(radii))
    assert all(r_or <= x <= ds for x in radii)
    # Overlap (negative d_c) counts as contact.
    assert g.adaptive_safety_radius(r_or, ds, -5.0, 0.0, t) == pytest.approx(ds)
    # d_safe below r_or: the radius is r_or.
    assert g.adaptive_safety_radius(r_or, 10.0, 0.0, 0.0, t) == r_or
    a = g.AdaptiveRadius(k_df=2.0, k_tf=0.5)
    assert (a.k_df, a.k_tf) == (2.0, 0.5)
    expected = r_or + (ds - r_or) * 0.5 * (math.exp(-2.0 * 40 / ds) + math.exp(-0.5 * 3 / t))
    assert a.radius(r_or, ds, 40.0, 3.0, t) == pytest.approx(expected)
    assert g.adaptive_safety_radius(r_or, ds, 40.0, 3.0, t, k_df=2.0, k_tf=0.5) == a.radius(
        r_or, ds, 40.0, 3.0, t
    )


def test_vcs_from_limits():
    vcs = g.Vcs.from_limits(
        heading=math.pi / 2, speed=5.0, speed_min=1.0, speed_max=8.0, accel_max=0.5,
        decel_max=1.0, yaw_rate_max=math.radians(10), dt=3.0,
    )  # fmt: skip
    assert (vcs.speed_lo, vcs.speed_hi) == pytest.approx((2.0, 6.5))
    assert vcs.half_width == pytest.approx(math.radians(30))
    assert vcs.heading == pytest.approx(math.pi / 2) and not vcs.is_full_circle
    assert vcs.center.tolist() == [0.0, 0.0]
    assert vcs.contains((0, 5)) and not vcs.contains((0, 7)) and not vcs.contains((0, 1))
    assert not vcs.contains((5, 0))
    assert vcs.project((0, 7)).tolist() == pytest.approx([0.0, 6.5])
    assert vcs.velocity(4.0).tolist() == pytest.approx([0.0, 4.0])
    # Speed bounds clip at the vessel's limits; a current shifts the whole sector.
    slow = g.Vcs.from_limits(0.0, 1.2, 1.0, 8.0, 0.5, 1.0, 0.1, 3.0, current=(0.5, -0.5))
    assert (slow.speed_lo, slow.speed_hi) == pytest.approx((1.0, 2.7))
    assert slow.center.tolist() == [0.5, -0.5]
    assert slow.contains((2.5, -0.5)) and not slow.contains((2.5, 1.0))


def test_vcs_explicit_bounds_sampling_and_boundary():
    vcs = g.Vcs(heading=0.3, half_width=0.5, speed_lo=1.0, speed_hi=4.0, center=(0.2, 0.1))
    rng = np.random.default_rng(11)
    samples = vcs.sample(rng, 2000)
    assert samples.shape == (2000, 2)
    assert vcs.contains_batch(samples).all() and oracle.admissible(samples, vcs).all()
    # Same seed, same samples; one draw without n gives a single (2,) velocity.
    assert np.array_equal(samples, vcs.sample(np.random.default_rng(11), 2000))
    assert vcs.sample(np.random.default_rng(1)).shape == (2,)
    # Uniform over the area: speed^2 is uniform on [lo^2, hi^2], so about half the samples have
    # speed below sqrt((1 + 16) / 2).
    speed = np.linalg.norm(samples - vcs.center, axis=1)
    assert 0.45 < np.mean(speed < math.sqrt(8.5)) < 0.55
    # Given uniforms: corners of the unit square map to the sector's corners.
    corners = vcs.sample(np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 0.5]]))
    assert corners[0] == pytest.approx(
        vcs.center + 1.0 * np.array([math.cos(-0.2), math.sin(-0.2)])
    )
    assert corners[1] == pytest.approx(vcs.center + 4.0 * np.array([math.cos(0.8), math.sin(0.8)]))
    assert vcs.sample((0.0, 0.5)) == pytest.approx(corners[2])
    boundary = vcs.boundary(32)
    assert boundary.shape == (64, 2)
    assert vcs.contains_batch(boundary).all()
    grid = vcs.grid(5, 7)
    assert grid.shape == (35, 2) and vcs.contains_batch(grid).all()
    full = g.Vcs(0.0, math.pi, 0.0, 2.0)
    assert full.is_full_circle and full.contains((-1.5, 0.0)) and full.contains((0.0, 0.0))


def test_safe_command_passes_unchanged():
    vcs = g.Vcs(math.pi / 2, 0.5, 1.0, 6.0)
    far = g.VelocityObstacle.vo((500.0, 0.0), (0.0, 5.0), 20.0, horizon=60.0)
    u, report = g.safe_velocity((0.0, 5.0), vcs, [far])
    assert u.tolist() == [0.0, 5.0]
    assert not report.intervened and report.correction == 0.0 and not report.infeasible
    assert report.command_admissible and report.min_ttc == report.min_ttc_command
    u, report = g.safe_velocity((0.0, 5.0), vcs, [])
    assert u.tolist() == [0.0, 5.0] and report.min_ttc == INF


def _check_selection(u, report, command, vcs, obstacles):
    assert np.isfinite(u).all() and vcs.contains(u) and oracle.admissible(u, vcs)
    assert report.correction == pytest.approx(np.linalg.norm(u - command))
    assert report.intervened == (report.correction > 0)
    if not report.infeasible:
        for kind, args in obstacles:
            assert oracle.outside(kind, u, *args)


def test_head_on_and_crossing_selection():
    vcs = g.Vcs.from_limits(math.pi / 2, 5.0, 1.0, 8.0, 0.5, 1.0, math.radians(10), 3.0)
    command = np.array([0.0, 5.0])
    scenes = {
        "head-on": ((-10.0, 400.0), (0.0, 5.0), (0.0, -5.0), 50.0, 120.0),
        "crossing": ((300.0, 300.0), (0.0, 5.0), (-5.0, 0.0), 50.0, 120.0),
    }
    for name, args in scenes.items():
        o = g.VelocityObstacle("vo", *args)
        assert o.contains(command), name
        u, report = g.safe_velocity(command, vcs, [o])
        _check_selection(u, report, command, vcs, [("vo", args)])
        assert report.intervened and not report.infeasible and report.command_admissible
        # The chosen velocity grazes the cone: its closest approach is the combined radius.
        p, _, v_o, r, _ = args
        assert g.cpa(p, u - np.asarray(v_o))[1] == pytest.approx(r, rel=1e-6)
        assert report.min_ttc > report.min_ttc_command
    # Target nearly dead ahead and a little to port: the nearest escape is to starboard.
    u, _ = g.safe_velocity(command, vcs, [g.VelocityObstacle("vo", *scenes["head-on"])])
    assert u[0] > 0


def test_infeasible_selection_maximises_min_ttc():
    # A slow, narrow VCS straight at a ship dead ahead: nothing admissible is safe.
    vcs = g.Vcs(math.pi / 2, math.radians(2), 4.0, 5.0)
    o = g.VelocityObstacle.vo((0.0, 60.0), (0.0, -5.0), 40.0)
    u, report = g.safe_velocity((0.0, 5.0), vcs, [o])
    assert report.infeasible and vcs.contains(u)
    grid = vcs.grid(30, 30)
    assert not oracle.outside("vo", grid, (0.0, 60.0), (0, 0), (0.0, -5.0), 40.0, INF).any()
    best = max(g.min_time_to_collision(x, [o]) for x in grid)
    assert report.min_ttc >= best - 1e-9
    assert report.min_ttc == pytest.approx(g.min_time_to_collision(u, [o]))


def test_reciprocity_ivo_needs_the_other_ship():
    # Two ships closing nearly head-on; each selects against the other's IVO.
    p_a, v_a, p_b, v_b, r = (
        np.array([0.0, 0.0]),
        (0.0, 5.0),
        np.array([5.0, 200.0]),
        (0.0, -5.0),
        20.0,
    )
    vcs_a, vcs_b = g.Vcs(math.pi / 2, math.pi, 0.0, 6.0), g.Vcs(-math.pi / 2, math.pi, 0.0, 6.0)
    u_a, _ = g.safe_velocity(v_a, vcs_a, [g.VelocityObstacle("ivo", p_b - p_a, v_a, v_b, r)])
    u_b, _ = g.safe_velocity(v_b, vcs_b, [g.VelocityObstacle("ivo", p_a - p_b, v_b, v_a, r)])
    # Both reciprocate: they pass at the combined radius.
    assert g.min_distance(p_b - p_a, u_a - u_b) >= r * (1 - 1e-6)
    # B keeps its velocity: A's IVO choice alone leads to a collision.
    assert g.min_distance(p_b - p_a, u_a - np.asarray(v_b)) < r * 0.9
    # A's VO choice is safe against the ship that keeps its velocity.
    u_vo, _ = g.safe_velocity(v_a, vcs_a, [g.VelocityObstacle("vo", p_b - p_a, v_a, v_b, r)])
    assert g.min_distance(p_b - p_a, u_vo - np.asarray(v_b)) >= r * (1 - 1e-6)


def test_report_is_frozen():
    vcs = g.Vcs(0.0, math.pi, 0.0, 3.0)
    _, report = g.safe_velocity((1.0, 0.0), vcs, [])
    with pytest.raises(AttributeError):
        report.intervened = True  # type: ignore[misc]


def test_selection_is_reentrant():
    """Obstacles from a generator that itself runs a selection (the native call iterates it)."""
    from searoom import _native

    vcs = g.Vcs(math.pi / 2, 0.5, 1.0, 6.0)
    o = g.VelocityObstacle.vo((0.0, 100.0), (0.0, -5.0), 20.0)
    expected = g.safe_velocity((0.0, 5.0), vcs, [o])[0]

    def obstacles():
        inner, _ = _native.safe_velocity((0.0, 5.0), vcs, [o, o])
        assert inner.tolist() == expected.tolist()
        yield o

    u, report = _native.safe_velocity((0.0, 5.0), vcs, obstacles())
    assert u.tolist() == expected.tolist() and report["intervened"]


MAX_MAGNITUDE = 1e12


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: g.time_to_collision((1e80, 0), (1e80, 0), 1.0), "p"),
        (lambda: g.time_to_collision((1e155, 0), (1, 0), 2e155), "p"),
        (lambda: g.in_vo((1, 0), (1e155, 0), (0, 0), 2e155), "p"),
        (lambda: g.cpa((1e154, 1e154), (0, 0)), "p"),
        (lambda: g.time_to_collision((1, 0), (0, -1e13), 1.0), "v"),
        (lambda: g.time_to_collision((1, 0), (1, 0), 1e13), "r"),
        (lambda: g.min_distance((1, 0), (1, 0), 1e13), "horizon"),
        (lambda: g.in_vo((1e13, 0), (1, 0), (0, 0), 1.0), "u"),
        (lambda: g.time_to_collision_batch([[1e300, 0]], [[1, 0]], [1.0]), "p"),
    ],
)
def test_inputs_beyond_the_magnitude_bound_are_rejected_by_name(call, name):
    """Large finite inputs once gave NaN, a wrong `False` or an infinite distance."""
    with pytest.raises(InvalidArgumentError, match=rf"`{name}` must be at most 1e12"):
        call()


def test_answers_at_the_magnitude_bound_are_exact():
    m = MAX_MAGNITUDE
    assert g.time_to_collision((m, 0), (m, 0), m) == 0.0
    assert g.time_to_collision((m, 0), (m, 0), m / 2) == 0.5
    assert g.in_vo((1, 0), (m, 0), (0, 0), m / 2)
    tcpa, dcpa = g.cpa((m, m), (0, 0))
    assert tcpa == 0.0 and math.isclose(dcpa, m * math.sqrt(2), rel_tol=1e-15)
    assert g.min_distance((m, 0), (-m, 0), m) == m
