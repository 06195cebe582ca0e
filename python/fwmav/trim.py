"""Trim search (Kim et al. 2015, Bioinspir. Biomim.; paper §3.1, Eqs. 6-9).

A trim at forward speed U (m/s, along +x_G; 0 is hover) is a set of wing kinematic parameters and a body attitude
for which the wingbeat-averaged applied force and moment vanish (Eqs. 7-8) while the body moves at
``x̄ = [U, 0, 0, 0, 0, 0]`` (Eq. 9). It is found in two stages, as in Kim et al.'s flowchart:

1. **Kinematics and attitude** (tethered runs, :func:`fwmav.simulate.simulate` with ``mode='tethered'``: body at
   constant velocity ``(U, 0, 0)`` in G and fixed attitude). The residual is the wingbeat-averaged load the tether
   applies, with its sign reversed, i.e. aerodynamics + gravity + wing inertia averaged over the last wingbeat of
   the run (the wing inertial part averages to zero over a periodic stroke, so this is Eqs. 7-8 exactly)::

       r = [F̄_x / (m g), F̄_z / (m g), M̄_y / (m g c̄)]         (G axes, moment about the body centre of mass)

   Newton iteration on ``r(x)`` over the free parameters x (default ``frequency, sweep_bias, body_pitch``: three
   parameters for the three longitudinal criteria), with a forward-difference Jacobian whose steps are listed in
   :data:`PARAMETERS` (and printed), updated by Broyden's rank-one formula between refreshes, a backtracking line
   search on ``|r|`` (Armijo, halving up to 5 times) and a per-parameter step limit. The lateral criteria
   (F̄_y, M̄_x, M̄_z) vanish by the left-right symmetry of the vehicle and kinematics; they are checked, not solved.
   Convergence: every component of ``F̄/(m g)`` below ``force_tol`` (default 1e-3) and of ``M̄/(m g c̄)`` below
   ``moment_tol`` (default 1e-3). On failure the result names the criterion that did not converge.

2. **Periodic initial state** (free flight). With the trimmed kinematics, the initial body velocity, pitch rate
   and pitch at the start of a wingbeat are chosen so that the free flight has the averages of Eq. 9 over its
   first wingbeat: ``ū_G = U, w̄_G = 0, q̄ = 0, θ̄ = θ_trim`` (lateral states zero by symmetry). The first guess
   integrates the tethered run's oscillating load once (body acceleration ≈ applied load / system mass and
   inertia), then a Newton shooting on one-wingbeat free-flight runs refines it (``periodic='shooting'``).
   The result reports the periodicity defect ``x(T) - x(0)``.

Tethered runs last ``wingbeats_per_run`` wingbeats (model dependent default: the quasi-steady model is stateless,
so 2 suffice and the second repeats the first; the UVLM wake needs more). The averaged loads of consecutive
wingbeats of the final run are kept in :attr:`TrimResult.settling` to show the transient has settled.

A quasi-steady trim seeds a UVLM trim (``seed='quasi-steady'``): its parameters are the first guess and its
Jacobian the first Jacobian, so the UVLM Newton iteration starts without finite differences.

Units: SI inside (rad, Hz, m/s); degrees only in printed tables, JSON keys ending ``_deg`` and the CLI.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from fwmav.errors import ConfigError, SolverError, invalid
from fwmav.kinematics import FourierSeries, WingKinematics

# --- free parameters --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Parameter:
    """A trim parameter: its SI unit, display unit and factor, finite-difference step and Newton step limit (SI)."""

    name: str
    unit: str
    display_unit: str
    display_factor: float
    fd_step: float
    max_step: float
    description: str


_DEG = math.degrees(1.0)

#: Every parameter the trim can free, with the finite-difference step (forward differences) and the largest Newton
#: step allowed per iteration. Steps are about 0.4 % of the hover frequency and 0.5 deg for angles: large enough
#: that the change of the averaged load (≈ 1e-2 m g) stands far above the run-to-run noise of a settled UVLM
#: run (≈ 1e-5 m g), small enough that the truncation error of the difference stays below 1 % of the derivative.
PARAMETERS: dict[str, Parameter] = {
    p.name: p
    for p in (
        Parameter("frequency", "Hz", "Hz", 1.0, 0.1, 4.0, "flapping frequency f"),
        Parameter(
            "sweep_bias", "rad", "deg", _DEG, math.radians(0.5), math.radians(10.0),
            "mean sweep angle φ0 = a0/2 of the sweep series (positive toward the tail)",
        ),
        Parameter(
            "mean_rotation", "rad", "deg", _DEG, math.radians(0.5), math.radians(10.0),
            "mean rotation angle α0 = a0/2 of the rotation series (both wings)",
        ),
        Parameter(
            "elevation_bias", "rad", "deg", _DEG, math.radians(0.5), math.radians(10.0),
            "mean elevation angle = a0/2 of the elevation series",
        ),
        Parameter(
            "stroke_amplitude", "rad", "deg", _DEG, math.radians(0.5), math.radians(15.0),
            "peak-to-peak sweep (the sweep harmonics are scaled)",
        ),
        Parameter(
            "body_pitch", "rad", "deg", _DEG, math.radians(0.5), math.radians(15.0),
            "body pitch θ, positive nose-up",
        ),
    )
}

#: Default free parameters: frequency (sets F_z), sweep bias (moves the mean lift fore-aft, sets M_y) and body pitch
#: (tilts the stroke plane, sets F_x) for the three longitudinal criteria.
DEFAULT_FREE = ("frequency", "sweep_bias", "body_pitch")

LONGITUDINAL_CRITERIA = ("Fx", "Fz", "My")
LATERAL_CRITERIA = ("Fy", "Mx", "Mz")

#: tethered wingbeats per run by model (the UVLM wake needs a few wingbeats to settle)
DEFAULT_WINGBEATS_PER_RUN = {"quasi-steady": 2, "uvlm": 4, "none": 1}


def parse_free(free: str | Sequence[str] | None) -> tuple[str, ...]:
    """Validate free-parameter names (a comma-separated string or a sequence); ``None`` gives the default."""
    if free is None:
        return DEFAULT_FREE
    names = [s.strip() for s in free.split(",")] if isinstance(free, str) else [str(s).strip() for s in free]
    names = [n for n in names if n]
    for n in names:
        if n not in PARAMETERS:
            raise invalid("free trim parameter", n, f"one of {', '.join(PARAMETERS)}")
    if len(set(names)) != len(names):
        raise invalid("free trim parameters", names, "distinct names")
    if len(names) < len(LONGITUDINAL_CRITERIA):
        raise invalid(
            "free trim parameters",
            names,
            f"at least {len(LONGITUDINAL_CRITERIA)} names for the {len(LONGITUDINAL_CRITERIA)} longitudinal criteria "
            f"(F_x, F_z, M_y), e.g. {','.join(DEFAULT_FREE)}",
        )
    return tuple(names)


def get_parameter(vehicle: Any, pitch: float, name: str) -> float:
    """Current value (SI) of parameter ``name`` for ``vehicle`` flown at body ``pitch`` (rad)."""
    k = vehicle.kinematics
    if name == "frequency":
        return float(k.frequency)
    if name == "sweep_bias":
        return float(k.sweep.mean)
    if name == "mean_rotation":
        return float(k.rotation.mean)
    if name == "elevation_bias":
        return float(k.elevation.mean)
    if name == "stroke_amplitude":
        return float(k.sweep.peak_to_peak())
    if name == "body_pitch":
        return float(pitch)
    raise invalid("trim parameter", name, f"one of {', '.join(PARAMETERS)}")


def apply_parameters(vehicle: Any, pitch: float, values: dict[str, float]) -> tuple[Any, float]:
    """A copy of ``vehicle`` with the kinematic parameters in ``values`` (SI) applied, and the body pitch (rad)."""
    k = vehicle.kinematics
    sweep, rot, elev, freq = k.sweep, k.rotation, k.elevation, k.frequency
    for name, value in values.items():
        v = float(value)
        if not math.isfinite(v):
            raise invalid(f"trim parameter {name}", value, "a finite number")
        if name == "frequency":
            if v <= 0:
                raise SolverError(f"trim search left the physical range: frequency {v:.4g} Hz <= 0")
            freq = v
        elif name == "sweep_bias":
            sweep = replace(sweep, a0=2.0 * v)
        elif name == "mean_rotation":
            rot = replace(rot, a0=2.0 * v)
        elif name == "elevation_bias":
            elev = replace(elev, a0=2.0 * v)
        elif name == "stroke_amplitude":
            pp = sweep.peak_to_peak()
            if pp <= 0 or v <= 0:
                raise SolverError(f"trim search left the physical range: stroke amplitude {math.degrees(v):.4g} deg")
            s = v / pp
            sweep = FourierSeries(sweep.a0, tuple(s * a for a in sweep.a), tuple(s * b for b in sweep.b))
        elif name == "body_pitch":
            pitch = v
        else:
            raise invalid("trim parameter", name, f"one of {', '.join(PARAMETERS)}")
    kin = WingKinematics(frequency=freq, sweep=sweep, elevation=elev, rotation=rot)
    return vehicle.with_(kinematics=kin), float(pitch)


# --- settings -----------------------------------------------------------------------------------------------------


@dataclass
class TrimSettings:
    """Options of the trim search; every field has a default and a description (``TrimSettings.describe()``)."""

    steps_per_wingbeat: int = field(default=40, metadata={"doc": "time steps per wingbeat of every run"})
    wingbeats_per_run: int | None = field(
        default=None,
        metadata={"doc": "tethered wingbeats per run; averages are taken over the last (default by model: "
                  "quasi-steady 2, uvlm 4)"},
    )
    force_tol: float = field(default=1e-3, metadata={"doc": "|F̄_i| / (m g) below this for every component"})
    moment_tol: float = field(default=1e-3, metadata={"doc": "|M̄_i| / (m g c̄) below this for every component"})
    max_iterations: int = field(default=25, metadata={"doc": "Newton iterations before giving up"})
    jacobian: str = field(
        default="broyden",
        metadata={"doc": "'broyden' (finite differences once, rank-one updates, refreshed when the line search "
                  "fails) or 'finite-difference' (fresh finite differences every iteration)"},
    )
    periodic: str = field(
        default="shooting",
        metadata={"doc": "periodic initial state: 'shooting' (Newton on one-wingbeat free flights), 'estimate' "
                  "(first-order integration of the tethered load only) or 'none'"},
    )
    periodic_tol: float = field(
        default=1e-3, metadata={"doc": "shooting: |ū - U|, |w̄| (m/s), |q̄| (rad/s / 10) and |θ̄ - θ| (rad) below this"}
    )
    model_options: dict[str, Any] = field(default_factory=dict, metadata={"doc": "options of the aerodynamic model"})

    def __post_init__(self) -> None:
        if int(self.steps_per_wingbeat) != self.steps_per_wingbeat or self.steps_per_wingbeat < 4:
            raise invalid("steps_per_wingbeat", self.steps_per_wingbeat, "an integer >= 4")
        if self.wingbeats_per_run is not None and (
            int(self.wingbeats_per_run) != self.wingbeats_per_run or self.wingbeats_per_run < 1
        ):
            raise invalid("wingbeats_per_run", self.wingbeats_per_run, "an integer >= 1")
        for name in ("force_tol", "moment_tol", "periodic_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise invalid(name, v, "a number > 0")
        if int(self.max_iterations) != self.max_iterations or self.max_iterations < 1:
            raise invalid("max_iterations", self.max_iterations, "an integer >= 1")
        if self.jacobian not in ("broyden", "finite-difference"):
            raise invalid("jacobian", self.jacobian, "'broyden' or 'finite-difference'")
        if self.periodic not in ("shooting", "estimate", "none"):
            raise invalid("periodic", self.periodic, "'shooting', 'estimate' or 'none'")

    @classmethod
    def describe(cls) -> str:
        from dataclasses import fields

        rows = []
        for f in fields(cls):
            default = f.default if f.default_factory is field().default_factory else f.default_factory()  # type: ignore[misc]
            rows.append(f"{f.name:20s} {default!r:>12}  {f.metadata.get('doc', '')}")
        return "\n".join(rows)

    def runs_for(self, model: str) -> int:
        if self.wingbeats_per_run is not None:
            return int(self.wingbeats_per_run)
        return DEFAULT_WINGBEATS_PER_RUN.get(model, 4)


# --- tethered evaluation ----------------------------------------------------------------------------------------


@dataclass
class TetheredLoads:
    """Wingbeat-averaged applied load of a tethered run (aerodynamics + gravity + wing inertia, = -tether load).

    ``force_G`` (N) and ``moment_G`` (N m, about the body centre of mass) of the last wingbeat; ``per_wingbeat``:
    the same for every wingbeat of the run (rows ``[Fx, Fy, Fz, Mx, My, Mz]``); ``power_w``: mean positive
    mechanical power of the last wingbeat (paper Eq. 12); ``wingbeats``: wingbeats simulated."""

    force_G: np.ndarray
    moment_G: np.ndarray
    per_wingbeat: np.ndarray
    power_w: float
    wingbeats: int
    history: Any = None


def tethered_loads(
    vehicle: Any,
    speed: float,
    pitch: float,
    model: str | Any = "quasi-steady",
    *,
    wingbeats: int = 2,
    steps_per_wingbeat: int = 40,
    model_options: dict[str, Any] | None = None,
    roll: float = 0.0,
    v_b: np.ndarray | None = None,
    keep_history: bool = False,
) -> TetheredLoads:
    """One tethered run: body at constant velocity and attitude (``roll``, ``pitch``, rad).

    The velocity is ``(speed, 0, 0)`` in G, or ``R_G_b @ v_b`` when body-axis components ``v_b`` are given.
    ``model``: a model name or an :class:`fwmav.aero.base.AeroModel` instance."""
    from fwmav.frames import R_G_b_from_euler
    from fwmav.simulate import State, simulate

    R = R_G_b_from_euler(roll, pitch, 0.0)
    v_G = np.array([speed, 0.0, 0.0]) if v_b is None else R @ np.asarray(v_b, dtype=float)
    state = State(np.zeros(3), R, v_G, np.zeros(3))
    opts = model_options if isinstance(model, str) else None
    h = simulate(
        vehicle, model, state, wingbeats=int(wingbeats), steps_per_wingbeat=int(steps_per_wingbeat),
        mode="tethered", model_options=opts or None,
    )
    F = -np.asarray(h["wb_external_force_G"])
    M = -np.asarray(h["wb_external_moment_G"])
    per = np.concatenate([F, M], axis=1)
    return TetheredLoads(F[-1].copy(), M[-1].copy(), per, float(h["wb_power_positive"][-1]), int(wingbeats),
                         h if keep_history else None)


# --- result -----------------------------------------------------------------------------------------------------


@dataclass
class TrimIteration:
    """One Newton iterate: parameter values (SI), residuals by criterion, line-search step length, runs so far."""

    iteration: int
    values: dict[str, float]
    residuals: dict[str, float]
    step_length: float
    jacobian: str
    runs: int
    wingbeats: int

    def as_dict(self) -> dict[str, Any]:
        return {
            "iteration": self.iteration,
            "values": {k: _display(k, v) for k, v in self.values.items()},
            "values_units": {k: PARAMETERS[k].display_unit for k in self.values},
            "residuals": self.residuals,
            "step_length": self.step_length,
            "jacobian": self.jacobian,
            "runs": self.runs,
            "wingbeats": self.wingbeats,
        }


def _display(name: str, value: float) -> float:
    return float(value) * PARAMETERS[name].display_factor


@dataclass
class TrimResult:
    """A trimmed flight condition, reusable by stability, climb, control and design.

    Fields (SI unless a name says otherwise): ``converged``; ``failure`` (None, or which criterion did not
    converge and why); ``speed_m_s``; ``model``; ``free`` (names); ``parameters`` (every parameter of
    :data:`PARAMETERS` at the trim, SI); ``frequency_hz``; ``body_pitch_rad``; ``power_w`` (mean positive mechanical
    power, paper Eq. 12); ``force_G``/``moment_G`` (residual averaged load, N, N m); ``force_residual_over_weight``
    and ``moment_residual_nondim`` (the largest component of ``F̄/(m g)`` and ``M̄/(m g c̄)``);
    ``lateral_residual`` (largest of |F̄_y|/(m g), |M̄_x|, |M̄_z|/(m g c̄): the symmetry check); ``iterations``
    (:class:`TrimIteration` list); ``fd_steps`` (SI, by name); ``jacobian`` (d r / d x at the last refresh or
    update, SI parameter units); ``wingbeats_simulated`` (tethered + free); ``runs``; ``wall_time_s``;
    ``settling`` (per-wingbeat averaged loads of the final tethered run, rows ``[Fx, Fy, Fz, Mx, My, Mz]`` over
    ``m g`` and ``m g c̄``); ``vehicle`` (with the trimmed kinematics applied); ``initial_state`` (the periodic
    initial state, :class:`fwmav.simulate.State`, or None); ``periodic`` (details of the shooting: averages over
    the first wingbeat, defect ``x(T) - x(0)``, iterations)."""

    converged: bool
    failure: str | None
    speed_m_s: float
    model: str
    free: tuple[str, ...]
    parameters: dict[str, float]
    frequency_hz: float
    body_pitch_rad: float
    power_w: float
    force_G: np.ndarray
    moment_G: np.ndarray
    force_residual_over_weight: float
    moment_residual_nondim: float
    lateral_residual: float
    iterations: list[TrimIteration]
    fd_steps: dict[str, float]
    jacobian: np.ndarray
    wingbeats_simulated: int
    runs: int
    wall_time_s: float
    settling: np.ndarray
    vehicle: Any
    initial_state: Any
    periodic: dict[str, Any]
    settings: TrimSettings
    force_tol: float = 1e-3
    moment_tol: float = 1e-3

    @property
    def body_pitch_deg(self) -> float:
        return math.degrees(self.body_pitch_rad)

    @property
    def weight(self) -> float:
        return float(self.vehicle.weight)

    @property
    def moment_scale(self) -> float:
        """m g c̄ (N m), the scale of the moment residual."""
        return float(self.vehicle.weight * self.vehicle.planform.mean_chord)

    # --- output -------------------------------------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """JSON-ready summary (the ``fwmav trim --json`` object)."""
        free_disp = {
            f"{n}_{PARAMETERS[n].display_unit.lower()}": _display(n, self.parameters[n]) for n in self.free
        }
        out: dict[str, Any] = {
            "converged": self.converged,
            "failure": self.failure,
            "speed_m_s": self.speed_m_s,
            "model": self.model,
            "frequency_hz": self.frequency_hz,
            "body_pitch_deg": self.body_pitch_deg,
            "power_w": self.power_w,
            "force_residual_over_weight": self.force_residual_over_weight,
            "moment_residual_nondim": self.moment_residual_nondim,
            "lateral_residual": self.lateral_residual,
            "force_tol": self.force_tol,
            "moment_tol": self.moment_tol,
            "free": list(self.free),
            "free_parameters": free_disp,
            **free_disp,
            "parameters": {f"{n}_{PARAMETERS[n].display_unit.lower()}": _display(n, v)
                           for n, v in self.parameters.items()},
            "iterations": len(self.iterations) - 1,
            "runs": self.runs,
            "wingbeats_simulated": self.wingbeats_simulated,
            "wall_time_s": self.wall_time_s,
        }
        return out

    def to_dict(self) -> dict[str, Any]:
        """Everything needed to rebuild the result (:meth:`load`): summary, history, kinematics, state."""
        k = self.vehicle.kinematics

        def series(s: FourierSeries) -> dict[str, Any]:
            return {"a0": s.a0, "a": list(s.a), "b": list(s.b)}

        st = self.initial_state
        return {
            "format": "fwmav-trim-1",
            **self.summary(),
            "parameters_si": self.parameters,
            "body_pitch_rad": self.body_pitch_rad,
            "force_G_N": self.force_G.tolist(),
            "moment_G_Nm": self.moment_G.tolist(),
            "fd_steps_si": self.fd_steps,
            "jacobian_si": self.jacobian.tolist(),
            "criteria": list(LONGITUDINAL_CRITERIA),
            "history": [it.as_dict() for it in self.iterations],
            "settling_rows": "per wingbeat [Fx, Fy, Fz]/(m g), [Mx, My, Mz]/(m g c)",
            "settling": self.settling.tolist(),
            "periodic": _jsonable(self.periodic),
            "vehicle_name": self.vehicle.name,
            "vehicle_source": self.vehicle.source,
            "kinematics_rad": {
                "frequency": k.frequency,
                "sweep": series(k.sweep),
                "elevation": series(k.elevation),
                "rotation": series(k.rotation),
            },
            "initial_state": None
            if st is None
            else {"r_G": st.r_G.tolist(), "R_G_b": st.R_G_b.tolist(), "v_G": st.v_G.tolist(),
                  "omega_b": st.omega_b.tolist()},
            "settings": {k2: v for k2, v in self.settings.__dict__.items()},
        }

    def save(self, path: str | Path) -> Path:
        """Write the result as JSON (``path``, ``.json`` added when missing); :meth:`load` reads it back."""
        p = Path(path)
        if p.suffix != ".json":
            p = p.with_name(p.name + ".json")
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(self.to_dict(), indent=2, default=_json_default))
        return p

    @classmethod
    def load(cls, path: str | Path, vehicle: Any = None) -> TrimResult:
        """Read a saved trim. The base vehicle is rebuilt from its recorded source (the built-in hawkmoth or a
        TOML path) unless ``vehicle`` is given; the trimmed kinematics are then applied to it."""
        from fwmav.simulate import State
        from fwmav.vehicle import hawkmoth, load_vehicle

        p = Path(path)
        try:
            d = json.loads(p.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise invalid("trim file", str(p), f"a readable JSON file written by TrimResult.save ({exc})") from None
        if d.get("format") != "fwmav-trim-1":
            raise invalid("trim file format", d.get("format"), "'fwmav-trim-1'")
        if vehicle is None:
            src = d.get("vehicle_source") or ""
            vehicle = hawkmoth() if src in ("", "fwmav/data/hawkmoth.toml") else load_vehicle(src)
        kd = d["kinematics_rad"]

        def series(s: dict[str, Any]) -> FourierSeries:
            return FourierSeries(s["a0"], tuple(s["a"]), tuple(s["b"]))

        kin = WingKinematics(kd["frequency"], series(kd["sweep"]), series(kd["elevation"]), series(kd["rotation"]))
        veh = vehicle.with_(kinematics=kin)
        st = d.get("initial_state")
        state = None if st is None else State(np.array(st["r_G"]), np.array(st["R_G_b"]), np.array(st["v_G"]),
                                              np.array(st["omega_b"]))
        iters = [
            TrimIteration(
                h["iteration"],
                {k: v / PARAMETERS[k].display_factor for k, v in h["values"].items()},
                h["residuals"], h["step_length"], h["jacobian"], h["runs"], h["wingbeats"],
            )
            for h in d["history"]
        ]
        settings = TrimSettings(**d.get("settings", {}))
        return cls(
            converged=d["converged"], failure=d["failure"], speed_m_s=d["speed_m_s"], model=d["model"],
            free=tuple(d["free"]), parameters=d["parameters_si"], frequency_hz=d["frequency_hz"],
            body_pitch_rad=d["body_pitch_rad"], power_w=d["power_w"], force_G=np.array(d["force_G_N"]),
            moment_G=np.array(d["moment_G_Nm"]), force_residual_over_weight=d["force_residual_over_weight"],
            moment_residual_nondim=d["moment_residual_nondim"], lateral_residual=d["lateral_residual"],
            iterations=iters, fd_steps=d["fd_steps_si"], jacobian=np.array(d["jacobian_si"]),
            wingbeats_simulated=d["wingbeats_simulated"], runs=d["runs"], wall_time_s=d["wall_time_s"],
            settling=np.array(d["settling"]), vehicle=veh, initial_state=state, periodic=d.get("periodic", {}),
            settings=settings, force_tol=d.get("force_tol", 1e-3), moment_tol=d.get("moment_tol", 1e-3),
        )

    def report(self) -> str:
        """A human-readable table of the trim."""
        lines = [
            f"trim at {self.speed_m_s:g} m/s ({self.model}): "
            + ("CONVERGED" if self.converged else f"NOT CONVERGED: {self.failure}"),
            f"  frequency          {self.frequency_hz:10.4f} Hz",
            f"  body pitch         {self.body_pitch_deg:10.4f} deg",
        ]
        for n in PARAMETERS:
            if n in ("frequency", "body_pitch"):
                continue
            mark = " (free)" if n in self.free else ""
            lines.append(f"  {n:18s} {_display(n, self.parameters[n]):10.4f} {PARAMETERS[n].display_unit}{mark}")
        lines += [
            f"  power (Eq. 12)     {self.power_w * 1e3:10.3f} mW",
            f"  |F|/(m g) max      {self.force_residual_over_weight:10.2e}   (tol {self.force_tol:g})",
            f"  |M|/(m g c) max    {self.moment_residual_nondim:10.2e}   (tol {self.moment_tol:g})",
            f"  lateral (symmetry) {self.lateral_residual:10.2e}",
            f"  iterations {len(self.iterations) - 1}, runs {self.runs}, wingbeats {self.wingbeats_simulated}, "
            f"wall time {self.wall_time_s:.2f} s",
        ]
        if self.settling.size:
            lines.append("  settling of the final tethered run (per wingbeat: Fx/W Fz/W My/(W c)):")
            for k, row in enumerate(self.settling):
                lines.append(f"    wingbeat {k + 1}: {row[0]:+.2e} {row[2]:+.2e} {row[4]:+.2e}")
        per = self.periodic or {}
        if self.initial_state is not None:
            st = self.initial_state
            lines.append(
                f"  periodic initial state ({per.get('method', '?')}): v_G = "
                f"[{st.v_G[0]:+.4f}, {st.v_G[1]:+.4f}, {st.v_G[2]:+.4f}] m/s, omega_b = "
                f"[{st.omega_b[0]:+.4f}, {st.omega_b[1]:+.4f}, {st.omega_b[2]:+.4f}] rad/s, pitch0 = "
                f"{math.degrees(per.get('pitch0_rad', self.body_pitch_rad)):.3f} deg"
            )
            if "defect" in per:
                d = per["defect"]
                lines.append(
                    f"    one-wingbeat defect x(T)-x(0): du {d['u_m_s']:+.2e} m/s, dw {d['w_m_s']:+.2e} m/s, "
                    f"dq {d['q_rad_s']:+.2e} rad/s, dtheta {math.degrees(d['theta_rad']):+.3f} deg"
                )
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def plot(self, path: str | Path) -> Path:
        """Residual history of every criterion (log scale) and the settling of the final run; writes a PNG."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(1, 2, figsize=(11, 4))
        its = [it.iteration for it in self.iterations]
        for c in LONGITUDINAL_CRITERIA:
            ax[0].semilogy(its, [max(abs(it.residuals[c]), 1e-16) for it in self.iterations], "o-", label=c)
        ax[0].axhline(self.force_tol, color="k", ls="--", lw=0.8, label="tolerance")
        ax[0].set(xlabel="Newton iteration", ylabel="|residual| (F/(m g), M/(m g c̄))",
                  title=f"trim at {self.speed_m_s:g} m/s ({self.model})")
        ax[0].legend()
        if self.settling.size:
            k = np.arange(1, len(self.settling) + 1)
            for j, lab in ((0, "F_x/(m g)"), (2, "F_z/(m g)"), (4, "M_y/(m g c̄)")):
                ax[1].plot(k, self.settling[:, j], "o-", label=lab)
            ax[1].set(xlabel="wingbeat of the final tethered run", ylabel="averaged load", title="settling")
            ax[1].legend()
        fig.tight_layout()
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=120)
        plt.close(fig)
        return p


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    return str(o)


