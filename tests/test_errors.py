"""Bad input raises InvalidArgumentError (also a ValueError and a SearoomError) with a message
naming the argument; a Rust panic surfaces as InternalError instead of killing the interpreter."""

import math

import numpy as np
import pytest

import searoom
from searoom import _native, exceptions
from searoom import geometry as g
from searoom.exceptions import InternalError, InvalidArgumentError, SearoomError

NAN, INF = math.nan, math.inf


def test_exception_classes_are_the_native_ones():
    assert exceptions.InvalidArgumentError is _native.InvalidArgumentError
    assert exceptions.InternalError is _native.InternalError
    assert exceptions.SearoomError is _native.SearoomError
    assert searoom.InvalidArgumentError is _native.InvalidArgumentError
    assert issubclass(InvalidArgumentError, SearoomError) and issubclass(
        InvalidArgumentError, ValueError
    )
    assert issubclass(InternalError, SearoomError) and issubclass(InternalError, RuntimeError)
    assert not issubclass(InternalError, ValueError)
    assert not issubclass(InvalidArgumentError, RuntimeError)
    assert SearoomError.__mro__[1] is Exception
    assert InvalidArgumentError.__module__ == "searoom._native"


def _raises(fn, *args, match, **kwargs):
    """The call raises InvalidArgumentError, catchable as ValueError and as SearoomError."""
    for cls in (InvalidArgumentError, ValueError, SearoomError):
        with pytest.raises(cls, match=match) as info:
            fn(*args, **kwargs)
        assert type(info.value) is InvalidArgumentError


@pytest.mark.parametrize(
    ("fn", "args", "match"),
    [
        (g.time_to_collision, ((NAN, 0), (1, 0), 1), "`p` must be finite"),
        (g.time_to_collision, ((1, 0), (INF, 0), 1), "`v` must be finite"),
        (g.time_to_collision, ((1, 0), (1, 0), -1), r"`r` must be non-negative \(got -1\)"),
        (g.time_to_collision, ((1, 0), (1, 0), NAN), "`r` must be finite"),
        (g.time_to_collision, ((1, 0), (1, 0), INF), "`r` must be finite"),
        (g.cpa, ((1, 0), (NAN, 0)), "`v` must be finite"),
        (g.min_distance, ((1, 0), (1, 0), -2.0), "`horizon` must be non-negative"),
        (g.min_distance, ((1, 0), (1, 0), NAN), "`horizon` must be finite"),
        (g.in_vo, ((1, 0), (10, 0), (0, 0), 2, -1.0), "`horizon` must be non-negative"),
        (g.in_vo, ((NAN, 0), (10, 0), (0, 0), 2), "`u` must be finite"),
        (g.in_ivo, ((1, 0), (10, 0), (INF, 0), (0, 0), 2), "`v_r` must be finite"),
        (g.in_hivo, ((1, 0), (10, 0), (0, 0), (0, 0), -2), "`r` must be non-negative"),
        (g.d_safe, (1.0, -1.0, 1.0, 1.0), "`v_or` must be non-negative"),
        (g.d_safe, (1.0, 1.0, INF, 1.0), "`t` must be finite"),
        (g.collision_distance, (-1.0, 1.0), "`d_ro` must be non-negative"),
        (g.adaptive_safety_radius, (1.0, 2.0, 1.0, 1.0, 0.0), "`t`: must be > 0"),
        (g.adaptive_safety_radius, (1.0, 2.0, NAN, 1.0, 1.0), "`d_c` must be finite"),
        (g.relative, ((0, 0), (0, 0), (NAN, 0), (0, 0)), "`p_obs` must be finite"),
    ],
)
def test_rejected_values(fn, args, match):
    _raises(fn, *args, match=match)


@pytest.mark.parametrize(
    ("value", "match"),
    [
        ((1.0, 2.0, 3.0), r"shape \(2,\), got shape \(3,\)"),
        ([[1.0, 2.0]], r"shape \(2,\), got shape \(1, 2\)"),
        (np.zeros((2, 1)), r"shape \(2,\), got shape \(2, 1\)"),
        (5.0, r"shape \(2,\), got shape \(\)"),
        ("ab", "integers or floats, got dtype <U2"),
        (np.array([1 + 2j, 3]), "integers or floats, got dtype complex128"),
        (np.array([True, False]), "integers or floats, got dtype bool"),
        ([1.0, None], "integers or floats, got dtype object"),
        ([[1.0, 2.0], [3.0]], "`p` is not an array of numbers"),
    ],
)
def test_rejected_vectors(value, match):
    _raises(g.time_to_collision, value, (1.0, 0.0), 1.0, match=match)


