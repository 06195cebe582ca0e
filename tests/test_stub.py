"""The shipped type stub of the extension (python/fwmav/_core.pyi) matches the compiled module."""

import shutil
import subprocess
import sys

import pytest


def test_core_stub_matches_runtime() -> None:
    pytest.importorskip("mypy")
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "fwmav._core"], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_py_typed_ships() -> None:
    import importlib.resources

    assert importlib.resources.files("fwmav").joinpath("py.typed").is_file()
    assert importlib.resources.files("fwmav").joinpath("_core.pyi").is_file()
    assert shutil.which("fwmav") is not None, "the fwmav console script is installed"
