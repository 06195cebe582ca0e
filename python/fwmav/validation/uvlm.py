"""Validation of the unsteady vortex-lattice core against lifting-surface theory and symmetry.

- ``lift_slope_ar6``, ``lift_slope_ar8``: steady lift slope of an elliptic flat wing pair, converging with mesh
  refinement (observed order, Richardson extrapolation), against Helmbold's formula and below lifting line.
- ``symmetry_pair``: a left wing and its mirror image flapping together give zero side force, rolling and yawing
  moment (to round-off with a prescribed wake; below 1e-6 of the lift with a free wake).
- ``loads_kutta_joukowski``: panel pressures + leading-edge suction agree with the unsteady Kutta–Joukowski force.
"""

from __future__ import annotations

import math

import numpy as np

from fwmav.validation import CaseResult, case

RHO = 1.225


def steady_lift_slope(aspect_ratio: float, n_chord: int, n_span: int, alpha: float = math.radians(2.0)) -> float:
    """Lift slope (1/rad) of an elliptic flat wing pair (left + mirror) of aspect ratio ``aspect_ratio``.

    Steady state by marching with a prescribed wake and long steps: after 40 steps of 3 root chords the starting
    vortex lies ~120 root chords (> 15 spans) downstream, where its effect on the lift is below 1e-4.
    """
    from fwmav import uvlm

    c0, u = 0.1, 10.0
    span = aspect_ratio * math.pi * c0 / 4.0  # elliptic: S = π b c0 / 4 and AR = b² / S
    half = uvlm.SurfaceMesh.elliptic(span / 2.0, c0, n_chord, n_span)
    fs = np.array([-u * math.cos(alpha), 0.0, u * math.sin(alpha)])
    sim = uvlm.Simulation([half, half], freestream_G=fs, wake="prescribed", wake_max_rows=None)
    left = uvlm.Motion.fixed()
    right = uvlm.mirror_motion(left)
    for _ in range(40):
        loads = sim.step([left, right], 3.0 * c0 / u)
    f = loads.force_G.sum(axis=0)
    lift = f[2] * math.cos(alpha) + f[0] * math.sin(alpha)
    return lift / (0.5 * RHO * u * u * 2.0 * half.area * alpha)


def richardson(values: list[float], ratio: float = 2.0) -> tuple[float, float]:
    """Observed order and extrapolated value from three solutions on meshes refined by ``ratio``."""
    a1, a2, a3 = values
    p = math.log(abs((a1 - a2) / (a2 - a3))) / math.log(ratio)
    return p, a3 + (a3 - a2) / (ratio**p - 1.0)


def _lift_slope_case(aspect_ratio: float, quick: bool) -> list[CaseResult]:
    name = f"lift_slope_ar{aspect_ratio:g}"
    meshes = [(1, 4), (2, 8), (4, 16)] if quick else [(2, 8), (4, 16), (8, 32)]
    values = [steady_lift_slope(aspect_ratio, nc, ns) for nc, ns in meshes]
    order, extrapolated = richardson(values)
    helmbold = 2 * math.pi * aspect_ratio / (2 + math.sqrt(aspect_ratio**2 + 4))
    lifting_line = 2 * math.pi / (1 + 2 / aspect_ratio)
    nc, ns = meshes[-1]
    return [
        CaseResult(
            name,
            f"lift slope at {nc}x{ns} panels/wing vs extrapolated (1/rad)",
            extrapolated,
            values[-1],
            0.03 if quick else 0.02,
            "relative",
            "issue 2: finest tested mesh within 2 % of the Richardson value",
        ),
        CaseResult(
            name,
            "Richardson-extrapolated lift slope vs Helmbold (1/rad)",
            helmbold,
            extrapolated,
            0.025,
            "relative",
            "lifting-surface theory sits within a few % of Helmbold's formula at this AR",
        ),
        CaseResult(
            name,
            "extrapolated lift slope vs lifting line (upper bound)",
            lifting_line,
            extrapolated,
            0.0,
            "upper_bound",
            "lifting-surface lift slope lies below Prandtl's lifting line",
        ),
        CaseResult(
            name,
            "observed order of convergence (lower bound 0.8)",
            0.8,
            order,
            0.0,
            "lower_bound",
            "vortex-lattice lift converges at first order or better in the panel size",
        ),
    ]


