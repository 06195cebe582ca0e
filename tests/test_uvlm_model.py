"""The UVLM aerodynamic model behind the simulation interface: runs, is symmetric, writes pressures and wakes."""

import subprocess
import sys

import meshio
import numpy as np
import pytest

from fwmav.errors import ConfigError
from fwmav.simulate import State, simulate
from fwmav.vehicle import hawkmoth


def test_tethered_hover_is_finite_and_symmetric() -> None:
    v = hawkmoth()
    h = simulate(v, "uvlm", State.hover(v), wingbeats=2, steps_per_wingbeat=12, mode="tethered")
    f = h["aero_force_total_G"]
    assert np.all(np.isfinite(f))
    # left/right symmetric wingbeat: no side force beyond round-off
    assert np.max(np.abs(f[:, 1])) < 1e-9 * np.max(np.abs(f[:, 2]))
    assert 0.3 < h["wb_aero_force_total_G"][-1, 2] / v.weight < 3.0


def test_bad_model_options_are_clear_errors() -> None:
    v = hawkmoth()
    with pytest.raises(ConfigError, match="body"):
        simulate(v, "uvlm", State.hover(v), wingbeats=1, steps_per_wingbeat=8, model_options={"body": "glued"})
    with pytest.raises(ConfigError, match="wake"):
        simulate(v, "uvlm", State.hover(v), wingbeats=1, steps_per_wingbeat=8, model_options={"wake": "frozen"})


def test_cli_vtk_series_has_pressure_and_wake(tmp_path) -> None:
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "fwmav.cli",
            "simulate",
            "--model",
            "uvlm",
            "--wingbeats",
            "1",
            "--steps-per-wingbeat",
            "10",
            "--out",
            str(tmp_path),
            "--vtk",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    vtk = tmp_path / "vtk"
    assert (vtk / "surfaces.pvd").is_file()
    wing = meshio.read(sorted(vtk.glob("wing_left_*.vtu"))[-1])
    wake = meshio.read(sorted(vtk.glob("wake_left_*.vtu"))[-1])
    assert "delta_p" in wing.cell_data and np.all(np.isfinite(wing.cell_data["delta_p"][0]))
    assert "gamma" in wake.cell_data and wake.points.shape[0] > wing.points.shape[0]
