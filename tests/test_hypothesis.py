"""Property tests of searoom.geometry from Python, checked against the numpy oracles."""

import math

import numpy as np
import oracle
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from searoom import geometry as g
from searoom.exceptions import InvalidArgumentError

INF = math.inf

coord = st.floats(-100, 100, allow_nan=False)
speed_coord = st.floats(-8, 8, allow_nan=False)
vec = st.tuples(coord, coord)
velocity = st.tuples(speed_coord, speed_coord)
radius = st.floats(0, 40)
horizon = st.one_of(st.just(INF), st.floats(0, 60))
kind = st.sampled_from(["vo", "ivo", "hivo"])

# Degenerate values mixed into the ordinary ones: zero vectors, zero radius and horizon, huge and
# tiny magnitudes.
edge = st.sampled_from([0.0, -0.0, 1e-300, 1e-12, 1e12, 5e-324])
edge_coord = st.one_of(edge, coord)
edge_vec = st.tuples(edge_coord, edge_coord)


@st.composite
def vcs_strategy(draw):
    heading = draw(st.floats(-math.pi, math.pi))
    half_width = draw(st.one_of(st.just(math.pi), st.floats(0, math.pi)))
    lo = draw(st.floats(0, 8))
    hi = draw(st.floats(lo, 10))
    center = draw(st.one_of(st.just((0.0, 0.0)), st.tuples(*[st.floats(-1, 1)] * 2)))
    return g.Vcs(heading, half_width, lo, hi, center=center)


@st.composite
def scene(draw):
    """A VCS, a command and up to four obstacles around own ship moving at v_r."""
    vcs = draw(vcs_strategy())
    v_r = draw(velocity)
    command = draw(st.tuples(*[st.floats(-12, 12)] * 2))
    obstacles = []
    for _ in range(draw(st.integers(0, 4))):
        args = (draw(vec), v_r, draw(velocity), draw(radius), draw(horizon))
        obstacles.append((draw(kind), args))
    return vcs, command, obstacles


def _build(obstacles):
    return [g.VelocityObstacle(k, *a) for k, a in obstacles]


@given(scene())
def test_safe_velocity_is_admissible_and_outside_every_cone(s):
    vcs, command, obstacles = s
    u, report = g.safe_velocity(command, vcs, _build(obstacles))
    assert u.shape == (2,) and np.isfinite(u).all()
    assert vcs.contains(u) and oracle.admissible(u, vcs)
    assert math.isclose(report.correction, float(np.linalg.norm(u - command)), abs_tol=1e-12)
    assert report.intervened == (report.correction > 0)
    assert report.command_admissible == vcs.contains(command)
    assert not math.isnan(report.min_ttc) and not math.isnan(report.min_ttc_command)
    if not report.infeasible:
        for k, args in obstacles:
            assert oracle.outside(k, u, *args), (k, args, u)


@given(scene())
def test_safe_velocity_is_nearest_on_a_dense_grid(s):
    """No grid velocity that is admissible and clearly outside every cone is nearer the command
    than the selection's answer; if one exists, the selection must not report infeasible."""
    vcs, command, obstacles = s
    _, report = g.safe_velocity(command, vcs, _build(obstacles))
    grid = vcs.grid(24, 48)
    ok = oracle.admissible(grid, vcs)
    for k, args in obstacles:
        ok &= oracle.clearly_outside(k, grid, *args)
    if ok.any():
        assert not report.infeasible
        nearest = np.linalg.norm(grid[ok] - np.asarray(command), axis=1).min()
        assert report.correction <= nearest + 1e-6 * (1 + nearest)


@given(scene())
def test_safe_velocity_is_idempotent(s):
    vcs, command, obstacles = s
    built = _build(obstacles)
    u, report = g.safe_velocity(command, vcs, built)
    assume(not report.infeasible)
    again, second = g.safe_velocity(u, vcs, built)
    assert np.allclose(again, u, rtol=0, atol=1e-9 * (1 + np.abs(u).max()))
    assert not second.infeasible