def _jsonable(d: Any) -> Any:
    return json.loads(json.dumps(d, default=_json_default))


# --- the search -------------------------------------------------------------------------------------------------


class _Evaluator:
    """Maps a parameter vector to the residual vector, counting runs and wingbeats."""

    def __init__(self, base: Any, pitch0: float, speed: float, model: str, free: tuple[str, ...],
                 settings: TrimSettings) -> None:
        self.base, self.pitch0, self.speed, self.model, self.free = base, pitch0, speed, model, free
        self.settings = settings
        self.wingbeats_per_run = settings.runs_for(model)
        self.W = float(base.weight)
        self.Mscale = float(base.weight * base.planform.mean_chord)
        self.runs = 0
        self.wingbeats = 0
        self.last: TetheredLoads | None = None

    def vehicle_at(self, x: np.ndarray) -> tuple[Any, float]:
        return apply_parameters(self.base, self.pitch0, dict(zip(self.free, x)))

    def loads(self, x: np.ndarray, keep_history: bool = False) -> TetheredLoads:
        veh, pitch = self.vehicle_at(x)
        tl = tethered_loads(
            veh, self.speed, pitch, self.model, wingbeats=self.wingbeats_per_run,
            steps_per_wingbeat=self.settings.steps_per_wingbeat, model_options=self.settings.model_options,
            keep_history=keep_history,
        )
        self.runs += 1
        self.wingbeats += tl.wingbeats
        self.last = tl
        return tl

    def scaled(self, tl: TetheredLoads) -> np.ndarray:
        """All six averaged loads nondimensional: [Fx, Fy, Fz]/(m g), [Mx, My, Mz]/(m g c̄)."""
        return np.concatenate([tl.force_G / self.W, tl.moment_G / self.Mscale])

    def residual(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, TetheredLoads]:
        tl = self.loads(x)
        s = self.scaled(tl)
        return s[[0, 2, 4]], s, tl


