"""The UVLM model on the built-in hawkmoth: bounded hover over ten wingbeats and the scatter of its wingbeat means.

In hover with a horizontal stroke plane the wing sweeps back through its own wake every half-stroke; a free wake
can turn chaotic and blow up there. ``convergence_hover_bounded`` runs the tethered hover at the model defaults
and checks that every wingbeat mean stays finite, that the wingbeat-to-wingbeat scatter of the lift after the
starting transient (wingbeats 3 on) is small, and that the lift is of the order of the weight.
"""

from __future__ import annotations

import numpy as np

from fwmav.validation import CaseResult, case


@case("convergence_hover_bounded", "UVLM hover of the hawkmoth: bounded over 10 wingbeats, wingbeat scatter of lift")
def hover_bounded(quick: bool) -> list[CaseResult]:
    from fwmav.simulate import State, simulate
    from fwmav.vehicle import hawkmoth

    v = hawkmoth()
    wingbeats, steps = (5, 20) if quick else (10, 40)
    h = simulate(v, "uvlm", State.hover(v), wingbeats=wingbeats, steps_per_wingbeat=steps, mode="tethered")
    lift = h["wb_aero_force_total_G"][:, 2] / v.weight
    settled = lift[2:]
    scatter = float((settled.max() - settled.min()) / 2.0 / settled.mean())
    name = "convergence_hover_bounded"
    return [
        CaseResult(
            name,
            f"max |wingbeat-mean lift| / weight over {wingbeats} wingbeats (bound 3)",
            3.0,
            float(np.max(np.abs(lift))),
            0.0,
            "upper_bound",
            "bounded: a blown-up wake gives 1e3 and more",
        ),
        CaseResult(
            name,
            "half-range of wingbeat-mean lift / mean, wingbeats 3 on",
            0.0,
            scatter,
            0.05,
            "absolute",
            "the chaotic hover wake at the default core growth scatters by about 1.5 %; 5 % is the bound",
        ),
        CaseResult(
            name,
            "mean lift / weight, wingbeats 3 on (order of the weight)",
            1.0,
            float(settled.mean()),
            0.5,
            "relative",
            "issue 4: the hovering hawkmoth at ~26 Hz lifts of the order of its weight",
        ),
    ]
