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


@case("dynamics_hover_model_comparison", "quasi-steady hover trim flown by both models: lift and power side by side")
def hover_model_comparison(quick: bool) -> list[CaseResult]:
    """The quasi-steady tethered hover trim (frequency, sweep bias, body pitch) flown tethered by both models: the
    wingbeat-mean lift over the weight and the mean positive mechanical power (paper Eq. 12), side by side."""
    from fwmav.simulate import State, simulate
    from fwmav.trim import trim

    t = trim(speed=0.0)
    v = t.tethered_vehicle
    start = State.from_euler(pitch=t.tethered_pitch_rad)
    wingbeats, steps = (4, 20) if quick else (8, 40)
    rows = {}
    for model in ("quasi-steady", "uvlm"):
        h = simulate(v, model, start, wingbeats=wingbeats, steps_per_wingbeat=steps, mode="tethered")
        rows[model] = (
            float(h["wb_aero_force_total_G"][2:, 2].mean() / v.weight),
            float(h["wb_power_positive"][2:].mean()),
        )
    name = "dynamics_hover_model_comparison"
    out = []
    for model, (lift, power) in rows.items():
        out.append(
            CaseResult(
                name,
                f"{model}: mean lift / weight",
                1.0,
                lift,
                0.5,
                "relative",
                "issue 4: lift of the order of the weight",
            )
        )
        out.append(
            CaseResult(
                name,
                f"{model}: mean positive power (W), 10-90 mW",
                0.05,
                power,
                0.04,
                "absolute",
                "issue 4: mechanical power of the order of tens of mW",
            )
        )
    out.append(
        CaseResult(
            name,
            "UVLM / quasi-steady lift",
            1.0,
            rows["uvlm"][0] / rows["quasi-steady"][0],
            0.35,
            "relative",
            "two independent models of the same wingbeat: the wake's induced inflow lowers "
            "the UVLM lift; 35 % is the band within which such model pairs are usually reported",
        )
    )
    return out
