"""The UVLM model on the built-in hawkmoth: bounded hover, convergence of the flapping wing pair, core and LEV effects.

In hover with a horizontal stroke plane the wing sweeps back through its own wake every half-stroke; a free wake
can turn chaotic and blow up there. ``convergence_hover_bounded`` runs the tethered hover at the model defaults
and checks that every wingbeat mean stays finite, that the wingbeat-to-wingbeat scatter of the lift after the
starting transient (wingbeats 3 on) is small, and that the lift is of the order of the weight.

``convergence_steps_*``, ``convergence_wake_*``, ``convergence_mesh_*`` (hover and 1 m/s): the observed order of
the cycle-mean lift and thrust in steps per wingbeat, wake bound and chordwise/spanwise panels, and the estimated
error at the defaults against issue 2's 3 %. Each study runs the default and its refinements by 2 and 4 (the quick
versions one level coarser, the step study two, with shorter windows), each run a tethered start from rest whose
first :data:`TRANSIENT_WINGBEATS` wingbeats are left out, as in the trim's settling window (the first wingbeats
differ from the settled ones by up to 25 %);
the error is Richardson's (monotone, order >= 0.5, capped at 2) or Eça & Hoekstra's 3 x the largest difference,
plus two standard errors of the window mean, so that wingbeat-to-wingbeat scatter never passes for convergence.

What they show at the defaults (session 15: 8 x 16 panels, 40 steps, a 2-wingbeat wake convected with the combined
core, wake nodes passing through the wings; means over wingbeats 4-8; the table is in
:class:`fwmav.aero.uvlm.UVLMModel`): every lift, thrust and positive-power error below 3 %, the largest the 1 m/s
wake bound's lift (2.0 %) and the 1 m/s spanwise power (76.81, 77.85, 78.20 mW at 16/32/64 panels, order 1.56,
2.1 %). An order is read only from two differences that both exceed their sampling noise
(:attr:`ConvergenceEstimate.order_observable`; see :func:`_study_runs` for why).

At the defaults of sessions 11-14 (8 x 10 panels, the rest as now): every lift and thrust error below 3 %, the
spanwise studies run at 80 steps (session 13, :data:`SPANWISE_STUDY_STEPS_FACTOR`); the table is in
:class:`fwmav.aero.uvlm.UVLMModel`. Steps: hover 17.00,
17.04, 17.10 mN (1.2 %), 1 m/s 21.19, 21.31, 21.39 mN (order 0.67, 1.6 %); wake 2/4/8 wingbeats: hover 17.00, 16.98,
16.88, 16.83 mN at 2/4/8/16 (order 1.23 over 4/8/16, 1.2 %; session 12, see below), 1 m/s 21.19, 21.41, 21.54 mN
(order 0.78, 2.5 %); chordwise 8/16/32: 17.00, 17.12, 17.16 mN (1.4 %), 21.19, 21.31, 21.36 mN (1.1 %); spanwise
10/20/40 at 80 steps: 17.04, 16.85, 16.78 mN (order 1.45, 2.0 %), 21.31, 21.18, 21.20 mN (1.8 %), thrust -4.14,
-4.40, -4.48 mN (order 1.87, 1.7 % of |F|); the one row over 3 % is the spanwise power at 1 m/s (75.85, 77.19, 78.02
mW, order 0.71: 4.6 %). What changed them is the combined convection core (``convection_core``): a wake node
sees the segments that convect it with its own core added, so the wing meeting its older wake, and the two wings'
root wakes meeting near the plane of symmetry, no longer kick the nodes; the longer wakes then stay periodic and the
bound could be set by accuracy (1 wingbeat was 3.9 % off in hover).

The hover wake-bound study (session 12) runs a fourth level, :func:`_study_runs`: 17.00, 16.98 mN at 2 and 4
wingbeats, whose difference is smaller than the next (16.88 mN at 8), so the 2-4 pair lies outside the asymptotic
range; 16 wingbeats give 16.83 mN (means over wingbeats 4-24; 16.82 over 17-30, 16.83 over 4-30: the filling
wake does not bias it), and 4/8/16 converge (differences 0.10, 0.05 mN).

Why the spanwise studies run at 80 steps per wingbeat (session 13). At the default 40 steps the 1 m/s spanwise
study did not converge, and a longer window did not make it monotone: over wingbeats 4-24 the thrust was -4.034,
-4.277, -4.208 mN at 10/20/40 panels (standard errors 0.002, 0.002, 0.019 mN), the lift 21.19, 21.04, 21.04 mN. At 10
and 20 panels the flow was periodic (at 10 the wake nodes repeat to 0.03 mm from wingbeat to wingbeat after wingbeat
8). At 40 it carried a slow oscillation, period 9-10 wingbeats and +-0.1 mN in thrust, that had not decayed by
wingbeat 24. At 80 it burst: the thrust went from -4.15 (wingbeat 6) to -2.65 mN (wingbeat 9) and back by wingbeat 11,
in the mid-span circulation in the first quarter of the upstroke. The wing alone and the pair with a 1-wingbeat wake
were periodic at 80 panels; a root cut-out, wake nodes put back off the wings, and the old wake moved with its last
velocity (a diagnostic build) kept it; a 0.3-chord core removed it but moved the lift by 7-9 %. Session 12 read this
as the pair's flow turning unsteady at the 0.2-chord core once the strips are narrower than the core. The time step
says otherwise: at 80 steps the same meshes are periodic at the default core (40 panels: thrust -4.4657 mN repeating
to 1e-4 mN from wingbeat 12; 80 panels: -4.428 mN, settling by 0.01 mN over wingbeats 8-16; 10 and 20 panels
periodic too). At 40 steps the trailing edge moves up to 2.4 initial core radii per step, so the shed lines do not
overlap; the coarse strips of the default mesh smooth that, and finer strips do not. The spanwise studies therefore
run at twice the run's steps, where every level is periodic; the default's spanwise error there is the mesh's, and
its step error is the step study's. Means over wingbeats 4-8 at 80 steps: 1 m/s lift 21.31, 21.18, 21.20, 21.24 mN,
thrust -4.140, -4.403, -4.475, -4.459 mN, power 75.85, 77.19, 78.02, 78.17 mW at 10/20/40/80 panels (the 80-panel run
took 35 min, so it is not a level of the study); hover lift 17.04, 16.85, 16.78 mN, power 74.33, 74.95, 75.25 mW at
10/20/40. The 1 m/s power's study is the one that fails (order 0.71, Richardson error 4.6 %); with the 80-panel run
the differences shrink faster (1.35, 0.82, 0.15 mW) and the default's error against 20/40/80 is 3.1 %: the default 10
spanwise panels put the power about 3 % low at 1 m/s.

A 16-panel spanwise default (session 14, the full ``fwmav validate`` at it, 92 min on 2 workers). The finest runs put
the 1 m/s power of 10 panels about 3 % low and of 16 panels 1.6-1.8 % low (76.81 mW against 78.20, 78.17, 78.05 mW at
64, 80, 128 panels), and the 16-panel step, wake and chordwise studies and the hover spanwise study pass (hover spanwise
lift 16.91, 16.80, 16.80 mN at 16/32/64, 1.0 %; power 74.81, 75.20, 75.29 mW, 0.7 %). But its 1 m/s spanwise study
cannot be closed at 80 steps: the lift (21.199, 21.201, 21.238 mN at 16/32/64) grows in its second difference, so
:func:`_study_runs` adds 128 panels, which 80 steps do not resolve in time (window standard errors 0.015 mN against
0.001 at 16; thrust -4.345, -4.454, -4.482, -4.378 mN, power 76.81, 77.85, 78.20, 78.05 mW), and the thrust's order
(-1.9) and the power's bound (3 x the 16-32 difference, 4.1 %) fail. Over 16/32/64 alone the thrust converges at order
1.98 (error 0.7 % of |F|) and the power at 1.56 (2.1 %). So a spanwise study past 64 panels needs its steps refined with
the strips, and the default stayed 10 in session 14. Session 15 made the order, and the fourth level it calls for, need
both differences above their noise: the lift's first difference (0.002 mN) is 0.15 of its noise, so the study stays
at 16/32/64, where it converges, and the default became 16. The span_spacing option (``UVLMModel``) was measured on
the way: clustering at the tip only or uniform strips move the lift more than the default cosine.

The rest of this text is the record of the studies before session 11, at a 1-wingbeat wake convected
with the segments' own cores, where the spanwise hover, the 1 m/s wake bound and the 1 m/s steps did not converge.

Before session 11 (8 x 10 panels, 40 steps, 1-wingbeat wake, segment core, wake nodes passing through the wings;
measured 2026-12-14, means over wingbeats 4-8): in hover the lift converges in steps (17.79, 17.81, 17.87 mN at
40/80/160: error bound 1.6 %), chordwise panels (17.79, 17.90, 17.95 mN at 8/16/32: 1.6 %) and wake bound (17.77,
17.46, 17.39 mN at 1/2/4 wingbeats: Richardson 2.4 %); at 1 m/s in steps (21.44, 21.48, 21.55 mN: the differences, 0.2
and 0.3 %, do not shrink, and 320 steps give 21.66 mN, another 0.5 %, with the same at a fifth of the newest wake
panel's minimum length, so that guard is not the cause, so the observed order is negative, but the bound 3 x the
largest difference is 1.0 %; thrust 1.1 % of |F|), chordwise (0.9 %) and spanwise lift (21.44, 21.65, 21.56 mN: 2.8 %)
panels. Why the steps alone do not converge at 1 m/s. Not through the lattice's consistency with the wake's spacing
(session 9's reading), which governs the 2-D plate (``convergence_wagner_matched``: at 8 panels Wagner's L/L_steady at
s = 1 goes 0.612, 0.628, 0.638, 0.651, 0.656 as U dt goes from one panel chord to a sixteenth, and at a fixed U dt =
c/64 it goes 0.651, 0.627, 0.614, 0.605 at 8, 16, 32, 64 panels, toward Wagner's 0.6006): that error halves with each
doubling of the chordwise panels, but on the hawkmoth the drift with the steps does not (lift at 40/80/160 steps:
21.06, 21.12, 21.18 mN at 4 chordwise panels, 21.44, 21.48, 21.55 at 8, 21.56, 21.60, 21.67 at 16; 2026-12-14).
Compared at the same instants (the 40-step sample times, phase-averaged over wingbeats 4-8), the hover lift history
converges at first order (RMS differences 0.93 and 0.47 mN for 40-80 and 80-160 steps), the 1 m/s history does not
(1.78, 1.64 mN; largest 6.6, 6.9 mN): in the upstroke the wing meets wake older than half a wingbeat, shed in the
downstroke before, and the lift there carries 3-5 mN of step-to-step scatter at every step count (RMS differences over
the upstroke 2.44, 1.99 mN; over the downstroke 0.61, 1.20 mN; the same with crossing wake nodes put back off the
wings: 2.50, 2.20 mN). The cycle mean averages it down to 0.2-0.3 % per doubling (21.66 mN at 320 steps), so its
observed order says little, and the bound of 3 x the largest difference (1.0 %) is the estimate to read. With the wake
bounded at half a wingbeat, which that upstroke no longer meets, the steps converge (24.51, 24.65, 24.72 mN, order
1.0; thrust -4.10, -4.12, -4.14 mN); with a prescribed wake the lift does (18.16, 18.08, 18.08 mN) and the thrust does
not (-3.43, -3.36, -3.28 mN). Lumping the newest wake vortex at half the step's travel instead of a quarter (a
diagnostic build) gives 21.67, 21.62, 21.66 mN: not the cause. The positive mechanical power (paper Eq. 12, what the
design's energy per altitude integrates; a row of every pair study) converges in the steps: 74.59, 74.51, 74.58 mW in
hover (bound 0.33 %), 76.95, 76.40, 76.26 mW at 1 m/s (order 2.0, Richardson 0.96 %).
Refined together on the hawkmoth (steps x chordwise panels 40 x 8, 80 x 16, 160 x 32, wingbeats 4-8, 2026-12-14):
1 m/s lift 21.44, 21.60, 21.71 mN (order 0.42, bound 3 x 0.155 mN = 2.2 %), thrust -3.509, -3.482, -3.544 mN (not
monotone, 0.9 % of |F|); hover 17.79, 17.91, 18.00 mN (order 0.33, 2.0 %).
Not converged: the spanwise thrust at 1 m/s (-3.50, -3.73, -3.57 mN: 3.1 % of |F|; one wing alone converges there,
-3.65, -3.86, -3.98 mN, error 2.3 %, lift 1.6 %: ``convergence_mesh_single_wing_forward``); the hover lift
rises with spanwise panels (17.79, 17.94, 18.25 mN at 10/20/40: 5.9 %; 18.53 mN at 80) while the first wingbeat
converges, and one wing alone (force doubled) converges (18.58, 18.95, 19.01 mN, order 2.5, error 2.5 %:
``convergence_mesh_single_wing``), so the cause is the interaction of the two wings' wakes (moving the hinges 10 mm
apart does not remove it: 17.84, 18.35, 18.63 mN; leaving out the inner quarter of the span, the coupled body's 12.8
mm root cut-out, does: 15.77, 15.58, 15.52 mN, Richardson 1.8 %, exactly periodic, so the unresolved part is the root
region near the plane of symmetry, where the two wings come within 2.5 mm of each other; settled over wingbeats 9-20
the pair gives 17.76, 17.93, 18.21, 18.46 mN at 10/20/40/80 panels and the wing alone 18.58, 18.94, 19.01, 19.06 mN. A
pair with different meshes on its two wings (per-wing lift, settled, self x partner panels, 2026-12-14) shows which
resolution matters: a 10-panel wing lifts 8.88, 9.03, 9.08, 9.10 mN with a 10-, 20-, 40-, 80-panel partner, converging
in the partner's mesh, while its own mesh moves it little (8.88, 8.94, 8.94, 9.01 mN for 10/20/40/80 panels against a
10-panel partner), yet two 80-panel wings lift 9.23 mN each, more than either mixed pair: the lift depends on the two
wings being refined together, which is where their root wakes meet, at the plane of symmetry (the wake lines shed near
the roots drift to within 0.05 mm of that plane and lie there beside their mirror images, without crossing it; keeping
the wake out of the body's spheroid in a diagnostic build, without its panels, makes it worse: 17.89, 18.02, 18.40 mN.
The wing alone with its wake kept on its own side of the plane (nodes reflected back, a diagnostic build) converges
(18.98, 19.43, 19.54 mN, order 2), so the confinement alone is not it: the partner's vorticity is, and its wake is
enough: the wing alone with the mirror image of its own wake added (no partner lattice, diagnostic build) gives 17.25,
17.65, 17.98 mN (differences 0.40, 0.33 mN, not converging); the image wake takes 1.33, 1.29, 1.03 mN off the wing
alone's lift (it acts less as the roots are refined, where the wake lines that reach the plane meet their images), and
the partner's lattice adds 0.51, 0.28, 0.23 mN. Step by step over a settled wingbeat, the pair's deficit against the
wing alone (per wing, 10/20/40/80 panels: -0.40, -0.51, -0.40, -0.27 mN) splits into a lift spike just after each
stroke reversal, when the two roots' trailing edges come within 2.4 mm, whose share converges (+0.28, +0.36, +0.33,
+0.34 mN), and the partner's downwash over the rest of the stroke, which does not (-0.68, -0.87, -0.73, -0.61 mN; 80
panels over wingbeats 1-8, not yet settled))); the 1 m/s wake bound (21.44, 20.73, 20.89 mN: the longer wakes are
chaotic, standard errors 0.14 and 0.22 mN over 21 wingbeats, and not monotone, so the bound is 3 x 0.71 mN, 10 %).
What the wake's crossing rule does (``wing_crossing``): until 2026-12-14 wake nodes that would cross a wing were put
back a core radius off it; at 1 m/s the lift then crept up with the steps (21.41, 21.67, 21.84 mN, order 0.52,
Richardson 4.1 %), the hover wake bound read as non-monotone (17.77, 17.47, 17.47 mN: 5.1 %), and the spanwise hover
trend was the same (17.79, 17.95, 18.22 mN). Before that, an offset of 0.05 sqrt(area) (0.02-0.2 mm, shrinking with
the mesh) gave spanwise hover 17.86, 17.99, 18.57 mN (10.3 %) and steps at 1 m/s 21.91, 21.45, 21.50 mN (6.5 %). A
larger core does not cure the rest: 0.3 c (with the core put-back) converges steps at 1 m/s (23.20, 23.16, 23.29 mN,
bound 1.7 %) and brings the other studies within 3.5 %, but lifts 8 % more and the design's UVLM cruise trim then
failed (its first tethered UVLM run, at the quasi-steady start, diverged: the two wings' lattices seen through the
singular guard core; with ``cross_surface_core="wake"``, the default since session 8, it converges); averaging
the wake's normal velocity over four spanwise points per panel changed nothing (17.78, 17.95, 18.22 mN).
The wake's spanwise resolution apart from the lattice's (``wake_span_refinement`` r, wake strips per trailing-edge
panel; hover, wingbeats 4-8, 2026-12-14) shows where the pair's rise comes from. The pair's deficit against the wing
alone (force doubled) depends mainly on how many wake strips each wing sheds, whatever the lattice: 0.79 mN with 10
strips (10 x 1 panels x strips), 0.92-1.01 with 20 (10 x 2, 20 x 1), 0.76-0.77 with 40 (10 x 4, 40 x 1), 0.53-0.55
with 80 (20 x 4, 40 x 2; 80 x 1 settled: 0.60) and 0.47 with 160 (40 x 4: pair 18.62, alone 19.09 mN). It levels off
near 0.5 mN once each wake has 80 strips or more (a strip of 0.6 mm on average, a sixth of the 3.7 mm core). The wing
alone converges to about 19.05 mN (the lattice refined with its wake; a fine wake behind a coarse lattice
over-predicts, 19.35 mN at 10 x 8), so the pair's converged hover lift is near 18.6 mN and the defaults' 17.79 mN
about 4-5 % low, as ``convergence_mesh_hover`` estimates. The pair at 40 panels converges in r (18.25, 18.52, 18.62
mN at r = 1, 2, 4); at 10 panels it does not (17.79, 18.14, 18.50, 18.87 mN at r = 1-8). Resolving the interaction
costs 20 x (20 x 2) to 100 x (40 x 4) the default step.
``convergence_core_radius`` reports the sensitivity to the wake core; ``lev_effect_hover`` the Polhamus switch's.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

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
            "the defaults (2-wingbeat wake, combined core): half-range 1.5 % over wingbeats 3-10, most of it wingbeat "
            "3's transient (session 11; the 1-wingbeat wake with the segment core before: 1.1 %); 5 % is the bound",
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


# --- Convergence of the flapping hawkmoth wing pair ----------------------------------------------------------------
#
# The quantity is the mean over wingbeats TRANSIENT_WINGBEATS + 1 .. N of a tethered run from rest (the starting
# transient is left out; the core-radius and LEV cases keep their wingbeats 2..N), of the wings alone (body="off":
# the isolated body's panel loads do not interact with the wings). Lift is the vertical force F_z; thrust the
# horizontal force F_x along the direction of flight (+x_G; negative = drag).
# Thrust is near zero in hover (and a small difference of large forces at 1 m/s), so its discretisation error is
# measured against the cycle-mean resultant force |F̄|, the force scale of the wing pair; lift's against itself.

#: Forward speed of the 1 m/s case (m/s, issue 2).
FORWARD_SPEED = 1.0
#: Steps per wingbeat at which the UVLM model is meant to run (the defaults' time step), checked by
#: ``convergence_steps_*``.
DEFAULT_STEPS_PER_WINGBEAT = 40
#: Steps per wingbeat of the spanwise studies, as a multiple of the run's (full: 80). A study of one parameter must
#: hold the others' errors small at every level it compares (Roache 1998, cited at MAX_ORDER). At 40 steps the
#: finer spanwise meshes are not resolved in time:
#: - the trailing edge moves up to 8.9 mm per step at 1 m/s (7.7 mm in hover), 2.4 initial core radii, so successive
#:   shed lines do not overlap; vortex-blob discretisations converge when they do (Beale & Majda 1982, "Vortex
#:   methods I", Math. Comp. 39). At 80 steps it is 4.5 mm, and 95 % of the trailing-edge node-steps move less
#:   than one core radius.
#: - at 1 m/s and 40 steps (session 13, the defaults but ``n_span``) the pair is periodic at 10 and 20 panels, but
#:   not at 40 (a +-0.1 mN thrust oscillation with a period of 9-10 wingbeats) or at 80 (bursts to -2.65 mN).
#: - at 80 steps it is periodic at every level: at 40 panels the thrust is -4.4657 mN, repeating to 1e-4 mN from
#:   wingbeat 12 on; at 80 panels it settles to -4.428 mN, by 0.01 mN over wingbeats 8-16.
#: So the 40-step spanwise study measured the time step failing at the finer meshes, not the mesh's error.
#: The single-wing studies (:func:`_single_wing_mesh_case`) keep the run's steps: one wing alone is periodic at 40 steps
#: through 80 panels (to 0.005 mN, session 12).
SPANWISE_STUDY_STEPS_FACTOR = 2
#: Spanwise panels per wing of every quick-mode study (steps, wake bound, chordwise; the spanwise studies start at half
#: of it), fixed so that the quick run's cost does not follow the model default: with a 16-panel default (a trial,
#: session 14) a step costs 2.3 x as much (tethered hover, 40 steps, 8 wingbeats: 7 s against 3 s) and ``fwmav
#: validate --quick`` took 95 s instead of 55 s on 2 workers, where issue 2 asks for under a minute. Quick mode checks
#: that every study runs and orders; the full run judges the defaults.
QUICK_N_SPAN = 10
#: Wingbeats of starting transient left out of every convergence mean (as in the trim's settling window): at the
#: defaults (2-wingbeat wake, combined core) the wingbeat-mean lift from wingbeat 4 on stays within 0.3 % of its later
#: mean in hover (16.98, 17.05, 16.95, 17.05, 16.98, 17.00 mN, a decaying period-2 swing) and 0.1 % at 1 m/s (21.17,
#: 21.22, 21.18, 21.19, 21.19 mN; session 11; with the 1-wingbeat wake before, 0.2 % in both).
TRANSIENT_WINGBEATS = 3
#: Wingbeats averaged after the transient (full, quick) at the default wake bound, where the flow is periodic.
WINDOW_WINGBEATS, WINDOW_WINGBEATS_QUICK = 5, 2
#: Wingbeats averaged by the wake-bound study, whose longer wakes scatter from wingbeat to wingbeat.
CHAOTIC_WINDOW_WINGBEATS = 21
#: Standard errors of a window mean added to its discretisation error (about 95 % of the sampling spread).
SAMPLING_FACTOR = 2.0
#: Safety factor of the uncertainty when the three solutions do not converge monotonically (Eça & Hoekstra 2014,
#: J. Comput. Phys. 262, 104–130, §3.3: U = 3 Δ_max for oscillatory or anomalous convergence).
NON_MONOTONE_FACTOR = 3.0
#: Smallest observed order with which Richardson extrapolation is used; below it (differences that hardly shrink) the
#: error is bounded by NON_MONOTONE_FACTOR x the largest difference (Eça & Hoekstra 2014, §3.3: Richardson only for
#: 0.5 <= p; the extrapolation d23 / (2^p - 1) grows without bound as p -> 0).
MIN_ORDER = 0.5
#: Largest order used in the Richardson estimate: the scheme is at most second order in each parameter (AB2
#: convection, BDF2 dΓ/dt, lumped-vortex lattice); an apparent order above it (a near-cancellation of differences)
#: would understate the error (Roache 1998, "Verification and Validation in Computational Science", §5.9).
MAX_ORDER = 2.0
#: Issue 2's bound on the estimated discretisation error of the cycle-mean lift and thrust at the defaults (the
#: positive power is held to it too).
ERROR_TOLERANCE = 0.03


class CycleMeans(NamedTuple):
    """Window means of a tethered run (SI: N, W) and the standard errors of the two forces' and the power's means."""

    lift: float
    thrust: float
    resultant: float
    power: float
    lift_se: float
    thrust_se: float
    wingbeats: int
    power_se: float = 0.0


def _left_wing_alone(**options: object):
    """The UVLM model with the left wing alone in the air (its own wake, no right wing, no body); the right wing's
    loads are the mirror image of the left's across the body's plane of symmetry, so the pair's force is doubled
    without the two wings seeing each other or each other's wake."""
    from fwmav import uvlm
    from fwmav.aero.base import AeroLoads
    from fwmav.aero.uvlm import UVLMModel

    class LeftWingAlone(UVLMModel):
        def _make_sim(self, dt: float) -> None:
            self._sim = self._simulation(dt, [self._mesh])

        def step(self, t, dt, body, wings) -> AeroLoads:
            if self._sim is None:
                self._make_sim(dt)
            w = wings["left"]
            motion = uvlm.Motion(w.r_hinge_G, w.R_G_w, w.v_hinge_G, w.omega_G)
            loads = self._sim.step([motion], dt, np.array([w.r_hinge_G]))
            y_b = body.R_G_b[:, 1]
            reflect = np.eye(3) - 2.0 * np.outer(y_b, y_b)  # mirror across x_b-z_b; moments are pseudo-vectors
            f, m, zero = loads.force_G[0], loads.moment_G[0], np.zeros(3)
            return AeroLoads(
                {"left": f, "right": reflect @ f, "body": zero}, {"left": m, "right": -reflect @ m, "body": zero}
            )

    return LeftWingAlone(**{**options, "body": "off"})


