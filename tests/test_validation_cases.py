"""Every case of ``fwmav validate`` runs here too, in its quick form, and must pass."""

import pytest

from fwmav import validation

CASES = validation.all_cases()


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_validation_case(case: validation.Case) -> None:
    run = validation.run(case, quick=True)
    assert run.failure is None, run.failure
    failed = [r for r in run.results if not r.passed]
    assert not failed, "\n".join(
        f"{r.quantity}: reference {r.reference:.6g}, computed {r.computed:.6g}, error {r.error:.3g} > {r.tolerance}"
        for r in failed
    )