@given(
    hnp.arrays(np.float64, (st.integers(0, 30).map(lambda n: (n, 2))), elements=coord),
    st.data(),
)
def test_batches_equal_scalars(p, data):
    n = len(p)
    v = data.draw(hnp.arrays(np.float64, (n, 2), elements=speed_coord))
    r = data.draw(hnp.arrays(np.float64, (n,), elements=radius))
    ttc = g.time_to_collision_batch(p, v, r)
    assert ttc.tolist() == [g.time_to_collision(p[i], v[i], r[i]) for i in range(n)]
    tcpa, dcpa = g.cpa_batch(p, v)
    assert list(zip(tcpa.tolist(), dcpa.tolist(), strict=True)) == [
        g.cpa(p[i], v[i]) for i in range(n)
    ]
    u = data.draw(hnp.arrays(np.float64, (n, 2), elements=speed_coord))
    v_r = data.draw(hnp.arrays(np.float64, (n, 2), elements=speed_coord))
    tau = data.draw(hnp.arrays(np.float64, (n,), elements=st.floats(0, 60)))
    for k, fn, scalar in [
        ("vo", lambda: g.vo_contains_batch(u, p, v, r, tau), None),
        ("ivo", lambda: g.ivo_contains_batch(u, p, v_r, v, r, tau), g.in_ivo),
        ("hivo", lambda: g.hivo_contains_batch(u, p, v_r, v, r, tau), g.in_hivo),
    ]:
        got = fn().tolist()
        if k == "vo":
            want = [g.in_vo(u[i], p[i], v[i], r[i], tau[i]) for i in range(n)]
        else:
            want = [scalar(u[i], p[i], v_r[i], v[i], r[i], tau[i]) for i in range(n)]
        assert got == want


@given(vec, velocity, st.floats(0.1, 40), horizon)
def test_ttc_beyond_horizon_means_clear_within_it(p, v, r, tau):
    assume(math.hypot(*p) > r)
    ttc = g.time_to_collision(p, v, r)
    d = oracle.min_distance(p, v, tau)
    if ttc > tau or ttc == INF:
        assert d >= r * (1 - 1e-9)
    else:
        assert d <= r * (1 + 1e-9)
    if math.isfinite(ttc):
        # At ttc the discs touch.
        gap = math.hypot(p[0] - ttc * v[0], p[1] - ttc * v[1])
        assert math.isclose(gap, r, rel_tol=1e-6, abs_tol=1e-9)


@given(vec, velocity, radius, horizon, kind, velocity, velocity)
def test_cone_membership_matches_the_definition(p, v_o, r, tau, k, v_r, u):
    pen = oracle.penetration(k, u, p, v_r, v_o, r, tau, closure=False)
    scale = 1e-9 * (1 + math.hypot(*p))
    assume(abs(pen) > scale)  # away from the boundary, where rounding decides
    if k == "hivo":
        # Away from the line of sight too, unless it is exactly on it (then eq. 3 picks the VO).
        s = p[0] * (u[1] - v_o[1]) - p[1] * (u[0] - v_o[0])
        assume(s == 0 or abs(s) > 1e-9 * (1 + math.hypot(*p)) * (1 + math.hypot(*u)))
    o = g.VelocityObstacle(k, p, v_r, v_o, r, tau)
    assert o.contains(u) == (pen > 0)


@given(vec, radius, horizon, st.floats(0, 10), st.floats(0, 60))
def test_larger_radius_or_horizon_never_shrinks_the_cone(p, r, tau, dr, dtau):
    u = np.random.default_rng(0).uniform(-8, 8, (64, 2))
    small = g.vo_contains_batch(u, p, (0.0, 0.0), r, tau)
    assert not (small & ~g.vo_contains_batch(u, p, (0.0, 0.0), r + dr, tau)).any()
    assert not (small & ~g.vo_contains_batch(u, p, (0.0, 0.0), r, tau + dtau)).any()