def hawkmoth_cycle_means(
    speed: float,
    steps: int,
    wingbeats: int,
    transient: int = TRANSIENT_WINGBEATS,
    single_wing: bool = False,
    **options: object,
) -> CycleMeans:
    """Tethered hawkmoth at ``speed`` (m/s along +x_G, stroke plane horizontal) with the UVLM wings: mean lift
    F_z (N), thrust F_x (N), resultant |F̄| (N) and positive mechanical power (W, paper Eq. 12) over wingbeats
    ``transient`` + 1 .. ``wingbeats``, with the standard errors (sample σ/√n) of the lift and thrust means (0 for
    a one-wingbeat window). ``options`` are :class:`fwmav.aero.uvlm.UVLMModel` options (body off unless given).
    ``single_wing``: the left wing alone, its loads mirrored for the right (:func:`_left_wing_alone`)."""
    from fwmav.aero.uvlm import UVLMModel

    if not 0 <= transient < wingbeats:
        raise ValueError(f"transient = {transient}: expected 0 <= transient < wingbeats = {wingbeats}")
    # the options in full (defaults filled in), so that a run asked for twice, with or without a default spelled
    # out (the mesh study's n_chord = 8 level is the step study's 20-step run), is computed once per process
    full = {**UVLMModel().options, "body": "off", **options}
    key = tuple(full.items())
    return _cycle_means(float(speed), int(steps), int(wingbeats), int(transient), bool(single_wing), key)