@pytest.mark.parametrize("value", ["2", None, True, np.array([2.0]), 1 + 0j])
def test_rejected_scalars(value):
    _raises(g.time_to_collision, (10, 0), (1, 0), value, match="`r` must be a real number")


def test_rejected_batches():
    p, v = np.zeros((3, 2)), np.ones((3, 2))
    _raises(
        g.time_to_collision_batch, np.zeros((3, 3)), v, 1.0, match=r"`p` must have shape \(n, 2\)"
    )
    _raises(g.cpa_batch, p, np.zeros(3), match=r"`v` must have shape \(n, 2\), got shape \(3,\)")
    _raises(g.cpa_batch, p, np.ones((4, 2)), match="`v` has 4 rows but `p` has 3")
    _raises(
        g.time_to_collision_batch,
        p,
        v,
        np.ones(4),
        match=r"`r` must be a scalar or have shape \(3,\)",
    )
    _raises(g.time_to_collision_batch, p, v, -1.0, match="row 0: `r` must be non-negative")
    bad = p.copy()
    bad[1, 0] = NAN
    _raises(g.cpa_batch, bad, v, match="row 1: `p` must be finite")
    _raises(g.cpa_batch, p.astype(np.complex64), v, match="dtype complex64")
    _raises(g.vo_contains_batch, np.ones((3, 2)), np.ones((4, 2)), (0, 0), 1.0, match="broadcast")
    _raises(g.vo_contains_batch, np.ones((3, 3)), (1, 0), (0, 0), 1.0, match=r"\(2,\) or \(n, 2\)")
    _raises(g.hivo_contains_batch, (1, 0), (5, 0), (0, 0), (0, 0), [1.0, -1.0], match="row 1: `r`")


def test_native_batches_are_strict():
    """The native module takes float64 C-contiguous arrays only and says how to fix the rest."""
    p, v = np.zeros((3, 2)), np.ones((3, 2))
    _raises(
        _native.cpa_batch,
        p.astype(np.float32),
        v,
        match="`p` must have dtype float64, got an array of shape \\(3, 2\\) and dtype float32",
    )
    _raises(_native.cpa_batch, np.zeros((3, 4))[:, ::2], v, match="`p` must be C-contiguous")
    _raises(_native.cpa_batch, p.tolist(), v, match="`p` must be a numpy array of shape \\(n, 2\\)")
    _raises(_native.cpa_batch, p.astype(">f8"), v, match="dtype float64")
    _raises(
        _native.time_to_collision_batch, p, v, np.ones((3, 1)), match=r"`r` must have shape \(n,\)"
    )
    _raises(
        _native.contains_batch, "rvo", p, p, p, p, np.ones(3), np.ones(3),
        match="`kind` must be 'vo', 'ivo' or 'hivo', got \"rvo\"",
    )  # fmt: skip
    _raises(_native.time_to_collision, (1.0, 2.0, 3.0), (1.0, 0.0), 1.0, match="length-2 sequence")
    _raises(_native.time_to_collision, np.zeros((2, 1)), (1.0, 0.0), 1.0, match="shape \\(2, 1\\)")
    _raises(_native.time_to_collision, "ab", (1.0, 0.0), 1.0, match="got a str")
    _raises(_native.time_to_collision, np.array([1 + 1j, 0]), (1.0, 0.0), 1.0, match="complex128")
    _raises(_native.time_to_collision, np.array(["1", "0"]), (1.0, 0.0), 1.0, match="dtype <U1")