@given(edge_vec, edge_vec, st.one_of(edge, radius), st.one_of(edge, horizon), kind, edge_vec)
def test_degenerate_inputs_give_no_nan(p, v, r, tau, k, u):
    assert not math.isnan(g.time_to_collision(p, v, r))
    tcpa, dcpa = g.cpa(p, v)
    assert math.isfinite(tcpa) and math.isfinite(dcpa)
    assert not math.isnan(g.min_distance(p, v, tau))
    o = g.VelocityObstacle(k, p, v, (0.0, 0.0), r, tau)
    o.contains(u)
    assert not math.isnan(o.time_to_collision(u))
    for cone in o.cones:
        for leg in (cone.left_leg, cone.right_leg):
            assert leg is None or np.isfinite(leg).all()
        assert cone.half_angle is None or math.isfinite(cone.half_angle)
    vcs = g.Vcs(0.0, math.pi, 0.0, 5.0)
    chosen, report = g.safe_velocity(u, vcs, [o])
    assert np.isfinite(chosen).all() and vcs.contains(chosen)
    assert not math.isnan(report.min_ttc)


# The whole accepted range: 0, the bound, and every decade from the smallest normal numbers up.
MAX_MAGNITUDE = 1e12
magnitude = st.one_of(
    st.just(0.0),
    st.just(MAX_MAGNITUDE),
    st.builds(
        lambda m, e: min(m * 10.0**e, MAX_MAGNITUDE), st.floats(1, 10), st.integers(-300, 11)
    ),
)
signed = st.builds(lambda m, neg: -m if neg else m, magnitude, st.booleans())
any_vec = st.tuples(signed, signed)


def _pow2(*xs):
    m = max(abs(x) for x in xs)
    return 1.0 if m == 0 else 2.0 ** math.ceil(math.log2(m))


@given(any_vec, any_vec, magnitude)
def test_closed_forms_over_the_whole_accepted_range(p, v, r):
    """Defined everywhere in range, and where the motion clearly enters the disc, the discs
    touch at the time to collision (judged on inputs rescaled by powers of two, exactly)."""
    ttc = g.time_to_collision(p, v, r)
    assert ttc >= 0
    tcpa, dcpa = g.cpa(p, v)
    assert math.isfinite(tcpa) and math.isfinite(dcpa)
    s = _pow2(p[0], p[1], r)
    assert dcpa / s <= math.hypot(p[0] / s, p[1] / s) * (1 + 1e-12) + 1e-300
    assert math.isfinite(g.min_distance(p, v, MAX_MAGNITUDE))
    if 0 < ttc < INF:
        k = _pow2(*v)
        t = ttc * k / s  # the time in the rescaled units
        gap = math.hypot(p[0] / s - t * v[0] / k, p[1] / s - t * v[1] / k)
        assert abs(gap - r / s) <= 1e-6


@given(any_vec, any_vec, any_vec, magnitude, st.one_of(st.just(INF), magnitude))
def test_cones_over_the_whole_accepted_range(u, p, v_o, r, tau):
    inside = g.in_vo(u, p, v_o, r, tau)
    assert isinstance(inside, bool)
    for k in ("vo", "ivo", "hivo"):
        o = g.VelocityObstacle(k, p, u, v_o, r, tau)
        o.contains(u)
        assert not math.isnan(o.time_to_collision(u))


@given(st.floats(1e12, 1.7e308).filter(lambda x: x > MAX_MAGNITUDE), st.integers(0, 2))
def test_beyond_the_accepted_range_is_rejected_by_name(big, which):
    args = [(1.0, 2.0), (1.0, 2.0), 1.0]
    args[which] = (big, 0.0) if which < 2 else big
    with pytest.raises(InvalidArgumentError, match=f"`{'pvr'[which]}` must be at most 1e12"):
        g.time_to_collision(*args)
