"""Free-flight and tethered simulation: the multibody dynamics driven by an aerodynamic model.

Time stepping (fixed step tied to the aerodynamic step, ``steps_per_wingbeat`` steps per wingbeat):

1. at each step time t_n the aerodynamic model is called once with the exact motion at t_n
   (:mod:`fwmav.aero.base`), and the sample n of the history is recorded (loads, joint torques, power, ...);
2. the body ODE (position, attitude quaternion, velocity, angular velocity) is integrated over [t_n, t_{n+1}]
   with the classical 4-stage Runge-Kutta scheme in which the prescribed wing kinematics and all inertial terms
   are evaluated exactly at the stage times, and the aerodynamic loads are linearly extrapolated in time from
   the samples n-1 and n (AB2-like; constant on the first step). The extrapolation error is O(dt²) per unit
   time, so the coupling is second order (shown by step refinement in ``validation/dynamics.py``); without
   aerodynamics the scheme is RK4.

The wing accelerations handed to the model (for added-mass terms) contain the body acceleration of the end of
the previous step (a one-step lag), since in free flight it depends on the loads being computed.

Wingbeats and inputs: a wingbeat is 2π of flapping phase. ``controller(avg, inputs)`` is called at the end of
every wingbeat (before the next starts) with the wingbeat averages of the one just finished
(:class:`WingbeatAverage`) and the current :class:`fwmav.kinematics.KinematicInputs`; it returns new inputs or
None. A change is blended in smoothly over the next wingbeat (:mod:`fwmav.kinematics`), which then lasts
``2/(f_old + f_new)``; the step is that wingbeat's duration over ``steps_per_wingbeat``.

Modes: ``'free'`` integrates the 6-DOF body; ``'tethered'`` prescribes the body motion (constant velocity and
attitude from ``initial_state``, zero angular velocity) and records the external load the tether must apply
(``external_force_G``/``external_moment_G``), which is what trim drives to zero.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fwmav.aero import make_model
from fwmav.aero.base import SURFACES, AeroLoads, AeroModel, BodyMotion, WingMotion
from fwmav.dynamics import SIDES, Multibody, MultibodyResult, SystemKinematics, _cross
from fwmav.errors import ConfigError, SolverError, invalid
from fwmav.frames import R_from_quat, R_G_b_from_euler, euler_from_R_G_b, quat_from_R, quat_rate
from fwmav.history import History, wingbeat_average
from fwmav.kinematics import FlappingSchedule, KinematicInputs

#: divergence guards (a hawkmoth-sized vehicle never gets near them)
MAX_SPEED = 200.0  # m/s
MAX_RATE = 2.0e4  # rad/s


@dataclass
class State:
    """Body state: centre of mass ``r_G`` (m), attitude ``R_G_b``, velocity ``v_G`` (m/s), angular velocity in
    body axes ``omega_b`` (rad/s)."""

    r_G: np.ndarray = field(default_factory=lambda: np.zeros(3))
    R_G_b: np.ndarray = field(default_factory=lambda: np.eye(3))
    v_G: np.ndarray = field(default_factory=lambda: np.zeros(3))
    omega_b: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name, shape in (("r_G", (3,)), ("R_G_b", (3, 3)), ("v_G", (3,)), ("omega_b", (3,))):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != shape or not np.all(np.isfinite(a)):
                raise invalid(f"initial_state.{name}", getattr(self, name), f"a finite array of shape {shape}")
            setattr(self, name, a)
        R = self.R_G_b
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise invalid("initial_state.R_G_b", R.tolist(), "a proper rotation matrix")

    @classmethod
    def from_euler(
        cls,
        roll: float = 0.0,
        pitch: float = 0.0,
        yaw: float = 0.0,
        r_G: Any = (0.0, 0.0, 0.0),
        v_G: Any = (0.0, 0.0, 0.0),
        omega_b: Any = (0.0, 0.0, 0.0),
    ) -> State:
        """State from roll, pitch (nose-up +) and yaw in rad."""
        return cls(
            np.asarray(r_G, float),
            R_G_b_from_euler(roll, pitch, yaw),
            np.asarray(v_G, float),
            np.asarray(omega_b, float),
        )

    @classmethod
    def hover(cls, vehicle: Any, **kw: Any) -> State:
        """At rest with the stroke plane horizontal (pitch = stroke-plane angle)."""
        return cls.from_euler(pitch=vehicle.stroke_plane_angle, **kw)


@dataclass
class WingbeatAverage:
    """What the controller sees at the end of wingbeat ``index``: Eq.-6 averages over [t_start, t_end] and the
    instantaneous ``state`` at t_end. ``euler`` is [roll, pitch, yaw] (rad), ``omega_b`` [p, q, r] (rad/s)."""

    index: int
    t_start: float
    t_end: float
    position_G: np.ndarray
    v_G: np.ndarray
    omega_b: np.ndarray
    euler: np.ndarray
    aero_force_total_G: np.ndarray
    aero_moment_com_G: np.ndarray
    power_positive: float
    state: State


Controller = Callable[[WingbeatAverage, KinematicInputs], "KinematicInputs | None"]


def _resolve_model(model: str | AeroModel, vehicle: Any, options: dict[str, Any] | None) -> AeroModel:
    if isinstance(model, AeroModel):
        if options:
            raise invalid("model_options", options, "no options when an AeroModel instance is given")
        return model
    if isinstance(model, str):
        return make_model(model, vehicle, **(options or {}))
    raise invalid("model", model, "a model name ('quasi-steady', 'uvlm', 'none') or an AeroModel")


class _Recorder:
    def __init__(self) -> None:
        self.rows: dict[str, list[np.ndarray]] = {}

    def add(self, **kw: Any) -> None:
        for k, v in kw.items():
            self.rows.setdefault(k, []).append(np.asarray(v, dtype=float))

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.stack(v) for k, v in self.rows.items()}


def simulate(
    vehicle: Any,
    model: str | AeroModel = "quasi-steady",
    initial_state: State | None = None,
    *,
    wingbeats: int | None = None,
    duration: float | None = None,
    steps_per_wingbeat: int = 60,
    mode: str = "free",
    controller: Controller | None = None,
    inputs: KinematicInputs | None = None,
    gravity: float | None = None,
    wind_G: Any = None,
    model_options: dict[str, Any] | None = None,
    progress: bool = False,
    on_step: Callable[[int, float, AeroModel, BodyMotion, dict[str, WingMotion]], None] | None = None,
) -> History:
    """Simulate ``vehicle`` for ``wingbeats`` wingbeats (or ``duration`` seconds, rounded to whole steps).

    ``model``: a model name for :func:`fwmav.aero.make_model` (with ``model_options``) or an :class:`AeroModel`.
    ``initial_state``: default :meth:`State.hover`. ``inputs``: initial control inputs (default none).
    ``gravity``: m/s² (default the vehicle's; 0 switches it off). ``wind_G``: uniform wind, m/s.
    ``on_step(n, t, model, body, wings)`` is called after the aerodynamic call of every step (VTK output).
    Raises :class:`ConfigError` for bad arguments and :class:`SolverError` naming the step and the quantity
    when the run diverges."""
    if mode not in ("free", "tethered"):
        raise invalid("mode", mode, "'free' or 'tethered'")
    N = int(steps_per_wingbeat)
    if N < 4 or N != steps_per_wingbeat:
        raise invalid("steps_per_wingbeat", steps_per_wingbeat, "an integer >= 4")
    if (wingbeats is None) == (duration is None):
        raise invalid("wingbeats/duration", (wingbeats, duration), "exactly one of them")
    state0 = State.hover(vehicle) if initial_state is None else initial_state
    if not isinstance(state0, State):
        raise invalid("initial_state", state0, "a fwmav.simulate.State")
    inputs0 = inputs or KinematicInputs()
    schedule = FlappingSchedule(vehicle.kinematics, inputs0)
    if wingbeats is not None:
        if int(wingbeats) != wingbeats or wingbeats < 1:
            raise invalid("wingbeats", wingbeats, "an integer >= 1")
        n_steps_total = int(wingbeats) * N
    else:
        if not math.isfinite(duration) or duration <= 0:
            raise invalid("duration", duration, "a time > 0 s")
        n_steps_total = max(1, int(round(duration * schedule.frequency_now() * N)))
    if mode == "tethered" and np.any(state0.omega_b != 0):
        raise invalid("initial_state.omega_b", state0.omega_b.tolist(), "zero in tethered mode (constant attitude)")

    aero = _resolve_model(model, vehicle, model_options)
    aero.reset(vehicle, t0=0.0, wind_G=None if wind_G is None else np.asarray(wind_G, dtype=float))
    mb = Multibody(vehicle, gravity)
    tethered = mode == "tethered"
    zero3 = np.zeros(3)

    # state vector y = [r(3), quat(4), v(3), omega_b(3)]
    y = np.concatenate([state0.r_G, quat_from_R(state0.R_G_b), state0.v_G, state0.omega_b])
    R0 = state0.R_G_b.copy()
    r0, v0 = state0.r_G.copy(), state0.v_G.copy()

    def unpack(yv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return yv[0:3], R_from_quat(yv[3:7]), yv[7:10], yv[10:13]

    def body_state(t: float, yv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        if tethered:
            return r0 + v0 * t, R0, v0, zero3
        return unpack(yv)

    prescribed = (zero3, zero3) if tethered else None
    rec = _Recorder()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_steps_total, unit="step", file=sys.stderr, desc=f"simulate ({aero.name})")

    # the first aerodynamic call needs a body acceleration: gravity-only estimate
    r, R, v, w = body_state(0.0, y)
    js = schedule.joint_states(0.0)
    zero_loads = np.zeros((3, 3))
    res_prev = mb.evaluate(r, R, v, w, js, zero_loads, zero_loads, prescribed)
    acc_prev = (res_prev.a_G, res_prev.alpha_G)

    F_hist: list[tuple[float, np.ndarray, np.ndarray]] = []  # (t, force(3,3), moment(3,3)) of the last 2 steps
    boundaries = [0]
    t = 0.0
    dt_prev = 0.0
    n = 0
    k_beat = 0
    dt = schedule.wingbeat_duration() / N
    steps_in_beat = 0

    def make_motion(
        kin: SystemKinematics, a_body: tuple[np.ndarray, np.ndarray]
    ) -> tuple[BodyMotion, dict[str, WingMotion]]:
        a_G, alpha_G = a_body
        w_G = kin.omega_G
        body = BodyMotion(kin.r_G, kin.R_G_b, kin.v_G, w_G, a_G, alpha_G)
        wings = {}
        for side in SIDES:
            r_h, R_G_w, v_h, w_w, kappa = kin.wing_pose(side)
            s_ = r_h - kin.r_G
            a_h = a_G + _cross(alpha_G, s_) + _cross(w_G, _cross(w_G, s_))
            js_ = kin.joints[side]
            # the wing's angular acceleration with the (lagged) body part
            wings[side] = WingMotion(side, r_h, R_G_w, v_h, a_h, w_w, kappa + alpha_G, js_.q, js_.qd)
        return body, wings

    def loads_at(ts: float) -> tuple[np.ndarray, np.ndarray]:
        tn, Fn, Mn = F_hist[-1]
        if len(F_hist) < 2:
            return Fn, Mn
        tp, Fp, Mp = F_hist[-2]
        c = (ts - tn) / (tn - tp)
        return Fn + c * (Fn - Fp), Mn + c * (Mn - Mp)

    def deriv(ts: float, yv: np.ndarray) -> tuple[np.ndarray, MultibodyResult]:
        r_, R_, v_, w_ = unpack(yv)
        F, M = loads_at(ts)
        res = mb.evaluate(r_, R_, v_, w_, schedule.joint_states(ts), F, M)
        dy = np.empty(13)
        dy[0:3] = v_
        dy[3:7] = quat_rate(yv[3:7], w_)
        dy[7:10] = res.a_G
        dy[10:13] = res.omegadot_b
        return dy, res

    try:
        while True:
            # --- sample n at time t: aerodynamics (once per step), exact system solve, record -------------------
            r, R, v, w = body_state(t, y)
            js = schedule.joint_states(t)
            kin = mb.kinematics(r, R, v, w, js)
            body_m, wings_m = make_motion(kin, acc_prev)
            loads = aero.step(t, dt_prev if n > 0 else dt, body_m, wings_m)
            F, M = loads.as_arrays()
            if not (np.all(np.isfinite(F)) and np.all(np.isfinite(M))):
                bad = [
                    s for i, s in enumerate(SURFACES) if not np.all(np.isfinite(F[i])) or not np.all(np.isfinite(M[i]))
                ]
                raise SolverError(
                    f"simulation diverged at step {n} (t = {t:.6g} s): non-finite aerodynamic load on {bad}"
                )
            res = mb.solve(kin, F, M, prescribed)
            if on_step is not None:
                on_step(n, t, aero, body_m, wings_m)
            _record(rec, mb, t, schedule, y if not tethered else None, r, R, v, w, js, F, M, res, loads)
            F_hist.append((t, F, M))
            if len(F_hist) > 2:
                F_hist.pop(0)
            acc_prev = (res.a_G, res.alpha_G)

            # --- wingbeat boundary ----------------------------------------------------------------------------
            if n > 0 and steps_in_beat == N:
                boundaries.append(n)
                k_beat += 1
                steps_in_beat = 0
                if n >= n_steps_total:
                    break
                if controller is not None:
                    avg = _average_for_controller(
                        rec, boundaries[-2], n, k_beat - 1, State(r.copy(), R.copy(), v.copy(), w.copy())
                    )
                    new = controller(avg, schedule.inputs)
                    if new is not None:
                        if not isinstance(new, KinematicInputs):
                            raise invalid("controller return value", new, "KinematicInputs or None")
                        dt = schedule.change_inputs(t, new) / N
                    else:
                        dt = schedule.wingbeat_duration() / N
                else:
                    dt = schedule.wingbeat_duration() / N
            if n >= n_steps_total:  # a run given by duration may end inside a wingbeat
                break

            # --- integrate [t, t + dt] ------------------------------------------------------------------------
            if not tethered:
                k1, _ = deriv(t, y)
                k2, _ = deriv(t + 0.5 * dt, y + 0.5 * dt * k1)
                k3, _ = deriv(t + 0.5 * dt, y + 0.5 * dt * k2)
                k4, res4 = deriv(t + dt, y + dt * k3)
                y = y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                y[3:7] /= np.linalg.norm(y[3:7])
                _check_divergence(n + 1, t + dt, y)
                acc_prev = (res4.a_G, res4.alpha_G)
            t += dt
            dt_prev = dt
            n += 1
            steps_in_beat += 1
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()

    arrays = rec.arrays()
    meta = {
        "vehicle": vehicle.name,
        "model": aero.name,
        "mode": mode,
        "steps_per_wingbeat": N,
        "gravity": float(-mb.g_G[2]),
        "total_mass": mb.m_tot,
        "weight": mb.m_tot * float(-mb.g_G[2]) if float(-mb.g_G[2]) > 0 else mb.m_tot * vehicle.gravity,
        "base_frequency": vehicle.kinematics.frequency,
        "units": "SI (m, s, kg, N, rad); see fwmav.history for the array table",
        "frames": "see docs/FRAMES.md",
    }
    hist = History(arrays, meta)
    hist.compute_wingbeat_averages(boundaries)
    return hist


def _check_divergence(n: int, t: float, y: np.ndarray) -> None:
    if not np.all(np.isfinite(y)):
        names = ["position_G"] * 3 + ["attitude quaternion"] * 4 + ["v_G"] * 3 + ["omega_b"] * 3
        bad = sorted({names[i] for i in np.flatnonzero(~np.isfinite(y))})
        raise SolverError(f"simulation diverged at step {n} (t = {t:.6g} s): non-finite {', '.join(bad)}")
    speed = float(np.linalg.norm(y[7:10]))
    if speed > MAX_SPEED:
        raise SolverError(
            f"simulation diverged at step {n} (t = {t:.6g} s): body speed |v_G| = {speed:.4g} m/s "
            f"exceeds {MAX_SPEED} m/s"
        )
    rate = float(np.linalg.norm(y[10:13]))
    if rate > MAX_RATE:
        raise SolverError(
            f"simulation diverged at step {n} (t = {t:.6g} s): body rate |omega_b| = {rate:.4g} "
            f"rad/s exceeds {MAX_RATE} rad/s"
        )


def _record(
    rec: _Recorder,
    mb: Multibody,
    t: float,
    schedule: FlappingSchedule,
    y: np.ndarray | None,
    r: np.ndarray,
    R: np.ndarray,
    v: np.ndarray,
    w: np.ndarray,
    js: dict,
    F: np.ndarray,
    M: np.ndarray,
    res: MultibodyResult,
    loads: AeroLoads,
) -> None:
    inv = mb.invariants(r, R, v, w, res)
    q = y[3:7] if y is not None else quat_from_R(R)
    wl, wrr = res.wings["left"], res.wings["right"]
    M_com = M[2] + sum(M[i] + _cross(res.wings[s].r_hinge_G - r, F[i]) for i, s in enumerate(SIDES))
    extras = {f"extra_{k}": v_ for k, v_ in loads.extras.items() if np.asarray(v_).dtype.kind in "fiub"}
    rec.add(
        t=t,
        phase=schedule.phase(t),
        inputs=schedule.inputs_at(t),
        position_G=r,
        quat_G_b=q,
        R_G_b=R,
        euler=euler_from_R_G_b(R),
        v_G=v,
        v_b=R.T @ v,
        omega_b=w,
        omega_G=R @ w,
        a_G=res.a_G,
        omegadot_b=res.omegadot_b,
        wing_angles=np.stack([js["left"].q, js["right"].q]),
        wing_rates=np.stack([js["left"].qd, js["right"].qd]),
        wing_accels=np.stack([js["left"].qdd, js["right"].qdd]),
        aero_force_G=F,
        aero_moment_G=M,
        aero_force_total_G=F.sum(axis=0),
        aero_moment_com_G=M_com,
        joint_torque=np.stack([wl.joint_torque, wrr.joint_torque]),
        joint_moment_G=np.stack([wl.joint_moment_G, wrr.joint_moment_G]),
        joint_force_G=np.stack([wl.joint_force_G, wrr.joint_force_G]),
        joint_power=np.stack([wl.joint_power, wrr.joint_power]),
        power_positive=res.power_positive,
        power_signed=res.power_signed,
        aero_power=mb.aero_power(v, w, R, res, F, M),
        external_force_G=res.external_force_G,
        external_moment_G=res.external_moment_G,
        momentum_G=inv["momentum_G"],
        angular_momentum_G=inv["angular_momentum_G"],
        kinetic_energy=inv["kinetic_energy"],
        potential_energy=inv["potential_energy"],
        com_G=inv["com_G"],
        **extras,
    )


def _average_for_controller(rec: _Recorder, i0: int, i1: int, k: int, state: State) -> WingbeatAverage:
    t = np.asarray(rec.rows["t"][i0 : i1 + 1])

    def avg(name: str) -> np.ndarray:
        x = np.stack(rec.rows[name][i0 : i1 + 1])
        return wingbeat_average(t, x, 0, len(t) - 1)

    return WingbeatAverage(
        index=k,
        t_start=float(t[0]),
        t_end=float(t[-1]),
        position_G=avg("position_G"),
        v_G=avg("v_G"),
        omega_b=avg("omega_b"),
        euler=avg("euler"),
        aero_force_total_G=avg("aero_force_total_G"),
        aero_moment_com_G=avg("aero_moment_com_G"),
        power_positive=float(avg("power_positive")),
        state=state,
    )


__all__ = ["State", "WingbeatAverage", "Controller", "simulate", "MAX_SPEED", "MAX_RATE", "ConfigError"]
