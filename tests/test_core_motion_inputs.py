"""Property-based tests over motion inputs to the UVLM step: any input either advances to finite loads or raises a
clear fwmav error; nothing panics, hangs or returns NaN."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fwmav import _core
from fwmav.errors import FwmavError

MESH = _core.SurfaceMesh.rectangular(0.05, 0.02, 2, 3)

num = st.one_of(st.floats(-50.0, 50.0), st.just(float("nan")), st.just(float("inf")))


def rotation(angles: list[float], skew: float) -> np.ndarray:
    """A rotation from three angles, optionally spoiled by ``skew`` (then no longer orthonormal)."""
    a, b, c = angles
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rx = np.array([[1, 0, 0], [0, np.cos(c), -np.sin(c)], [0, np.sin(c), np.cos(c)]])
    r = rz @ ry @ rx
    r[0, 1] += skew
    return r


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    origin=st.lists(num, min_size=3, max_size=3),
    velocity=st.lists(num, min_size=3, max_size=3),
    omega=st.lists(num, min_size=3, max_size=3),
    angles=st.lists(st.floats(-4.0, 4.0), min_size=3, max_size=3),
    skew=st.sampled_from([0.0, 0.0, 1e-12, 1e-3]),
    dt=st.one_of(st.floats(-1e-3, 1e-2), st.just(0.0), st.just(float("nan"))),
    steps=st.integers(1, 4),
    wake=st.sampled_from(["free", "prescribed"]),
)
def test_any_motion_steps_or_raises_cleanly(origin, velocity, omega, angles, skew, dt, steps, wake) -> None:
    solver = _core.UvlmSolver([MESH], wake=wake)
    r = rotation(angles, skew)[None]
    o, v, w = (np.array([x], dtype=float) for x in (origin, velocity, omega))
    for _ in range(steps):
        try:
            out = solver.step(o, r, v, w, dt, np.zeros((1, 3)))
        except FwmavError:
            return
        for key in ("force_g", "moment_g", "force_kj_g"):
            assert np.all(np.isfinite(out[key])), key
        o = o + v * dt


@settings(max_examples=30, deadline=None)
@given(n=st.integers(0, 3))
def test_wrong_number_of_motions_is_an_error(n: int) -> None:
    solver = _core.UvlmSolver([MESH, MESH])
    rows = np.zeros((n, 3))
    origins = np.array([[0.0, 0.2 * k, 0.0] for k in range(n)]).reshape(n, 3)  # apart: coincident wings are singular
    try:
        solver.step(origins, np.repeat(np.eye(3)[None], n, axis=0), rows, rows, 1e-3, rows)
    except FwmavError as exc:
        assert n != 2, exc
        return
    assert n == 2