@functools.cache
def _cycle_means(
    speed: float, steps: int, wingbeats: int, transient: int, single_wing: bool, options: tuple[tuple[str, object], ...]
) -> CycleMeans:
    """:func:`hawkmoth_cycle_means` with its options in full, as a hashable tuple of items."""
    from fwmav.simulate import State, simulate
    from fwmav.vehicle import hawkmoth

    v = hawkmoth()
    start = State.from_euler(pitch=v.stroke_plane_angle, v_G=(speed, 0.0, 0.0))
    opts = dict(options)
    model, model_options = (_left_wing_alone(**opts), None) if single_wing else ("uvlm", opts)
    h = simulate(
        v, model, start, wingbeats=wingbeats, steps_per_wingbeat=steps, mode="tethered", model_options=model_options
    )
    fw = h["wb_aero_force_total_G"][transient:]
    n = fw.shape[0]
    f = fw.mean(axis=0)

    def se(x: np.ndarray) -> float:
        return float(x.std(ddof=1) / math.sqrt(n)) if n > 1 else 0.0

    power = h["wb_power_positive"][transient:]
    return CycleMeans(
        float(f[2]),
        float(f[0]),
        float(np.linalg.norm(f)),
        float(power.mean()),
        se(fw[:, 2]),
        se(fw[:, 0]),
        n,
        se(power),
    )