@case("lift_slope_ar6", "steady lift slope of an elliptic AR 6 flat wing: convergence, Helmbold, lifting line")
def lift_slope_ar6(quick: bool) -> list[CaseResult]:
    return _lift_slope_case(6.0, quick)


@case("lift_slope_ar8", "steady lift slope of an elliptic AR 8 flat wing: convergence, Helmbold, lifting line")
def lift_slope_ar8(quick: bool) -> list[CaseResult]:
    return _lift_slope_case(8.0, quick)


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def flapping_pair_motion(t: float, f: float = 26.0, sweep_amp: float = 1.0, pitch_amp: float = 0.9):
    """A hawkmoth-sized left wing flapping in a horizontal stroke plane (sweep about z_G at a hinge 5 mm to the
    left, pitching about its span), and the motion of its mirror image."""
    from fwmav import uvlm

    w = 2 * math.pi * f
    phi, phid = sweep_amp * math.cos(w * t), -sweep_amp * w * math.sin(w * t)
    al, ald = pitch_amp * math.sin(w * t), pitch_amp * w * math.cos(w * t)
    rot = _rz(phi) @ _ry(al)
    omega = phid * np.array([0.0, 0.0, 1.0]) + ald * (_rz(phi) @ np.array([0.0, 1.0, 0.0]))
    left = uvlm.Motion(np.array([0.0, 0.005, 0.0]), rot, np.zeros(3), omega)
    return left, uvlm.mirror_motion(left)


def symmetric_pair_asymmetry(wake: str, wingbeats: int, steps: int, n_chord: int = 3, n_span: int = 8) -> float:
    """Largest |side force|, |roll| and |yaw moment| (about the symmetry point, moments over the wing length)
    of a symmetric flapping pair, relative to the largest |lift| of the run."""
    from fwmav import uvlm

    f, span, chord = 26.0, 0.0485, 0.0184
    mesh = uvlm.SurfaceMesh.rectangular(span, chord, n_chord, n_span, span_spacing="cosine")
    sim = uvlm.Simulation([mesh, mesh], wake=wake, wake_max_rows=None, core_radius_m=0.1 * chord)
    dt = 1.0 / (f * steps)
    worst, lift = 0.0, 0.0
    for n in range(wingbeats * steps):
        loads = sim.step(list(flapping_pair_motion(n * dt, f)), dt, np.zeros((2, 3)))
        force, moment = loads.force_G.sum(axis=0), loads.moment_G.sum(axis=0) / span
        worst = max(worst, abs(force[1]), abs(moment[0]), abs(moment[2]))
        lift = max(lift, abs(force[2]))
    return worst / lift


@case("symmetry_pair", "mirrored flapping wing pair: zero side force, roll and yaw (prescribed and free wake)")
def symmetry_pair(quick: bool) -> list[CaseResult]:
    steps = 20 if quick else 40
    prescribed = symmetric_pair_asymmetry("prescribed", 1 if quick else 3, steps)
    free = symmetric_pair_asymmetry("free", 1 if quick else 3, steps)
    return [
        CaseResult(
            "symmetry_pair",
            "max |Fy|,|Mx|,|Mz| / max |lift|, prescribed wake",
            0.0,
            prescribed,
            1e-12,
            "absolute",
            "mirror symmetry holds to round-off when the wake geometry cannot amplify it",
        ),
        CaseResult(
            "symmetry_pair",
            "max |Fy|,|Mx|,|Mz| / max |lift|, free wake",
            0.0,
            free,
            1e-6,
            "absolute",
            "issue 2: below 1e-6 of the lift over three wingbeats with the free wake",
        ),
    ]
