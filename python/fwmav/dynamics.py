"""Multibody flight dynamics: a free rigid body (6 DOF) and two rigid wings with prescribed joint angles.

Newton-Euler of each of the three bodies with the joint constraints eliminated. For wing i with hinge offset
``s = R_G_b r_hinge_b`` from the body centre of mass, centre-of-mass offset ``d = R_G_w c_w`` from the hinge,
``ρ = s + d``, body angular velocity ``ω`` and wing angular velocity ``ω_w = ω + Ω`` (Ω the joint rate, in G),
the wing's angular acceleration is ``ω̇_w = ω̇ + κ`` with ``κ = ω × Ω + R_G_b Ω̇_b`` and its centre-of-mass
acceleration ``a_c = a - ρ × ω̇ + b_c`` with ``b_c = ω×(ω×s) + κ×d + ω_w×(ω_w×d)``. Adding the three Newton
equations and the three Euler equations about the body centre of mass removes the joint forces and moments and
leaves a 6×6 symmetric positive-definite system for the body's linear acceleration ``a`` (of its centre of mass,
in G) and angular acceleration ``ω̇`` (in G)::

    [ m_tot 1          -Σ m_i [ρ_i]×                  ] [a ]   [ F_aero + m_tot g - Σ m_i b_ci                     ]
    [ Σ m_i [ρ_i]×      I_b + Σ (I_ci - m_i [ρ_i]×²)  ] [ω̇] = [ M_aero,CoM - ω×I_bω - Σ(ω_wi×I_ciω_wi + I_ci κ_i
                                                                                      + m_i ρ_i×(b_ci - g))     ]

(the wings' inertia and all gyroscopic and relative-motion terms are on the right). Then each wing's Euler
equation about its hinge gives the moment the joint applies to the wing,
``τ = I_c ω̇_w + ω_w × I_c ω_w - M_aero,hinge + m d × (a_c - g)``, and the joint torque of angle j is its
projection on that joint's axis of the 3-1-2 sequence, ``τ_j = τ · a_j`` (the generalised force conjugate to
the angle, so ``τ · Ω = Σ τ_j q̇_j``). Mechanical power (paper Eq. 12) is ``P = Σ_j max(τ_j q̇_j, 0)`` over both
wings; the signed power ``Σ τ_j q̇_j`` is what the work-energy balance uses.

Gravity acts along -z_G. Inputs are SI; body angular velocity and its rate are in body axes where named ``_b``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fwmav.errors import SolverError, invalid
from fwmav.frames import FLIP_Z, MIRROR_Y, R_sp_w, joint_axes_sp, rot_y, side_sign
from fwmav.kinematics import JointState

SIDES = ("left", "right")


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass(frozen=True)
class WingRelative:
    """One wing relative to the body, in b: pose ``R_b_w``, joint axes (columns sweep, elevation, rotation),
    relative angular velocity ``omega_rel_b`` and the time derivative of its b components ``omegadot_rel_b``."""

    R_b_w: np.ndarray
    axes_b: np.ndarray
    omega_rel_b: np.ndarray
    omegadot_rel_b: np.ndarray


def wing_relative(stroke_plane_angle: float, side: str, js: JointState) -> WingRelative:
    """Relative kinematics of ``side``'s wing from its joint angles, rates and accelerations."""
    phi, th, al = js.q
    pd, td, ad = js.qd
    R_b_sp = rot_y(stroke_plane_angle)
    A = joint_axes_sp(phi, th)
    a_phi, a_th, a_al = A[:, 0], A[:, 1], A[:, 2]
    # axis rates: a_elev turns with the sweep, a_rot with sweep and elevation
    da_th = _cross(pd * a_phi, a_th)
    da_al = _cross(pd * a_phi + td * a_th, a_al)
    w_sp = A @ js.qd
    wd_sp = A @ js.qdd + td * da_th + ad * da_al
    R = R_b_sp @ R_sp_w(phi, th, al)
    axes = R_b_sp @ A
    w = R_b_sp @ w_sp
    wd = R_b_sp @ wd_sp
    if side_sign(side) < 0:
        # mirror image: frames M R D; axial vectors (angular velocity, joint axes) pick up det(M) = -1
        R = MIRROR_Y @ R @ FLIP_Z
        axes = -MIRROR_Y @ axes
        w = -MIRROR_Y @ w
        wd = -MIRROR_Y @ wd
    return WingRelative(R, axes, w, wd)