@dataclass(frozen=True)
class ConvergenceEstimate:
    """Observed order and discretisation error of three solutions a1, a2, a3 at parameters refined by ``ratio``.

    Monotone convergence (the differences keep their sign and shrink at an observed order of at least
    :data:`MIN_ORDER`): Richardson extrapolation with the observed order (capped at :data:`MAX_ORDER`). Otherwise
    the apparent order from the size of the differences, and the error bound :data:`NON_MONOTONE_FACTOR` × the
    largest difference (Eça & Hoekstra 2014). The error of a level adds :data:`SAMPLING_FACTOR` standard errors of
    its window mean (``standard_errors``; zero for a periodic run), so that a wingbeat-to-wingbeat scatter can
    never pass for convergence."""

    values: tuple[float, float, float]
    order: float
    monotone: bool
    extrapolated: float
    standard_errors: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def of(
        cls, values: list[float], ratio: float = 2.0, standard_errors: list[float] | None = None
    ) -> ConvergenceEstimate:
        a1, a2, a3 = values
        se = tuple(float(x) for x in (standard_errors or (0.0, 0.0, 0.0)))
        d12, d23 = a2 - a1, a3 - a2
        if d23 == 0.0:
            return cls((a1, a2, a3), math.inf, True, a3, se)
        order = math.log(abs(d12 / d23)) / math.log(ratio) if d12 != 0.0 else -math.inf
        # Richardson needs an order that can carry an extrapolation: below MIN_ORDER the extrapolated correction
        # d23 / (2^p - 1) blows up, and the bound of the non-monotone case is used instead
        monotone = d12 * d23 > 0 and abs(d23) < abs(d12) and order >= MIN_ORDER
        p = min(order, MAX_ORDER)
        extrapolated = a3 + d23 / (ratio**p - 1.0) if monotone else math.nan
        return cls((a1, a2, a3), order, monotone, extrapolated, se)

    def _significant(self) -> tuple[bool, bool]:
        """Whether each difference, a2 - a1 and a3 - a2, exceeds :data:`SAMPLING_FACTOR` times its sampling noise
        (the two window means' standard errors combined)."""
        v, se = self.values, self.standard_errors
        return tuple(
            abs(v[i + 1] - v[i]) > SAMPLING_FACTOR * math.hypot(se[i], se[i + 1]) and v[i + 1] != v[i] for i in (0, 1)
        )

    @property
    def resolved(self) -> bool:
        """Whether either difference exceeds its sampling noise (else the values agree within their scatter: a
        quantity that is zero within noise, such as the hover thrust)."""
        return any(self._significant())

    @property
    def order_observable(self) -> bool:
        """Whether both differences exceed their sampling noise, so that their ratio, the observed order, is the
        discretisation's and not the scatter's. With one difference within the noise the apparent order reads the
        noise: the 16-panel trial's 1 m/s spanwise lift (session 14) differed by 0.002 mN (0.15 of its noise) then
        0.038 mN, an apparent order of -4.2 that says only that the first difference is unknown."""
        return all(self._significant())

    def error(self, level: int, scale: float) -> float:
        """Estimated error of solution ``level`` (0, 1, 2) relative to ``scale``: discretisation plus sampling."""
        return self.error_of(self.values[level], self.standard_errors[level], scale)

    def error_of(self, value: float, standard_error: float, scale: float) -> float:
        """Estimated error, relative to ``scale``, of a solution ``value`` (window standard error
        ``standard_error``) at this triplet's levels or at a coarser one (the level a fourth run left outside the
        asymptotic range, :func:`_study_runs`): its distance from the Richardson value, or the non-monotone bound
        over every difference including the one from ``value`` to the triplet; plus the sampling."""
        sampling = SAMPLING_FACTOR * standard_error / abs(scale)
        if self.monotone:
            return abs(value - self.extrapolated) / abs(scale) + sampling
        v = self.values
        d = max(abs(v[0] - value), abs(v[1] - v[0]), abs(v[2] - v[1]))
        return NON_MONOTONE_FACTOR * d / abs(scale) + sampling