def _residual_dict(r6: np.ndarray) -> dict[str, float]:
    return {"Fx": float(r6[0]), "Fy": float(r6[1]), "Fz": float(r6[2]), "Mx": float(r6[3]), "My": float(r6[4]),
            "Mz": float(r6[5])}


def _converged(r6: np.ndarray, ftol: float, mtol: float) -> bool:
    return bool(np.all(np.abs(r6[:3]) < ftol) and np.all(np.abs(r6[3:]) < mtol))


def _failing(r6: np.ndarray, ftol: float, mtol: float) -> list[str]:
    names = ("F_x", "F_y", "F_z", "M_x", "M_y", "M_z")
    out = []
    for i, n in enumerate(names):
        tol = ftol if i < 3 else mtol
        if abs(r6[i]) >= tol:
            scale = "m g" if i < 3 else "m g c̄"
            out.append(f"{n} = {r6[i]:+.3e} {scale} (tolerance {tol:g})")
    return out


def trim(
    vehicle: Any = None,
    speed: float = 0.0,
    *,
    model: str = "quasi-steady",
    free: str | Sequence[str] | None = None,
    seed: str | TrimResult = "cold",
    settings: TrimSettings | None = None,
    initial: dict[str, float] | None = None,
    log: Callable[[str], None] | None = None,
) -> TrimResult:
    """Trim ``vehicle`` (default the built-in hawkmoth) at forward ``speed`` (m/s along +x_G, >= 0).

    ``model``: aerodynamic model name (``'quasi-steady'``, ``'uvlm'``). ``free``: the free parameters (names of
    :data:`PARAMETERS`, default :data:`DEFAULT_FREE`). ``seed``: ``'cold'`` starts from the vehicle's own
    kinematics at the stroke-plane-horizontal pitch; ``'quasi-steady'`` first trims with the quasi-steady model and
    starts from its parameters and Jacobian (for ``model='uvlm'``); a :class:`TrimResult` seeds the same way (e.g.
    the previous speed of a family). ``initial``: starting values (SI) overriding the seed for some parameters.
    ``log``: called with each progress line (the CLI prints them). Returns a :class:`TrimResult`; a search that
    does not converge returns ``converged=False`` with ``failure`` naming the criterion (it does not raise)."""
    from fwmav.vehicle import Vehicle, hawkmoth

    t_start = time.perf_counter()
    settings = settings or TrimSettings()
    if vehicle is None:
        vehicle = hawkmoth()
    if not isinstance(vehicle, Vehicle):
        raise invalid("vehicle", type(vehicle).__name__, "a fwmav.vehicle.Vehicle")
    try:
        speed = float(speed)
    except (TypeError, ValueError):
        raise invalid("speed", speed, "a forward speed in m/s") from None
    if not math.isfinite(speed) or speed < 0:
        raise invalid("speed", speed, "a finite forward speed >= 0 m/s (along +x_G; 0 is hover)")
    if not isinstance(model, str):
        raise invalid("model", model, "a model name such as 'quasi-steady' or 'uvlm'")
    free_t = parse_free(free)
    say = log or (lambda s: None)

    # --- starting point ---------------------------------------------------------------------------------------
    J0: np.ndarray | None = None
    seed_runs = seed_wingbeats = 0
    pitch0 = vehicle.stroke_plane_angle
    base = vehicle
    if isinstance(seed, TrimResult):
        seed_result: TrimResult | None = seed
    elif seed == "quasi-steady":
        if model == "quasi-steady":
            seed_result = None
        else:
            say("seed: quasi-steady trim")
            seed_result = trim(vehicle, speed, model="quasi-steady", free=free_t,
                               settings=replace(settings, model_options={}, wingbeats_per_run=None),
                               initial=initial, log=lambda s: say("  [seed] " + s))
            seed_runs, seed_wingbeats = seed_result.runs, seed_result.wingbeats_simulated
    elif seed == "cold":
        seed_result = None
    else:
        raise invalid("seed", seed, "'cold', 'quasi-steady' or a TrimResult")
    if seed_result is not None:
        base = vehicle.with_(kinematics=seed_result.vehicle.kinematics)
        pitch0 = seed_result.body_pitch_rad
        if tuple(seed_result.free) == free_t and seed_result.jacobian.shape == (3, len(free_t)):
            J0 = np.array(seed_result.jacobian, dtype=float)
    values0 = {n: get_parameter(base, pitch0, n) for n in free_t}
    for n, v in (initial or {}).items():
        if n not in free_t:
            raise invalid("initial trim value", n, f"one of the free parameters {', '.join(free_t)}")
        values0[n] = float(v)
    ev = _Evaluator(base, pitch0, speed, model, free_t, settings)
    x = np.array([values0[n] for n in free_t], dtype=float)
    h = np.array([PARAMETERS[n].fd_step for n in free_t])
    max_step = np.array([PARAMETERS[n].max_step for n in free_t])
    say(f"trim at {speed:g} m/s with the {model} model; free: {', '.join(free_t)}")
    say(
        "finite-difference steps (forward): "
        + ", ".join(f"{n} {_display(n, s):g} {PARAMETERS[n].display_unit}" for n, s in zip(free_t, h))
        + f"; {ev.wingbeats_per_run} tethered wingbeats per run, {settings.steps_per_wingbeat} steps per wingbeat"
    )
    header = "  it  " + "  ".join(f"{n}[{PARAMETERS[n].display_unit}]".rjust(18) for n in free_t)
    header += "  " + "  ".join(c.rjust(10) for c in ("Fx/W", "Fz/W", "My/(Wc)", "lateral")) + "  step  jac"
    say(header)

    def row(it: int, x_: np.ndarray, r6: np.ndarray, lam: float, jac: str) -> str:
        vals = "  ".join(f"{_display(n, v):18.6f}" for n, v in zip(free_t, x_))
        lat = float(np.max(np.abs(r6[[1, 3, 5]])))
        return f"  {it:2d}  {vals}  {r6[0]:+10.3e}  {r6[2]:+10.3e}  {r6[4]:+10.3e}  {lat:10.2e}  {lam:4.2f}  {jac}"

    history: list[TrimIteration] = []

    def record(it: int, x_: np.ndarray, r6: np.ndarray, lam: float, jac: str) -> None:
        history.append(TrimIteration(it, dict(zip(free_t, map(float, x_))), _residual_dict(r6), lam, jac,
                                     ev.runs + seed_runs, ev.wingbeats + seed_wingbeats))
        say(row(it, x_, r6, lam, jac))

    def fd_jacobian(x_: np.ndarray, r_: np.ndarray) -> np.ndarray:
        J = np.empty((3, len(x_)))
        for j in range(len(x_)):
            xp = x_.copy()
            xp[j] += h[j]
            rp, _, _ = ev.residual(xp)
            J[:, j] = (rp - r_) / h[j]
        return J

    ftol, mtol = settings.force_tol, settings.moment_tol
    r, r6, tl = ev.residual(x)
    record(0, x, r6, 0.0, "-")
    J = J0
    jac_kind = "seed" if J0 is not None else "fd"
    fresh = False
    failure: str | None = None
    it = 0
    while not _converged(r6, ftol, mtol):
        if it >= settings.max_iterations:
            failure = f"no convergence in {settings.max_iterations} iterations: " + "; ".join(_failing(r6, ftol, mtol))
            break
        it += 1
        if J is None or settings.jacobian == "finite-difference":
            J = fd_jacobian(x, r)
            jac_kind, fresh = "fd", True
        # Newton step (minimum-norm when more parameters are free than there are criteria), scaled by the
        # finite-difference steps so that the parameters of different units weigh alike
        try:
            dz = -np.linalg.lstsq(J * h[None, :], r, rcond=None)[0]
        except np.linalg.LinAlgError:
            dz = np.full(len(x), np.nan)
        dx = dz * h
        if not np.all(np.isfinite(dx)):
            failure = "singular Jacobian: the free parameters do not control " + ", ".join(LONGITUDINAL_CRITERIA)
            break
        limit = float(np.max(np.abs(dx) / max_step))
        if limit > 1.0:
            dx = dx / limit
        # backtracking line search on |r| (Armijo with c = 1e-4)
        lam, accepted = 1.0, False
        norm0 = float(np.linalg.norm(r))
        for _ in range(6):
            xt = x + lam * dx
            try:
                rt, r6t, tlt = ev.residual(xt)
            except SolverError:
                lam *= 0.5
                continue
            if float(np.linalg.norm(rt)) <= (1.0 - 1e-4 * lam) * norm0:
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            if fresh or settings.jacobian == "finite-difference":
                failure = (
                    "line search failed with a fresh finite-difference Jacobian (no decrease of the residual); "
                    "still above tolerance: " + "; ".join(_failing(r6, ftol, mtol))
                )
                break
            J = None  # refresh and retry from the same point
            say("      line search failed with the updated Jacobian: refreshing it by finite differences")
            it -= 1
            continue
        s = lam * dx
        used = jac_kind
        if settings.jacobian == "broyden":
            J = J + np.outer(rt - r - J @ s, s / h**2) / float(np.sum((s / h) ** 2))
        x, r, r6, tl = xt, rt, r6t, tlt
        record(it, x, r6, lam, used)
        jac_kind, fresh = "broyden", False

    converged = failure is None
    # --- final: independent re-run for the settling table and the periodic state ----------------------------
    veh_t, pitch_t = ev.vehicle_at(x)
    final_runs = max(ev.wingbeats_per_run, 2)
    tl_final = tethered_loads(
        veh_t, speed, pitch_t, model, wingbeats=final_runs, steps_per_wingbeat=settings.steps_per_wingbeat,
        model_options=settings.model_options, keep_history=True,
    )
    ev.runs += 1
    ev.wingbeats += final_runs
    settling = np.concatenate([tl_final.per_wingbeat[:, :3] / ev.W, tl_final.per_wingbeat[:, 3:] / ev.Mscale], axis=1)
    r6_final = settling[-1]
    if converged and not _converged(r6_final, ftol, mtol):
        converged = False
        failure = "the verification run does not meet the tolerance: " + "; ".join(_failing(r6_final, ftol, mtol))

    state = None
    periodic: dict[str, Any] = {"method": settings.periodic}
    if settings.periodic != "none":
        state, periodic = periodic_initial_state(
            veh_t, speed, pitch_t, model, tl_final.history, settings, counter=ev, log=say
        )
    params = {n: get_parameter(veh_t, pitch_t, n) for n in PARAMETERS}
    result = TrimResult(
        converged=converged,
        failure=failure,
        speed_m_s=speed,
        model=model,
        free=free_t,
        parameters=params,
        frequency_hz=float(veh_t.kinematics.frequency),
        body_pitch_rad=float(pitch_t),
        power_w=float(tl_final.power_w),
        force_G=tl_final.force_G,
        moment_G=tl_final.moment_G,
        force_residual_over_weight=float(np.max(np.abs(r6_final[:3]))),
        moment_residual_nondim=float(np.max(np.abs(r6_final[3:]))),
        lateral_residual=float(np.max(np.abs(r6_final[[1, 3, 5]]))),
        iterations=history,
        fd_steps=dict(zip(free_t, map(float, h))),
        jacobian=np.zeros((3, len(free_t))) if J is None else np.asarray(J),
        wingbeats_simulated=ev.wingbeats + seed_wingbeats,
        runs=ev.runs + seed_runs,
        wall_time_s=time.perf_counter() - t_start,
        settling=settling,
        vehicle=veh_t,
        initial_state=state,
        periodic=periodic,
        settings=settings,
        force_tol=ftol,
        moment_tol=mtol,
    )
    say(("converged" if converged else f"NOT converged: {failure}") + f" after {len(history) - 1} iterations, "
        f"{result.runs} runs, {result.wingbeats_simulated} wingbeats, {result.wall_time_s:.2f} s")
    return result