@dataclass
class WingResult:
    """One wing at one instant, in G (see :class:`MultibodyResult`)."""

    r_hinge_G: np.ndarray
    R_G_w: np.ndarray
    v_hinge_G: np.ndarray
    a_hinge_G: np.ndarray
    omega_G: np.ndarray
    alpha_G: np.ndarray
    r_com_G: np.ndarray
    v_com_G: np.ndarray
    a_com_G: np.ndarray
    joint_moment_G: np.ndarray  # moment applied by the body on the wing through the joint (N m)
    joint_force_G: np.ndarray  # force applied by the body on the wing at the hinge (N)
    joint_torque: np.ndarray  # [sweep, elevation, rotation] generalised torques (N m)
    joint_power: np.ndarray  # τ_j q̇_j (W)
    axes_G: np.ndarray
    inertia_com_G: np.ndarray


@dataclass
class MultibodyResult:
    """Accelerations, joint loads and (optionally) invariants of the system at one instant.

    ``a_G``: body centre-of-mass acceleration (m/s²); ``omegadot_b``: body angular acceleration in b (rad/s²);
    ``external_force_G``/``external_moment_G``: the extra load on the body (at its centre of mass) that keeps a
    prescribed body motion (tethered mode; zero in free flight); ``wings``: per-wing results."""

    a_G: np.ndarray
    omegadot_b: np.ndarray
    alpha_G: np.ndarray
    external_force_G: np.ndarray
    external_moment_G: np.ndarray
    wings: dict[str, WingResult]

    @property
    def power_positive(self) -> float:
        """Paper Eq. 12: Σ over both wings and the three angles of max(τ_j q̇_j, 0) (W)."""
        return float(sum(np.maximum(w.joint_power, 0.0).sum() for w in self.wings.values()))

    @property
    def power_signed(self) -> float:
        return float(sum(w.joint_power.sum() for w in self.wings.values()))


@dataclass
class _WingParts:
    rel: WingRelative
    R_G_w: np.ndarray
    s: np.ndarray  # hinge offset from the body centre of mass, G
    d: np.ndarray  # wing centre of mass offset from the hinge, G
    rho: np.ndarray  # s + d
    omega_G: np.ndarray  # wing angular velocity
    kappa: np.ndarray  # wing angular acceleration minus the body's
    I_c: np.ndarray  # inertia about the wing centre of mass, G
    b_c: np.ndarray  # wing centre-of-mass acceleration terms free of the body accelerations
    m: float


