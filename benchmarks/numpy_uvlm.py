"""A straightforward numpy implementation of one UVLM time step: the baseline of ``benchmarks/run.py``.

It does what one step of the Rust core does for a set of vortex-ring lattices with a free wake, written the way a
careful numpy user would (vectorised over all segment–point pairs, ``numpy.linalg.solve``): influence matrix,
right-hand side with the wake and kinematic velocities, solve, shed the trailing-edge row, convect the wake with the
induced velocity. It is deliberately independent of the Rust code, so the test suite also uses it as a second
implementation to check the Rust circulations against.

Vortex core: the same Vatistas n = 2 regularisation as the Rust default (Vatistas 1991, Exp. Fluids 11:73), with a
fixed core radius.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

INV_4PI = 0.25 / np.pi


def segment_velocity(points: np.ndarray, a: np.ndarray, b: np.ndarray, gamma: np.ndarray, rc: float) -> np.ndarray:
    """Velocity (m/s) at ``points`` (P, 3) induced by straight segments a→b (S, 3) of circulation ``gamma`` (S,).

    Returns (P, 3). Vatistas n = 2 core of radius ``rc`` (m) on the perpendicular distance.
    """
    r1 = points[:, None, :] - a[None, :, :]
    r2 = points[:, None, :] - b[None, :, :]
    r0 = (b - a)[None, :, :]
    cross = np.cross(r1, r2)
    c2 = np.einsum("psk,psk->ps", cross, cross)
    l2 = np.einsum("psk,psk->ps", r0, r0)
    n1 = np.linalg.norm(r1, axis=2)
    n2 = np.linalg.norm(r2, axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        dot = np.einsum("psk,psk->ps", r0, r1 / n1[..., None] - r2 / n2[..., None])
        h2 = c2 / l2  # squared perpendicular distance
        # Vatistas n=2: 1/h^2 -> h^2 / sqrt(h^8 + rc^8)^(1/2)... written on h: factor h^2/sqrt(h^4 + rc^4) / h^2
        k = gamma[None, :] * INV_4PI * dot / (l2 * np.sqrt(h2 * h2 + rc**4))
    k = np.where(np.isfinite(k), k, 0.0)
    return np.einsum("ps,psk->pk", k, cross)


def ring_segments(nodes: np.ndarray, gamma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The four segments of every ring of a lattice with nodes (m+1, n+1, 3) and ring strengths (m, n)."""
    p00, p10 = nodes[:-1, :-1], nodes[1:, :-1]
    p11, p01 = nodes[1:, 1:], nodes[:-1, 1:]
    a = np.concatenate([p00, p10, p11, p01]).reshape(-1, 3)
    b = np.concatenate([p10, p11, p01, p00]).reshape(-1, 3)
    g = np.concatenate([gamma] * 4).reshape(-1)
    return a, b, g


@dataclass
class NumpyLattice:
    """One lifting surface: ring nodes in G (m+1, n+1, 3) at the current time, and its wake."""

    rings: np.ndarray
    wake_nodes: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    wake_gamma: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    gamma: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def shape(self) -> tuple[int, int]:
        return self.rings.shape[0] - 1, self.rings.shape[1] - 1

    def collocation(self) -> tuple[np.ndarray, np.ndarray]:
        r = self.rings
        c = 0.25 * (r[:-1, :-1] + r[1:, :-1] + r[1:, 1:] + r[:-1, 1:])
        n = np.cross(r[1:, 1:] - r[:-1, :-1], r[:-1, 1:] - r[1:, :-1])
        n /= np.linalg.norm(n, axis=2, keepdims=True)
        return c.reshape(-1, 3), n.reshape(-1, 3)


def step(
    surfaces: list[NumpyLattice],
    kinematic_velocity: list[np.ndarray],
    freestream: np.ndarray,
    dt: float,
    rc: float,
    max_wake_rows: int | None = None,
) -> list[np.ndarray]:
    """One UVLM step: solve the ring strengths for the current geometry, then shed and convect the wakes.

    ``kinematic_velocity[k]`` is the surface velocity at its collocation points (m·n, 3) in G. Returns the ring
    strengths per surface (m, n).
    """
    cols, normals, sizes = [], [], []
    for s in surfaces:
        c, n = s.collocation()
        cols.append(c)
        normals.append(n)
        sizes.append(c.shape[0])
    col = np.concatenate(cols)
    nrm = np.concatenate(normals)
    n_tot = col.shape[0]
    # Influence matrix: unit-strength rings of every surface at every collocation point.
    columns = []
    for s in surfaces:
        m, n = s.shape
        a, b, _ = ring_segments(s.rings, np.ones((m, n)))
        for idx in range(m * n):
            i, j = divmod(idx, n)
            sel = np.array([k * m * n + i * n + j for k in range(4)])
            v = segment_velocity(col, a[sel], b[sel], np.ones(4), rc)
            columns.append(np.einsum("pk,pk->p", v, nrm))
    influence = np.stack(columns, axis=1)
    # Right-hand side: free stream, wake and surface motion.
    v_rhs = np.broadcast_to(freestream, (n_tot, 3)) - np.concatenate(kinematic_velocity)
    for s in surfaces:
        if s.wake_gamma.size:
            a, b, g = ring_segments(s.wake_nodes, s.wake_gamma)
            v_rhs = v_rhs + segment_velocity(col, a, b, g, rc)
    rhs = -np.einsum("pk,pk->p", v_rhs, nrm)
    gamma = np.linalg.solve(influence, rhs)
    out, offset = [], 0
    for s, size in zip(surfaces, sizes, strict=True):
        s.gamma = gamma[offset : offset + size].reshape(s.shape)
        offset += size
        out.append(s.gamma)
    # Shed: the trailing-edge ring row becomes the newest wake row (nodes from TE to the convected TE).
    all_segments = [ring_segments(s.rings, s.gamma) for s in surfaces]
    for s in surfaces:
        te = s.rings[-1]
        if s.wake_nodes.size:
            s.wake_nodes = np.concatenate([te[None], s.wake_nodes])
            s.wake_gamma = np.concatenate([s.gamma[-1:], s.wake_gamma])
        else:
            s.wake_nodes = np.stack([te, te])
            s.wake_gamma = s.gamma[-1:].copy()
        if max_wake_rows is not None and s.wake_gamma.shape[0] > max_wake_rows:
            s.wake_gamma = s.wake_gamma[:max_wake_rows]
            s.wake_nodes = s.wake_nodes[: max_wake_rows + 1]
    for s in surfaces:
        if s.wake_gamma.size:
            all_segments.append(ring_segments(s.wake_nodes, s.wake_gamma))
    a = np.concatenate([x[0] for x in all_segments])
    b = np.concatenate([x[1] for x in all_segments])
    g = np.concatenate([x[2] for x in all_segments])
    for s in surfaces:
        pts = s.wake_nodes[1:].reshape(-1, 3)  # the attached TE row stays on the surface
        v = freestream + segment_velocity(pts, a, b, g, rc)
        s.wake_nodes[1:] = (pts + dt * v).reshape(s.wake_nodes[1:].shape)
    return out