# --- periodic initial state -------------------------------------------------------------------------------------


def system_mass_matrix(vehicle: Any, pitch: float, t: np.ndarray, roll: float = 0.0) -> np.ndarray:
    """The 6×6 mass matrix of body + wings (G axes; rows force, moment about the body centre of mass; columns
    body acceleration a_G and angular acceleration α_G), averaged over the sample times ``t`` of a wingbeat.

    Obtained from :meth:`fwmav.dynamics.Multibody.evaluate` in prescribed mode: the tether load is
    ``M [a; α] - rhs``, so a unit prescribed acceleration minus the zero-acceleration load gives one column."""
    from fwmav.dynamics import Multibody
    from fwmav.frames import R_G_b_from_euler
    from fwmav.kinematics import FlappingSchedule

    mb = Multibody(vehicle)
    sched = FlappingSchedule(vehicle.kinematics)
    R = R_G_b_from_euler(roll, pitch, 0.0)
    z = np.zeros(3)
    Z = np.zeros((3, 3))
    acc = np.zeros((6, 6))
    for tk in t:
        js = sched.joint_states(float(tk))
        base = mb.evaluate(z, R, z, z, js, Z, Z, (z, z))
        e0 = np.concatenate([base.external_force_G, base.external_moment_G])
        for j in range(6):
            a = np.zeros(6)
            a[j] = 1.0
            res = mb.evaluate(z, R, z, z, js, Z, Z, (a[:3], R.T @ a[3:]))
            acc[:, j] += np.concatenate([res.external_force_G, res.external_moment_G]) - e0
    return acc / len(t)


