import json
import subprocess
import sys


def fwmav(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "fwmav.cli", *args], capture_output=True, text=True, timeout=600)


def test_help_lists_commands() -> None:
    out = fwmav("--help")
    assert out.returncode == 0
    assert "validate" in out.stdout


def test_validate_unknown_case_is_a_clear_error() -> None:
    out = fwmav("validate", "no_such_case")
    assert out.returncode == 2
    assert "no_such_case" in out.stderr


def test_validate_json_keys() -> None:
    out = fwmav("validate", "--quick", "--json", "symmetry")
    rows = json.loads(out.stdout)
    assert rows, out.stderr
    for row in rows:
        assert {"case", "quantity", "reference", "computed", "error", "tolerance", "passed"} <= set(row)
    assert out.returncode == (0 if all(r["passed"] for r in rows) else 1)
