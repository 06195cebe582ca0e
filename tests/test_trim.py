"""Trim search (issue 5): results, file round trip, failure reports and bad inputs."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from fwmav.errors import ConfigError
from fwmav.trim import (
    DEFAULT_FREE,
    PARAMETERS,
    TrimResult,
    TrimSettings,
    apply_parameters,
    get_parameter,
    parse_free,
    trim,
)
from fwmav.vehicle import hawkmoth


@pytest.fixture(scope="module")
def hover():
    from fwmav.validation.trim import hover_trim

    return hover_trim(True)


def fwmav(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "fwmav.cli", *args], capture_output=True, text=True, timeout=600)


def test_hover_trim_meets_its_criteria(hover) -> None:
    assert hover.converged, hover.failure
    assert hover.force_residual_over_weight < 1e-3
    assert hover.moment_residual_nondim < 1e-3
    assert hover.tethered["force_residual_over_weight"] < 1e-3
    assert hover.tethered["moment_residual_nondim"] < 1e-3
    assert hover.lateral_residual < 1e-10
    # plausible hawkmoth hover: about 26 Hz, stroke plane near horizontal, tens of mW
    assert 18.0 < hover.frequency_hz < 30.0
    assert abs(hover.body_pitch_rad - hawkmoth().stroke_plane_angle) < math.radians(5.0)
    assert 0.01 < hover.power_w < 0.2
    assert hover.wingbeats_simulated > 0 and hover.runs > 0 and hover.wall_time_s > 0
    assert hover.initial_state is not None
    # every iterate carries the residual of every criterion; the last one is converged
    last = hover.iterations[-1]
    assert set(last.residuals) >= {"Fx", "Fz", "My"}
    assert hover.iterations[0].stage == "tethered" and last.stage == "free-flight"
    # the wake-free model settles at once: consecutive wingbeats agree
    assert np.max(np.abs(hover.settling[-1] - hover.settling[-2])) < 1e-9


def test_trimmed_vehicle_carries_the_parameters(hover) -> None:
    v = hover.vehicle
    assert v.kinematics.frequency == pytest.approx(hover.frequency_hz)
    assert get_parameter(v, hover.body_pitch_rad, "sweep_bias") == pytest.approx(hover.parameters["sweep_bias"])


def test_save_load_round_trip(hover, tmp_path) -> None:
    p = hover.save(tmp_path / "trim")
    assert p.suffix == ".json"
    d = json.loads(p.read_text())
    for key in (
        "converged",
        "speed_m_s",
        "frequency_hz",
        "body_pitch_deg",
        "power_w",
        "force_residual_over_weight",
        "moment_residual_nondim",
        "sweep_bias_deg",
    ):
        assert key in d
    back = TrimResult.load(p)
    assert back.frequency_hz == pytest.approx(hover.frequency_hz)
    assert back.vehicle.kinematics == hover.vehicle.kinematics
    assert back.tethered_vehicle.kinematics == hover.tethered_vehicle.kinematics
    np.testing.assert_allclose(back.initial_state.v_G, hover.initial_state.v_G)
    np.testing.assert_allclose(back.jacobian, hover.jacobian)
    assert "CONVERGED" in back.report()
    png = back.plot(tmp_path / "trim.png")
    assert png.stat().st_size > 1000


def test_apply_parameters_round_trip() -> None:
    v = hawkmoth()
    values = {
        "frequency": 24.0,
        "sweep_bias": 0.1,
        "mean_rotation": -1.4,
        "elevation_bias": 0.05,
        "stroke_amplitude": 1.9,
        "body_pitch": 0.5,
    }
    v2, pitch = apply_parameters(v, 0.3, values)
    for n, x in values.items():
        assert get_parameter(v2, pitch, n) == pytest.approx(x, rel=1e-6), n


def test_failure_names_the_criterion() -> None:
    r = trim(speed=0.0, settings=TrimSettings(steps_per_wingbeat=16, max_iterations=1, periodic="none"))
    assert not r.converged
    assert "F_z" in r.failure and "tolerance" in r.failure
    assert "NOT CONVERGED" in r.report()


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"speed": -1.0}, "speed"),
        ({"speed": float("nan")}, "speed"),
        ({"free": "frequency,wing_colour,body_pitch"}, "wing_colour"),
        ({"free": "frequency,body_pitch"}, "at least 3"),
        ({"free": "frequency,frequency,body_pitch"}, "distinct"),
        ({"seed": "warm"}, "seed"),
    ],
)
def test_bad_inputs_are_clear_errors(kwargs, word) -> None:
    with pytest.raises(ConfigError, match=word):
        trim(**kwargs)


def test_bad_settings_are_clear_errors() -> None:
    with pytest.raises(ConfigError, match="steps_per_wingbeat"):
        TrimSettings(steps_per_wingbeat=2)
    with pytest.raises(ConfigError, match="periodic"):
        TrimSettings(periodic="sometimes")


def test_default_free_parameters_are_documented() -> None:
    assert parse_free(None) == DEFAULT_FREE
    assert all(n in PARAMETERS for n in DEFAULT_FREE)
    assert "steps_per_wingbeat" in TrimSettings.describe()


def test_cli_trim_json_keys() -> None:
    out = fwmav("trim", "--speed", "0", "--json", "--steps-per-wingbeat", "20", "--periodic", "none")
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    for key in (
        "converged",
        "speed_m_s",
        "frequency_hz",
        "body_pitch_deg",
        "power_w",
        "force_residual_over_weight",
        "moment_residual_nondim",
        "frequency_hz",
        "sweep_bias_deg",
    ):
        assert key in d
    assert d["converged"] is True
    assert "Fz/W" in out.stderr  # the per-iteration table goes to stderr with --json


@pytest.mark.parametrize(
    ("args", "word"),
    [(("--speed", "-3"), "speed"), (("--free", "frequency,bogus,body_pitch"), "bogus")],
)
def test_cli_trim_bad_inputs(args, word) -> None:
    out = fwmav("trim", *args)
    assert out.returncode == 2
    assert word in out.stderr