def _free_first_wingbeat(veh: Any, model: str, state: Any, settings: TrimSettings, wingbeats: int = 1) -> Any:
    from fwmav.simulate import simulate

    return simulate(veh, model, state, wingbeats=wingbeats, steps_per_wingbeat=settings.steps_per_wingbeat,
                    mode="free", model_options=settings.model_options or None)


def periodic_initial_state(
    vehicle: Any,
    speed: float,
    pitch: float,
    model: str,
    tethered_history: Any,
    settings: TrimSettings,
    *,
    counter: _Evaluator | None = None,
    log: Callable[[str], None] | None = None,
) -> tuple[Any, dict[str, Any]]:
    """Initial body state (at the start of a wingbeat) whose free flight has the Eq.-9 averages.

    First guess: the periodic part of the tethered applied load, divided by the averaged system mass matrix and
    integrated twice, gives the oscillation of velocity, rate and attitude within a wingbeat; the initial values
    are shifted so that the averages are ``u = speed, w = 0, q = 0, θ = pitch``. ``settings.periodic='shooting'``
    then solves ``[ū_G - U, w̄_G, q̄, θ̄ - θ] = 0`` over the first free wingbeat by Newton with a finite-difference
    Jacobian (steps 1e-3 m/s, 1e-2 rad/s, 1e-3 rad) on ``[u0, w0, q0, θ0]``."""
    from fwmav.simulate import State

    say = log or (lambda s: None)
    h = tethered_history
    b = h.meta["wingbeat_boundaries"]
    i0, i1 = b[-2], b[-1]
    t = h["t"][i0 : i1 + 1] - h["t"][i0]
    T = float(t[-1])
    F = -h["external_force_G"][i0 : i1 + 1]
    M = -h["external_moment_G"][i0 : i1 + 1]
    Mm = system_mass_matrix(vehicle, pitch, t[:-1])
    acc = np.linalg.solve(Mm, np.concatenate([F, M], axis=1).T).T  # (n, 6): a_G, alpha_G
    acc -= _mean(t, acc)  # the periodic part (the mean is the trim residual)
    vel = _cumtrapz(t, acc)
    vel -= _mean(t, vel)  # zero-mean oscillation of v_G and omega_G
    ang = _cumtrapz(t, vel[:, 3:])
    ang -= _mean(t, ang)
    # initial values: the oscillation at t = 0 plus the required means; nose-up pitch is -rotation about y
    v0 = vel[0, :3] + np.array([speed, 0.0, 0.0])
    w0_G = vel[0, 3:]
    pitch_0 = pitch - ang[0, 1]
    R0 = _R(pitch_0)
    info: dict[str, Any] = {"method": "estimate", "pitch0_rad": float(pitch_0), "iterations": 0}
    z = np.array([v0[0], v0[2], float((R0.T @ w0_G)[1]), pitch_0])

    def make_state(zz: np.ndarray) -> Any:
        return State(np.zeros(3), _R(zz[3]), np.array([zz[0], 0.0, zz[1]]), np.array([0.0, zz[2], 0.0]))

    targets = np.array([speed, 0.0, 0.0, pitch])
    # q̄ is weighed by 1/10 (a rate of 0.01 rad/s matters like 1 mm/s)
    weights = np.array([1.0, 1.0, 0.1, 1.0])

    def averages(zz: np.ndarray) -> tuple[np.ndarray, Any]:
        hist = _free_first_wingbeat(vehicle, model, make_state(zz), settings)
        if counter is not None:
            counter.runs += 1
            counter.wingbeats += 1
        avg = np.array([hist["wb_v_G"][0, 0], hist["wb_v_G"][0, 2], hist["wb_omega_b"][0, 1], hist["wb_euler"][0, 1]])
        return avg, hist

    if settings.periodic == "shooting":
        steps = np.array([1e-3, 1e-3, 1e-2, 1e-3])
        avg, hist = averages(z)
        res = (avg - targets) * weights
        it = 0
        say(f"periodic initial state: shooting on [u0, w0, q0, theta0]; first-guess |residual| {np.max(np.abs(res)):.2e}")
        while np.max(np.abs(res)) > settings.periodic_tol and it < 8:
            it += 1
            Jp = np.empty((4, 4))
            for j in range(4):
                zp = z.copy()
                zp[j] += steps[j]
                ap, _ = averages(zp)
                Jp[:, j] = (ap - avg) * weights / steps[j]
            dz = -np.linalg.solve(Jp, res)
            z = z + dz
            avg, hist = averages(z)
            res = (avg - targets) * weights
            say(f"  shooting iteration {it}: |residual| {np.max(np.abs(res)):.2e}")
        info.update(method="shooting", iterations=it, residual=float(np.max(np.abs(res))),
                    converged=bool(np.max(np.abs(res)) <= settings.periodic_tol))
    else:
        avg, hist = averages(z)
    # defect x(T) - x(0) of the first free wingbeat
    n1 = hist.meta["wingbeat_boundaries"][1]
    info["defect"] = {
        "u_m_s": float(hist["v_G"][n1, 0] - hist["v_G"][0, 0]),
        "w_m_s": float(hist["v_G"][n1, 2] - hist["v_G"][0, 2]),
        "q_rad_s": float(hist["omega_b"][n1, 1] - hist["omega_b"][0, 1]),
        "theta_rad": float(hist["euler"][n1, 1] - hist["euler"][0, 1]),
    }
    info["first_wingbeat_averages"] = {"u_m_s": float(avg[0]), "w_m_s": float(avg[1]), "q_rad_s": float(avg[2]),
                                       "theta_rad": float(avg[3])}
    info["pitch0_rad"] = float(z[3])
    info["period_s"] = T
    return make_state(z), info