def convergence_series(
    parameter: str,
    levels: list,
    est: ConvergenceEstimate,
    default_level: int,
    label: str,
    values: list[float] | None = None,
    standard_errors: list[float] | None = None,
) -> dict[str, object]:
    """The data of a convergence row for :attr:`fwmav.validation.CaseResult.series`: ``est``'s values at ``levels``,
    or ``values`` and ``standard_errors`` given for every level (a four-level study, :func:`_study_runs`)."""
    values = list(est.values) if values is None else [float(x) for x in values]
    ses = list(est.standard_errors) if standard_errors is None else [float(x) for x in standard_errors]
    if len(values) != len(levels) or len(ses) != len(levels):
        raise ValueError(f"{len(levels)} levels but {len(values)} values and {len(ses)} standard errors")
    return {
        "parameter": parameter,
        "levels": [float(x) for x in levels],
        "values": values,
        "standard_errors": ses,
        "extrapolated": est.extrapolated if math.isfinite(est.extrapolated) else None,
        "default_level": default_level,
        "label": label,
    }


def _study_runs(levels: list, run: Callable[[object], CycleMeans], quick: bool) -> tuple[list, list[CycleMeans]]:
    """Runs of a convergence study at ``levels`` (the default and its refinements by 2 and 4). In the full study, when
    the lift's two differences do not shrink and both exceed their sampling noise
    (:attr:`ConvergenceEstimate.order_observable`), the default lies outside the asymptotic range, where no order can
    be observed from these three; a fourth level (refined by 8) is run, and :func:`_convergence_results` takes the
    order and the Richardson value from the three finest and judges the default against them (Eça & Hoekstra 2014 ask
    for more than three grids for this reason: the coarsest of a triplet often lies outside the asymptotic range).
    Quick mode keeps three levels: it is coarse by design. Measured (session 12): only the hover wake-bound study adds
    a level, 2/4/8/16 wingbeats (its lift differences are 2.4 and 3.7 times their noise).

    Why both differences (session 15). Until then one difference above the noise was enough, and the 16-panel trial
    default (session 14) added a level to the 1 m/s spanwise study: its lift, 21.199, 21.201, 21.238 mN at 16/32/64
    panels (80 steps), grows by 0.002 mN (0.15 of its noise: a difference that is not known) then 0.038 mN, so 128
    panels ran at 80 steps (45 min), and they were not resolved in time: the window's standard errors grew to 0.015
    mN in lift and thrust (0.001 and 0.006 at 16) and the thrust turned back from -4.482 to -4.378 mN, as 40 panels
    did at 40 steps (see :data:`SPANWISE_STUDY_STEPS_FACTOR`). A growth that the noise can hide is not evidence that
    the default lies outside the asymptotic range; the lift's error there is bounded by 3 x its largest difference
    (0.5 %) either way."""
    runs = [run(x) for x in levels]
    lift = ConvergenceEstimate.of([r.lift for r in runs], standard_errors=[r.lift_se for r in runs])
    v = lift.values
    if not quick and lift.order_observable and abs(v[2] - v[1]) >= abs(v[1] - v[0]):
        levels = [*levels, 2 * levels[-1]]
        runs.append(run(levels[-1]))
    return levels, runs


