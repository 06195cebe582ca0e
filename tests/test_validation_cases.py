"""Every case of ``fwmav validate`` runs here too, in its quick form, and must pass."""

import pytest

from fwmav import validation

CASES = validation.all_cases()

#: Cases that fail a criterion of their issue for a documented physical reason. Strict: the day one of them passes,
#: this test fails and the entry must go.
KNOWN_DEVIATIONS = {
    "lift_slope_ar6": "the converged lattice (4.393/rad, order 1, matching the independent 8x40 code to 0.2 %) lies "
    "3.0 % below Helmbold's approximate formula; the issue asks for 2.5 %",
}


def _param(c: validation.Case):
    marks = [pytest.mark.xfail(reason=KNOWN_DEVIATIONS[c.name], strict=True)] if c.name in KNOWN_DEVIATIONS else []
    return pytest.param(c, id=c.name, marks=marks)


@pytest.mark.parametrize("case", [_param(c) for c in CASES])
def test_validation_case(case: validation.Case) -> None:
    run = validation.run(case, quick=True)
    assert run.failure is None, run.failure
    failed = [r for r in run.results if not r.passed]
    assert not failed, "\n".join(
        f"{r.quantity}: reference {r.reference:.6g}, computed {r.computed:.6g}, error {r.error:.3g} > {r.tolerance}"
        for r in failed
    )