def _R(pitch: float) -> np.ndarray:
    from fwmav.frames import R_G_b_from_euler

    return R_G_b_from_euler(0.0, pitch, 0.0)


def _mean(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.trapezoid(x, t, axis=0) / (t[-1] - t[0])


def _cumtrapz(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.zeros_like(x)
    out[1:] = np.cumsum(0.5 * (x[1:] + x[:-1]) * np.diff(t)[:, None], axis=0)
    return out


def trim_family(
    speeds: Sequence[float],
    vehicle: Any = None,
    *,
    model: str = "quasi-steady",
    free: str | Sequence[str] | None = None,
    settings: TrimSettings | None = None,
    log: Callable[[str], None] | None = None,
) -> list[TrimResult]:
    """Trims at increasing ``speeds`` by continuation: each trim is seeded with the previous one."""
    out: list[TrimResult] = []
    prev: TrimResult | str = "cold"
    for s in speeds:
        r = trim(vehicle, s, model=model, free=free, seed=prev, settings=settings, log=log)
        if not r.converged:
            raise SolverError(f"trim family: no trim at {s:g} m/s ({r.failure})")
        out.append(r)
        prev = r
    return out


__all__ = [
    "PARAMETERS",
    "DEFAULT_FREE",
    "LONGITUDINAL_CRITERIA",
    "LATERAL_CRITERIA",
    "Parameter",
    "TrimSettings",
    "TrimIteration",
    "TrimResult",
    "TetheredLoads",
    "parse_free",
    "get_parameter",
    "apply_parameters",
    "tethered_loads",
    "trim",
    "trim_family",
    "periodic_initial_state",
    "system_mass_matrix",
    "ConfigError",
]