def _convergence_results(
    name: str,
    parameter: str,
    levels: list,
    default_level: int,
    runs: list[CycleMeans],
    with_power: bool = True,
    condition: str = "",
) -> list[CaseResult]:
    """Order and error at the default level of lift, thrust and positive mechanical power over three runs of
    ``parameter`` at ``levels``, or four (:func:`_study_runs`: the order and the Richardson value from the three
    finest, the default, level 0, judged against them). The power (paper Eq. 12, the aerodynamic and inertial joint
    torques times the joint rates, negative parts dropped) is what the design's energy per altitude integrates; it
    depends on the force's history over the wingbeat, not only on its mean (``with_power=False``: lift and thrust
    only). ``condition``: what the study holds apart from the defaults, appended to the row names (" at 80
    steps/wingbeat")."""
    fine = runs[-3:]
    if len(runs) == 4 and default_level != 0:
        raise ValueError(f"default_level = {default_level}: a four-level study judges its coarsest level, 0")

    def values(what: str, of: list[CycleMeans]) -> tuple[list[float], list[float]]:
        """The means of ``what`` (a :class:`CycleMeans` field) over ``of`` and their standard errors."""
        return [getattr(r, what) for r in of], [getattr(r, f"{what}_se") for r in of]

    def estimate(what: str) -> ConvergenceEstimate:
        means, ses = values(what, fine)
        return ConvergenceEstimate.of(means, standard_errors=ses)

    lift, thrust, power = (estimate(w) for w in ("lift", "thrust", "power"))
    d = runs[default_level]
    resultant = d.resultant
    at = f"{parameter} = {levels[default_level]}{condition}"
    seq = "/".join(f"{x:g}" for x in levels[-3:])
    if len(runs) == 4:
        seq += f" ({levels[0]:g} outside the asymptotic range)"
    seq += condition
    window = f"wingbeats {TRANSIENT_WINGBEATS + 1}-{TRANSIENT_WINGBEATS + runs[0].wingbeats}"
    out = []
    quantities = [
        ("lift", lift, d.lift, "its value", "mN"),
        ("thrust", thrust, resultant, "|F|", "mN"),
    ]
    if with_power:
        quantities.append(("power", power, d.power, "its value", "mW"))
    for what, est, scale, rel, unit in quantities:
        all_values, all_ses = values(what, runs)
        shown = ", ".join(f"{x * 1e3:.4g}" for x in all_values)
        ses = ", ".join(f"{x * 1e3:.2g}" for x in all_ses)
        kind = "Richardson" if est.monotone else f"{NON_MONOTONE_FACTOR:g} x max diff"
        values_text = f"means over {window}: {shown} {unit}, standard errors {ses} {unit}"
        # the power is not in issue 2's list: it is the design's objective (energy per altitude), held to the same
        # 3 %; its order is shown in the text (issue 2 asks the order of lift and thrust)
        source = "the design's energy per altitude (issue 2's 3 %)" if what == "power" else "issue 2"
        if what == "power" or not est.order_observable:
            values_text += f", {'observed' if est.order_observable else 'apparent'} order {est.order:.2f}"
        if what != "power" and est.order_observable:
            out.append(
                CaseResult(
                    name,
                    f"{what}: observed order, {parameter} {seq}",
                    0.0,
                    est.order,
                    0.0,
                    "lower_bound",
                    f"{source}: show the order of convergence ({values_text}); below 0 the differences do not shrink",
                )
            )
        if not est.resolved:
            kind += "; differences within the sampling noise, no order observable"
        elif not est.order_observable:
            kind += "; a difference within the sampling noise, no order observable"
        out.append(
            CaseResult(
                name,
                f"{what}: error at {at} / {rel} ({kind} + {SAMPLING_FACTOR:g} SE)",
                0.0,
                est.error_of(getattr(d, what), getattr(d, f"{what}_se"), scale),
                ERROR_TOLERANCE,
                "absolute",
                f"{source}: at the defaults the estimated discretisation error is below 3 % ({values_text})"
                + ("" if est.monotone else "; not monotone: Eca & Hoekstra 2014 bound"),
                series=convergence_series(
                    parameter + condition,
                    levels,
                    est,
                    default_level,
                    f"cycle-mean {what} ({'W' if unit == 'mW' else 'N'})",
                    values=all_values,
                    standard_errors=all_ses,
                ),
            )
        )
    return out


def _study_mesh(quick: bool) -> dict[str, int]:
    """The mesh options every hawkmoth study holds apart from its own parameter: :data:`QUICK_N_SPAN` spanwise panels
    in quick mode, none (the model defaults) in the full run."""
    return {"n_span": QUICK_N_SPAN} if quick else {}


def _steps_case(speed: float, quick: bool, name: str) -> list[CaseResult]:
    # quick: two levels coarser (10/20/40), the finest level being the cost of the whole study
    default = DEFAULT_STEPS_PER_WINGBEAT // 4 if quick else DEFAULT_STEPS_PER_WINGBEAT
    levels = [default, 2 * default, 4 * default]
    wingbeats = TRANSIENT_WINGBEATS + (WINDOW_WINGBEATS_QUICK if quick else WINDOW_WINGBEATS)
    mesh = _study_mesh(quick)
    levels, runs = _study_runs(levels, lambda n: hawkmoth_cycle_means(speed, n, wingbeats, **mesh), quick)
    return _convergence_results(name, "steps/wingbeat", levels, 0, runs)


def _wake_case(speed: float, quick: bool, name: str) -> list[CaseResult]:
    from fwmav.aero.uvlm import UVLMModel

    default = UVLMModel().options["wake_wingbeats"]
    levels = [default, 2 * default, 4 * default]
    steps = DEFAULT_STEPS_PER_WINGBEAT // 2 if quick else DEFAULT_STEPS_PER_WINGBEAT
    # long windows: with the segment core the longer wakes were chaotic (wingbeat scatter up to 5 % at 1 m/s); with
    # the combined core they are periodic to 0.1 %, and the window costs little next to the 8-wingbeat wake itself
    wingbeats = TRANSIENT_WINGBEATS + (WINDOW_WINGBEATS_QUICK + 1 if quick else CHAOTIC_WINDOW_WINGBEATS)
    mesh = _study_mesh(quick)
    levels, runs = _study_runs(
        levels, lambda w: hawkmoth_cycle_means(speed, steps, wingbeats, wake_wingbeats=w, **mesh), quick
    )
    return _convergence_results(name, "wake bound (wingbeats)", levels, 0, runs)