def test_rejected_cones_and_classes():
    _raises(g.VelocityObstacle, "rvo", (1, 0), (0, 0), (0, 0), 1.0, match="`kind` must be")
    _raises(g.Cone.vo, (10, 0), (0, 0), 2.0, NAN, match="`horizon` must be finite")
    _raises(g.Cone.rcc, (10, 0), -2.0, match="`r` must be non-negative")
    c = g.Cone.rcc((10, 0), 2.0)
    _raises(c.contains, (NAN, 1.0), match="`u` must be finite")
    _raises(c.time_to_collision, (1.0, INF), match="`u` must be finite")
    _raises(g.AdaptiveRadius, 0.0, match="`k_df`: must be finite and > 0")
    _raises(g.AdaptiveRadius, 1.0, INF, match="`k_tf`: must be finite and > 0")
    _raises(g.Vcs, 0.0, 0.5, 3.0, 2.0, match="speed_lo must not exceed speed_hi")
    _raises(g.Vcs, NAN, 0.5, 1.0, 2.0, match="`heading` must be finite")
    _raises(g.Vcs, 0.0, -0.5, 1.0, 2.0, match="`half_width` must be non-negative")
    _raises(
        g.Vcs.from_limits,
        0.0,
        1.0,
        3.0,
        2.0,
        1.0,
        1.0,
        0.1,
        1.0,
        match="speed_min must not exceed speed_max",
    )
    _raises(
        g.Vcs.from_limits,
        0.0,
        1.0,
        1.0,
        2.0,
        1.0,
        1.0,
        0.1,
        -1.0,
        match="`dt` must be non-negative",
    )


def test_rejected_vcs_queries():
    vcs = g.Vcs(0.0, 0.5, 1.0, 2.0)
    _raises(vcs.contains, (NAN, 0.0), match="`u` must be finite")
    _raises(vcs.project, (1.0, INF), match="`u` must be finite")
    _raises(vcs.contains_batch, np.zeros((2, 2), dtype=np.float32), match="dtype float64")
    _raises(vcs.contains_batch, np.array([[0.0, NAN]]), match="row 0: `u` must be finite")
    _raises(vcs.sample, (0.5, 1.5), match=r"`uniforms` must lie in \[0, 1\]")
    _raises(vcs.sample, np.array([[0.5, NAN]]), match=r"`uniforms` must lie in \[0, 1\]")
    _raises(vcs.sample, (0.5, 0.5), 3, match="`n` is only used when `source` is a numpy Generator")
    _raises(vcs.sample, "xy", match="`uniforms` must be a pair")
    _raises(vcs.velocity, NAN, match="must be finite")


def test_rejected_selection_inputs():
    vcs = g.Vcs(0.0, 0.5, 1.0, 2.0)
    cone = g.Cone.rcc((10, 0), 2.0)
    _raises(g.safe_velocity, (NAN, 0.0), vcs, [], match="`command` must be finite")
    _raises(
        g.safe_velocity,
        (1.0, 0.0),
        vcs,
        [cone],
        match=r"`obstacles\[0\]` must be a VelocityObstacle, got a Cone",
    )
    _raises(g.safe_velocity, (1.0, 0.0), "vcs", [], match="`vcs` must be a Vcs")
    o = g.VelocityObstacle.vo((10, 0), (0, 0), 2.0)
    _raises(g.safe_velocity, (1.0, 0.0), vcs, o, match="iterable of VelocityObstacle")
    _raises(_native.safe_velocity, (1.0, 0.0), vcs, 5, match="`obstacles` must be an iterable")
    _raises(g.min_time_to_collision, (1.0, 0.0), [o, cone], match=r"`obstacles\[1\]`")


def test_degenerate_inputs_are_not_errors():
    assert g.time_to_collision((0, 0), (0, 0), 0) == 0.0
    assert g.cpa((0, 0), (0, 0)) == (0.0, 0.0)
    assert g.time_to_collision((5, 0), (0, 0), 0) == INF
    assert not g.in_vo((1, 0), (0, 0), (0, 0), 1.0)
    assert not g.in_vo((1, 0), (10, 0), (0, 0), 1.0, horizon=0.0)


@pytest.mark.parametrize("detached", [False, True])
def test_panic_becomes_internal_error(detached):
    for cls in (InternalError, RuntimeError, SearoomError):
        with pytest.raises(cls, match="deliberate panic for tests") as info:
            _native._panic_for_tests(detached=detached)
        assert type(info.value) is InternalError
    # The interpreter and the module keep working afterwards.
    assert g.time_to_collision((10, 0), (2, 0), 2.0) == 4.0
