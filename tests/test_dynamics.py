"""Multibody dynamics: pinocchio cross-check, static limits, symmetry, tethered loads, divergence errors."""

import math

import numpy as np
import pytest

from fwmav.aero.base import AeroLoads, AeroModel
from fwmav.dynamics import Multibody
from fwmav.errors import ConfigError, SolverError
from fwmav.frames import R_G_b_from_euler
from fwmav.kinematics import JointState
from fwmav.simulate import State, simulate
from fwmav.validation.dynamics import _flapping_vehicle, pinocchio_compare
from fwmav.vehicle import hawkmoth

Z3 = np.zeros((3, 3))


def _still(q=(0.2, 0.1, -1.0)) -> dict:
    return {s: JointState(np.array(q, float), np.zeros(3), np.zeros(3)) for s in ("left", "right")}


def test_against_pinocchio_at_random_states() -> None:
    worst = pinocchio_compare(_flapping_vehicle(), n_states=4, seed=3)
    assert max(worst.values()) < 1e-10, worst


def test_free_fall_is_weightless() -> None:
    v = hawkmoth()
    mb = Multibody(v)
    R = R_G_b_from_euler(0.1, 0.5, 0.2)
    res = mb.evaluate(np.zeros(3), R, np.zeros(3), np.zeros(3), _still(), Z3, Z3)
    np.testing.assert_allclose(res.a_G, [0, 0, -v.gravity], atol=1e-12)
    np.testing.assert_allclose(res.omegadot_b, 0, atol=1e-9)
    for w in res.wings.values():
        np.testing.assert_allclose(w.joint_torque, 0, atol=1e-15)


def test_tethered_static_joint_holds_the_wing_weight() -> None:
    v = hawkmoth()
    mb = Multibody(v)
    R = np.eye(3)
    res = mb.evaluate(np.zeros(3), R, np.zeros(3), np.zeros(3), _still(), Z3, Z3, prescribed=(np.zeros(3), np.zeros(3)))
    g = np.array([0, 0, -v.gravity])
    for w in res.wings.values():
        d = w.r_com_G - w.r_hinge_G
        np.testing.assert_allclose(w.joint_moment_G, -v.wing.mass * np.cross(d, g), atol=1e-15)
    np.testing.assert_allclose(res.external_force_G, [0, 0, v.weight], rtol=1e-12)


def test_prescribing_the_solved_accelerations_needs_no_external_load() -> None:
    v = _flapping_vehicle()
    mb = Multibody(v)
    rng = np.random.default_rng(5)
    js = {
        s: JointState(rng.normal(size=3), rng.normal(size=3) * 100, rng.normal(size=3) * 1e4) for s in ("left", "right")
    }
    R = R_G_b_from_euler(0.3, 0.2, -0.4)
    F, M = rng.normal(size=(3, 3)) * 1e-2, rng.normal(size=(3, 3)) * 1e-4
    free = mb.evaluate(np.zeros(3), R, np.ones(3), np.array([1.0, 2.0, 3.0]), js, F, M)
    teth = mb.evaluate(
        np.zeros(3), R, np.ones(3), np.array([1.0, 2.0, 3.0]), js, F, M, prescribed=(free.a_G, free.omegadot_b)
    )
    assert np.max(np.abs(teth.external_force_G)) < 1e-14
    assert np.max(np.abs(teth.external_moment_G)) < 1e-16
    for s in ("left", "right"):
        np.testing.assert_allclose(teth.wings[s].joint_torque, free.wings[s].joint_torque, rtol=1e-10)


def test_symmetric_flapping_stays_in_the_symmetry_plane() -> None:
    v = hawkmoth()
    h = simulate(v, "none", State.hover(v), wingbeats=1, steps_per_wingbeat=24)
    assert np.max(np.abs(h["position_G"][:, 1])) < 1e-15
    assert np.max(np.abs(h["euler"][:, [0, 2]])) < 1e-13
    # joint torques are mirror images: equal sweep and rotation torques on both sides
    np.testing.assert_allclose(h["joint_torque"][:, 0], h["joint_torque"][:, 1], rtol=1e-9, atol=1e-16)


def test_power_definitions() -> None:
    v = hawkmoth()
    h = simulate(v, "quasi-steady", State.hover(v), wingbeats=1, steps_per_wingbeat=24, mode="tethered")
    jp = h["joint_power"]
    np.testing.assert_allclose(h["power_positive"], np.maximum(jp, 0).sum(axis=(1, 2)))
    np.testing.assert_allclose(h["power_signed"], jp.sum(axis=(1, 2)))
    np.testing.assert_allclose(jp, h["joint_torque"] * h["wing_rates"])
    assert np.all(h["power_positive"] >= h["power_signed"] - 1e-15)


class _Blowup(AeroModel):
    name = "blowup"

    def __init__(self, value: float) -> None:
        self.value = value

    def reset(self, vehicle, *, t0=0.0, wind_G=None) -> None:
        self.vehicle = vehicle

    def step(self, t, dt, body, wings) -> AeroLoads:
        loads = AeroLoads.zero()
        loads.force_G["body"] = np.array([0.0, 0.0, self.value * (1 + 1e3 * t)])
        return loads


def test_divergence_names_step_and_quantity() -> None:
    v = hawkmoth()
    with pytest.raises(SolverError, match=r"step \d+ .*\|v_G\|"):
        simulate(v, _Blowup(50.0), wingbeats=3, steps_per_wingbeat=20)
    with pytest.raises(SolverError, match=r"step 0 .*non-finite aerodynamic load on \['body'\]"):
        simulate(v, _Blowup(float("nan")), wingbeats=1, steps_per_wingbeat=20)


def test_bad_gravity() -> None:
    with pytest.raises(ConfigError, match="gravity"):
        Multibody(hawkmoth(), gravity=-1.0)
    assert math.isfinite(Multibody(hawkmoth(), gravity=0.0).m_tot)