def _mesh_case(speed: float, quick: bool, name: str) -> list[CaseResult]:
    """The chordwise study at the run's steps per wingbeat, the spanwise one at :data:`SPANWISE_STUDY_STEPS_FACTOR`
    times them (each level resolved in time; see the constant)."""
    from fwmav.aero.uvlm import UVLMModel

    o = UVLMModel().options
    steps = DEFAULT_STEPS_PER_WINGBEAT // 2 if quick else DEFAULT_STEPS_PER_WINGBEAT
    wingbeats = TRANSIENT_WINGBEATS + (WINDOW_WINGBEATS_QUICK if quick else WINDOW_WINGBEATS)
    # quick: one level below the quick mesh in the parameter studied, the other parameter at the quick mesh
    base = {**o, **_study_mesh(quick)}
    mesh = {key: base[key] for key in ("n_chord", "n_span")} if quick else {}
    out = []
    for key, key_steps in (("n_chord", steps), ("n_span", SPANWISE_STUDY_STEPS_FACTOR * steps)):
        default = base[key] // 2 if quick else o[key]
        levels = [default, 2 * default, 4 * default]
        levels, runs = _study_runs(
            levels,
            lambda n, key=key, s=key_steps, mesh=mesh: hawkmoth_cycle_means(speed, s, wingbeats, **{**mesh, key: n}),
            quick,
        )
        condition = "" if key_steps == steps else f" at {key_steps} steps/wingbeat"
        out += _convergence_results(name, key, levels, 0, runs, condition=condition)
    return out


def _single_wing_mesh_case(speed: float, quick: bool, name: str, quick_steps: int) -> list[CaseResult]:
    """The spanwise study of ``convergence_mesh_*`` at ``speed`` (m/s) with the left wing alone in the air (its loads
    mirrored for the right wing, :func:`_left_wing_alone`); ``quick_steps`` steps per wingbeat in quick mode."""
    from fwmav.aero.uvlm import UVLMModel

    o = UVLMModel().options
    steps = quick_steps if quick else DEFAULT_STEPS_PER_WINGBEAT
    wingbeats = TRANSIENT_WINGBEATS + (WINDOW_WINGBEATS_QUICK if quick else WINDOW_WINGBEATS)
    # one wing costs a quarter of the pair: quick keeps the quick mesh's levels (5 spanwise panels lie outside the
    # asymptotic range) and shortens the steps and the window
    base = {**o, **_study_mesh(quick)}["n_span"]
    levels = [base, 2 * base, 4 * base]
    runs = [hawkmoth_cycle_means(speed, steps, wingbeats, single_wing=True, n_span=n) for n in levels]
    # lift and thrust: the single wing tells whether the pair's spanwise trend is the wings' interaction; its power
    # is not part of that question (at 1 m/s, quick, 10/20/40 panels: not monotone, bound 5.0 %, 2026-12-14)
    return _convergence_results(name, "n_span", levels, 0, runs, with_power=False)


