"""The backends below the runner: the worker-side wrapper and the local pool streaming its outcomes."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from fwmav.errors import ConfigError
from fwmav.parallel import call_point, check_picklable, run_local

sys.path.insert(0, str(Path(__file__).parent))  # the toy module, also under --import-mode=importlib
import test_sweep_toys as toys  # noqa: E402


def _returns_bad(point):
    return {"status": "fine"}  # collides with a reserved column


def test_call_point_wraps_results_exceptions_and_contract_errors(monkeypatch, tmp_path):
    monkeypatch.delenv(toys.CTRL_ENV, raising=False)
    ok = call_point(toys.toy, "x=2.0", {"x": 2.0}, ["x"])
    assert ok.status == "done" and ok.error is None and ok.result["value"] == 4.5
    assert list(ok.arrays) == ["history"] and isinstance(ok.arrays["history"], np.ndarray)
    assert ok.wall_s >= 0.05 and ok.started_at <= ok.finished_at
    bad = call_point(toys.square, "x=-1.0", {"x": -1.0}, ["x"])
    assert bad.status == "failed" and bad.error.splitlines()[-1] == "ValueError: negative x=-1.0"
    contract = call_point(_returns_bad, "x=1.0", {"x": 1.0}, ["x"])
    assert contract.status == "failed" and "collides" in contract.error


def test_check_picklable():
    check_picklable(toys.toy)
    with pytest.raises(ConfigError, match="picklable"):
        check_picklable(lambda p: p)


def test_outcomes_reach_the_parent_while_other_points_still_run(tmp_path, monkeypatch):
    """Point 1 blocks until the parent has received point 0: so point 0 was handed over (and, in the runner,
    committed) while point 1 was still running, not at the end of the sweep."""
    ctrl = tmp_path / "ctrl"
    ctrl.mkdir()
    (ctrl / "block_from").write_text("1")
    monkeypatch.setenv(toys.CTRL_ENV, str(ctrl))
    seen: list[tuple[str, str]] = []
    running: list[int] = []

    def on_outcome(o):
        seen.append((o.key, o.status))
        if o.key == toys.toy_key(0):
            assert not (ctrl / "release").exists()
            (ctrl / "release").touch()

    todo = [(toys.toy_key(x), {"x": float(x)}) for x in (0, 1)]
    stats = run_local(toys.toy, todo, ["x"], on_outcome, workers=2, on_running=running.append)
    assert seen == [(toys.toy_key(0), "done"), (toys.toy_key(1), "done")]
    assert stats.pool_restarts == 0 and max(running) == 2 and running[-1] == 0