@dataclass
class SystemKinematics:
    """The load-independent part of one instant (see :meth:`Multibody.kinematics`)."""

    r_G: np.ndarray
    R_G_b: np.ndarray
    v_G: np.ndarray
    omega_G: np.ndarray
    joints: dict[str, JointState]
    mass_matrix: np.ndarray  # 6x6 for [a_G, omegadot_G]
    rhs_inertial: np.ndarray  # right-hand side without aerodynamic loads (gravity and inertial terms)
    parts: dict[str, _WingParts]

    def wing_pose(self, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(hinge position, R_G_w, hinge velocity, wing angular velocity, kappa) in G; the wing's angular
        acceleration is kappa plus the body's."""
        p = self.parts[side]
        return self.r_G + p.s, p.R_G_w, self.v_G + _cross(self.omega_G, p.s), p.omega_G, p.kappa


class Multibody:
    """The body + two wings of ``vehicle``. ``gravity`` (m/s², along -z_G) defaults to the vehicle's."""

    def __init__(self, vehicle, gravity: float | None = None) -> None:
        self.vehicle = vehicle
        g = vehicle.gravity if gravity is None else float(gravity)
        if not np.isfinite(g) or g < 0:
            raise invalid("gravity", gravity, "a finite number >= 0 (m/s², along -z_G)")
        self.g_G = np.array([0.0, 0.0, -g])
        self.m_b = vehicle.body.mass
        self.I_b_b = vehicle.body.inertia_b
        self.beta = vehicle.stroke_plane_angle
        self.side_props = {}
        for side in SIDES:
            m, c_w, I_h_w = vehicle.wing_mass_w(side)
            I_c_w = I_h_w - m * (np.dot(c_w, c_w) * np.eye(3) - np.outer(c_w, c_w))
            self.side_props[side] = (vehicle.hinge_b(side), m, c_w, I_c_w)
        self.m_tot = self.m_b + sum(p[1] for p in self.side_props.values())

    def kinematics(
        self,
        r_G: np.ndarray,
        R_G_b: np.ndarray,
        v_G: np.ndarray,
        omega_b: np.ndarray,
        joints: dict[str, JointState],
    ) -> SystemKinematics:
        """Everything that does not depend on the loads: poses, velocities, the mass matrix and the inertial
        part of the right-hand side (evaluate once, solve for several load cases)."""
        R = R_G_b
        g = self.g_G
        w = R @ omega_b
        M12 = np.zeros((3, 3))
        M22 = R @ self.I_b_b @ R.T
        r1 = self.m_tot * g
        r2 = -_cross(w, M22 @ w)
        parts = {}
        for side in SIDES:
            r_h_b, m, c_w, I_c_w = self.side_props[side]
            rel = wing_relative(self.beta, side, joints[side])
            R_G_w = R @ rel.R_b_w
            s = R @ r_h_b
            d = R_G_w @ c_w
            rho = s + d
            Om = R @ rel.omega_rel_b
            w_w = w + Om
            kappa = _cross(w, Om) + R @ rel.omegadot_rel_b
            I_c = R_G_w @ I_c_w @ R_G_w.T
            b_c = _cross(w, _cross(w, s)) + _cross(kappa, d) + _cross(w_w, _cross(w_w, d))
            S = _skew(rho)
            M12 -= m * S
            M22 = M22 + I_c - m * (S @ S)
            r1 = r1 - m * b_c
            r2 = r2 - _cross(w_w, I_c @ w_w) - I_c @ kappa - m * _cross(rho, b_c - g)
            parts[side] = _WingParts(rel, R_G_w, s, d, rho, w_w, kappa, I_c, b_c, m)
        Mfull = np.empty((6, 6))
        Mfull[:3, :3] = self.m_tot * np.eye(3)
        Mfull[:3, 3:] = M12
        Mfull[3:, :3] = -M12  # = Σ m [ρ]×
        Mfull[3:, 3:] = M22
        return SystemKinematics(r_G, R, v_G, w, joints, Mfull, np.concatenate([r1, r2]), parts)

    def evaluate(
        self,
        r_G: np.ndarray,
        R_G_b: np.ndarray,
        v_G: np.ndarray,
        omega_b: np.ndarray,
        joints: dict[str, JointState],
        force_G: np.ndarray,
        moment_G: np.ndarray,
        prescribed: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> MultibodyResult:
        """Solve the system at one instant.

        ``force_G``/``moment_G``: aerodynamic loads, arrays (3, 3) in the order left, right, body (wing moments
        about the hinge, body moment about its centre of mass). ``prescribed = (a_G, omegadot_b)`` imposes the
        body accelerations instead of solving for them (tethered mode) and returns the external load needed."""
        return self.solve(self.kinematics(r_G, R_G_b, v_G, omega_b, joints), force_G, moment_G, prescribed)

    def solve(
        self,
        kin: SystemKinematics,
        force_G: np.ndarray,
        moment_G: np.ndarray,
        prescribed: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> MultibodyResult:
        """:meth:`evaluate` from precomputed :meth:`kinematics`."""
        R = kin.R_G_b
        g = self.g_G
        w = kin.omega_G
        r_G, v_G = kin.r_G, kin.v_G
        # loads enter the right-hand side: total force, and the moment about the body centre of mass
        m_com = moment_G[2].copy()
        for i, side in enumerate(SIDES):
            m_com += moment_G[i] + _cross(kin.parts[side].s, force_G[i])
        rhs = kin.rhs_inertial + np.concatenate([force_G.sum(axis=0), m_com])
        Mfull = kin.mass_matrix
        if prescribed is None:
            try:
                x = np.linalg.solve(Mfull, rhs)
            except np.linalg.LinAlgError as exc:  # pragma: no cover - SPD by construction
                raise SolverError(f"singular system mass matrix ({exc})") from None
            a, alpha = x[:3], x[3:]
            ext = np.zeros(6)
        else:
            a = np.asarray(prescribed[0], dtype=float)
            alpha = R @ np.asarray(prescribed[1], dtype=float)
            ext = Mfull @ np.concatenate([a, alpha]) - rhs
        joints = kin.joints
        wings = {}
        for i, side in enumerate(SIDES):
            pt = kin.parts[side]
            rel, R_G_w, s, d, rho, w_w, kappa, I_c, b_c, m = (
                pt.rel,
                pt.R_G_w,
                pt.s,
                pt.d,
                pt.rho,
                pt.omega_G,
                pt.kappa,
                pt.I_c,
                pt.b_c,
                pt.m,
            )
            alpha_w = alpha + kappa
            a_c = a - _cross(rho, alpha) + b_c
            tau = I_c @ alpha_w + _cross(w_w, I_c @ w_w) - moment_G[i] + m * _cross(d, a_c - g)
            f_j = m * (a_c - g) - force_G[i]
            axes_G = R @ rel.axes_b
            tau_j = axes_G.T @ tau
            js = joints[side]
            wings[side] = WingResult(
                r_hinge_G=r_G + s,
                R_G_w=R_G_w,
                v_hinge_G=v_G + _cross(w, s),
                a_hinge_G=a + _cross(alpha, s) + _cross(w, _cross(w, s)),
                omega_G=w_w,
                alpha_G=alpha_w,
                r_com_G=r_G + rho,
                v_com_G=v_G + _cross(w, s) + _cross(w_w, d),
                a_com_G=a_c,
                joint_moment_G=tau,
                joint_force_G=f_j,
                joint_torque=tau_j,
                joint_power=tau_j * js.qd,
                axes_G=axes_G,
                inertia_com_G=I_c,
            )
        return MultibodyResult(a, R.T @ alpha, alpha, ext[:3], ext[3:], wings)

    # --- invariants --------------------------------------------------------------------------------------------
    def invariants(
        self, r_G: np.ndarray, R_G_b: np.ndarray, v_G: np.ndarray, omega_b: np.ndarray, res: MultibodyResult
    ) -> dict[str, np.ndarray | float]:
        """Linear momentum (kg m/s), angular momentum about the G origin (kg m²/s), kinetic and potential energy
        (J, potential zero at z_G = 0), system centre of mass (m) and its velocity (m/s)."""
        w = R_G_b @ omega_b
        I_b = R_G_b @ self.I_b_b @ R_G_b.T
        P = self.m_b * v_G
        H = _cross(r_G, self.m_b * v_G) + I_b @ w
        KE = 0.5 * self.m_b * float(v_G @ v_G) + 0.5 * float(w @ I_b @ w)
        mz = self.m_b * r_G
        for side, wr in res.wings.items():
            m = self.side_props[side][1]
            P = P + m * wr.v_com_G
            H = H + _cross(wr.r_com_G, m * wr.v_com_G) + wr.inertia_com_G @ wr.omega_G
            KE += 0.5 * m * float(wr.v_com_G @ wr.v_com_G) + 0.5 * float(wr.omega_G @ wr.inertia_com_G @ wr.omega_G)
            mz = mz + m * wr.r_com_G
        com = mz / self.m_tot
        PE = -float(self.g_G @ mz)
        return {
            "momentum_G": P,
            "angular_momentum_G": H,
            "kinetic_energy": KE,
            "potential_energy": PE,
            "com_G": com,
            "v_com_G": P / self.m_tot,
        }

    def aero_power(
        self,
        v_G: np.ndarray,
        omega_b: np.ndarray,
        R_G_b: np.ndarray,
        res: MultibodyResult,
        force_G: np.ndarray,
        moment_G: np.ndarray,
    ) -> float:
        """Power of the aerodynamic loads on the vehicle (W): Σ F·v_point + M·ω per surface."""
        w = R_G_b @ omega_b
        p = float(force_G[2] @ v_G + moment_G[2] @ w)
        for i, side in enumerate(SIDES):
            wr = res.wings[side]
            p += float(force_G[i] @ wr.v_hinge_G + moment_G[i] @ wr.omega_G)
        return p


__all__ = ["Multibody", "MultibodyResult", "WingResult", "WingRelative", "wing_relative", "SIDES"]