@case(
    "convergence_mesh_single_wing",
    "one hawkmoth wing alone in hover: order and error of mean lift in spanwise panels (the pair without its partner)",
)
def convergence_mesh_single_wing(quick: bool) -> list[CaseResult]:
    """The lattice and its own free wake converge in spanwise panels in hover, so what the pair's study does not
    resolve is the two wings' wakes acting on each other."""
    return _single_wing_mesh_case(0.0, quick, "convergence_mesh_single_wing", DEFAULT_STEPS_PER_WINGBEAT // 2)


@case(
    "convergence_mesh_single_wing_forward",
    "one hawkmoth wing alone at 1 m/s: order and error of mean lift/thrust in spanwise panels (no partner)",
)
def convergence_mesh_single_wing_forward(quick: bool) -> list[CaseResult]:
    """The same at 1 m/s, where the pair's spanwise thrust is not converged (-3.50, -3.73, -3.57 mN at 10/20/40) and
    the wing alone is (-3.65, -3.86, -3.98 mN, order 0.8; lift 21.04, 21.15, 21.12 mN, 2026-12-14). Quick mode keeps
    the default steps per wingbeat and shortens the window: at half of them (20) the forward lift is outside the
    asymptotic range in the time step (20.55, 20.70, 20.54 mN at 10/20/40 panels, 3 % below the 40-step values) and
    its spanwise differences do not shrink."""
    return _single_wing_mesh_case(1.0, quick, "convergence_mesh_single_wing_forward", DEFAULT_STEPS_PER_WINGBEAT)


#: Options of ``convergence_wake_span_single_wing``: the configuration in which the wake's spanwise refinement was
#: characterised (the UVLM defaults before session 11).
WAKE_SPAN_STUDY_OPTIONS = {"wake_wingbeats": 1.0, "convection_core": "segment"}


@case(
    "convergence_wake_span_single_wing",
    "one hawkmoth wing in hover: the lift converges as the wake is refined spanwise apart from the lattice",
)
def convergence_wake_span_single_wing(quick: bool) -> list[CaseResult]:
    """``wake_span_refinement`` r = 1, 2, 4 (wake strips per trailing-edge panel) on the wing alone in hover at the
    default lattice (quick: 4 x 6 panels, 20 steps, wingbeats 4-5; full: the defaults, wingbeats 4-8), and the
    steady flat-wake lift slope of an elliptic AR 6 wing at r = 4 against r = 1. What the case checks is the scheme:
    the refined wake converges (the lift's differences shrink at an order of at least 0.8; measured full 18.58,
    19.06, 19.27 mN, order 1.2; quick 17.95, 18.44, 18.67 mN, order 1.05) and leaves linear theory alone (1e-5
    measured). Its limit is not the continuum's: a fine wake behind a coarse lattice over-predicts (19.35 mN at 10
    x 8 against 19.06 at 80 x 1, the lattice refined with its wake), so no error row against 3 % here; see
    :mod:`fwmav.aero.uvlm` (``wake_span_refinement``). The case runs the configuration in which the scheme was
    characterised and these figures were measured: the 1-wingbeat wake convected with the segments' own cores (the
    defaults before session 11, :data:`WAKE_SPAN_STUDY_OPTIONS`). At the session-11 defaults (2-wingbeat wake,
    combined core) the same refinement moves the wing's lift slowly and steadily (full: 17.72, 17.86, 17.98 mN at
    r = 1, 2, 4, order 0.2; quick, 4 x 6 panels: 17.85, 17.84, 17.91 mN with standard errors of 0.14-0.17 mN, the
    coarse lattice's 2-wingbeat wake scattering): the pair's spanwise study, which this tool was built to explain,
    converges there without it (:class:`fwmav.aero.uvlm.UVLMModel`)."""
    from fwmav.validation.uvlm import richardson, steady_lift_slope

    name = "convergence_wake_span_single_wing"
    steps, wingbeats, mesh = (20, 5, {"n_chord": 4, "n_span": 6}) if quick else (40, 8, {})
    options = {**mesh, **WAKE_SPAN_STUDY_OPTIONS}
    lift = [
        hawkmoth_cycle_means(0.0, steps, wingbeats, single_wing=True, wake_span_refinement=r, **options).lift
        for r in (1, 2, 4)
    ]
    order, _ = richardson(lift)
    d1, d2 = lift[1] - lift[0], lift[2] - lift[1]
    return [
        CaseResult(
            name,
            "steady lift slope, elliptic AR 6, 2x8 panels: r = 4 vs r = 1 (1/rad)",
            steady_lift_slope(6.0, 2, 8),
            steady_lift_slope(6.0, 2, 8, wake_span_refinement=4),
            1e-4,
            "relative",
            "a flat steady wake: spreading the trailing vorticity over the strips leaves linear theory (measured "
            "4.52816 vs 4.52823)",
        ),
        CaseResult(
            name,
            "hover lift: second difference over first (r = 1, 2, 4; upper bound 0.57)",
            0.57,
            d2 / d1 if d1 != 0 else math.inf,
            0.0,
            "upper_bound",
            "monotone convergence at an observed order of at least 0.8 (2^-0.8 = 0.57)",
        ),
        CaseResult(
            name,
            "observed order in the wake's spanwise refinement (lower bound 0.8)",
            0.8,
            order,
            0.0,
            "lower_bound",
            "first order or better, as the reconstruction is linear in each strip",
        ),
    ]


@case("convergence_steps_hover", "hawkmoth wing pair in hover: order and error of mean lift/thrust in steps/wingbeat")
def convergence_steps_hover(quick: bool) -> list[CaseResult]:
    return _steps_case(0.0, quick, "convergence_steps_hover")


@case("convergence_steps_forward", "hawkmoth wing pair at 1 m/s: order and error of mean lift/thrust in steps/wingbeat")
def convergence_steps_forward(quick: bool) -> list[CaseResult]:
    return _steps_case(FORWARD_SPEED, quick, "convergence_steps_forward")


@case("convergence_wake_hover", "hawkmoth wing pair in hover: order and error of mean lift/thrust in the wake bound")
def convergence_wake_hover(quick: bool) -> list[CaseResult]:
    return _wake_case(0.0, quick, "convergence_wake_hover")


@case("convergence_wake_forward", "hawkmoth wing pair at 1 m/s: order and error of mean lift/thrust in the wake bound")
def convergence_wake_forward(quick: bool) -> list[CaseResult]:
    return _wake_case(FORWARD_SPEED, quick, "convergence_wake_forward")


@case("convergence_mesh_hover", "hawkmoth wing pair in hover: order and error of mean lift/thrust in chord/span panels")
def convergence_mesh_hover(quick: bool) -> list[CaseResult]:
    return _mesh_case(0.0, quick, "convergence_mesh_hover")


@case(
    "convergence_mesh_forward", "hawkmoth wing pair at 1 m/s: order and error of mean lift/thrust in chord/span panels"
)
def convergence_mesh_forward(quick: bool) -> list[CaseResult]:
    return _mesh_case(FORWARD_SPEED, quick, "convergence_mesh_forward")


#: Initial wake core radii compared by ``convergence_core_radius`` (fractions of the mean chord): the default and
#: half a default either side.
CORE_RADII_CHORDS = (0.1, 0.2, 0.3)
#: Change of the mean thrust between vortex-core choices in an independent flapping free-wake implementation (issue 2:
#: "the mean thrust moved by 30 % between core choices"): the sensitivity this core must stay below.
INDEPENDENT_CORE_SENSITIVITY = 0.30


@case("convergence_core_radius", "hawkmoth wing pair: sensitivity of mean lift/thrust to the wake core radius")
def convergence_core_radius(quick: bool) -> list[CaseResult]:
    """Mean lift and thrust (hover, 1 m/s) at initial wake core radii 0.1, 0.2 (default) and 0.3 mean chords, with
    the default Lamb–Oseen growth. Reported: the largest change over the range relative to the default run (lift
    against its value, thrust against the mean resultant force), against the independent implementation's 30 %."""
    steps, wingbeats = (20, 3) if quick else (DEFAULT_STEPS_PER_WINGBEAT, 4)
    name = "convergence_core_radius"
    out = []
    for label, speed in (("hover", 0.0), ("1 m/s", FORWARD_SPEED)):
        runs = [
            hawkmoth_cycle_means(speed, steps, wingbeats, transient=1, core_radius_chords=r) for r in CORE_RADII_CHORDS
        ]
        ref = runs[CORE_RADII_CHORDS.index(0.2)]
        for what, k, scale in (("lift", 0, ref[0]), ("thrust", 1, ref[2])):
            vals = ", ".join(f"{r[k] * 1e3:.3f}" for r in runs)
            spread = (max(r[k] for r in runs) - min(r[k] for r in runs)) / abs(scale)
            out.append(
                CaseResult(
                    name,
                    f"{label}: {what} range over r_c0 = 0.1-0.3 c / default",
                    INDEPENDENT_CORE_SENSITIVITY,
                    spread,
                    0.0,
                    "upper_bound",
                    f"values {vals} mN; issue 2: an independent implementation's mean thrust moved by 30 % between "
                    "core choices",
                )
            )
    return out


@case("lev_effect_hover", "hawkmoth wing pair in hover: the Polhamus LEV switch's effect on mean lift and power")
def lev_effect_hover(quick: bool) -> list[CaseResult]:
    """Mean lift and positive mechanical power (paper Eq. 12) of the tethered hovering hawkmoth with the LEV model
    off and on (Polhamus suction analogy). Nguyen, Han & Han 2016 (J. Aircraft 53(6)) introduced the analogy in
    their extended UVLM because the plain UVLM under-predicts the force of insect wings at high incidence: with it
    the suction force that attached flow puts in the plane of the plate acts normal to it, so the lift (the wing
    pitched at 30–60 deg mid-stroke) and the profile drag, hence the power, both rise. Checked: both go up."""
    steps, wingbeats = (20, 3) if quick else (DEFAULT_STEPS_PER_WINGBEAT, 5)
    off = hawkmoth_cycle_means(0.0, steps, wingbeats, transient=1, lev="off")
    on = hawkmoth_cycle_means(0.0, steps, wingbeats, transient=1, lev="polhamus")
    name = "lev_effect_hover"
    note = "Nguyen et al. 2016: the leading-edge suction analogy raises the force of a flapping insect wing"
    return [
        CaseResult(
            name,
            "mean lift, LEV on / off",
            1.0,
            on[0] / off[0],
            0.0,
            "lower_bound",
            f"{on[0] * 1e3:.3f} / {off[0] * 1e3:.3f} mN; {note}",
        ),
        CaseResult(
            name,
            "mean positive power, LEV on / off",
            1.0,
            on[3] / off[3],
            0.0,
            "lower_bound",
            f"{on[3] * 1e3:.2f} / {off[3] * 1e3:.2f} mW; {note}; the rotated suction is drag as well as lift",
        ),
    ]
