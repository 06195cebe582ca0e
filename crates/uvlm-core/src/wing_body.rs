//! The body inside the UVLM solver: a closed source–doublet panel surface (Morino, Dirichlet; `body`) solved in one
//! linear system with the wings' vortex rings (Neumann), every step.
//!
//! **Unknowns and rows.** Wing ring circulations Γ first (in surface order), then body doublets μ. Wing rows are the
//! Neumann conditions at the collocation points, n·(V∞ + u − v_kin) = 0; body rows the Dirichlet condition of zero
//! interior perturbation potential at the panel centroids (`body` module). The cross terms use the one identity of
//! `panel_influence`: a vortex ring of circulation Γ *is* a constant doublet panel with μ = −Γ on the same nodes
//! ([`Panel::vortex_ring_influence`]). So a wing ring (and the attached wake ring of a trailing-edge ring, the
//! implicit Kutta condition), and every free wake ring, enters a body row as the ring's doublet potential; a body
//! doublet enters a wing row as the velocity of the equivalent ring, and the body's sources (σ = n·(v_kin − V∞),
//! known) as a source velocity on the right-hand side.
//!
//! **Body surface flow and loads.** The wings and wakes are continuous across the body surface, so with the
//! interior perturbation potential zero the outer-surface perturbation potential is μ itself, including the part
//! the wings and wakes induce. The surface velocity is ∇_s μ + σ n, and unsteady Bernoulli with dμ/dt following the
//! panel (`body::surface_loads`) therefore includes ∂φ/∂t of the wing- and wake-induced flow.
//!
//! **Wake.** Free wake nodes convect with the body's doublet and source velocities added to the wings' and wakes'.
//! A wake node whose path in the body frame (previous pose to current pose) crosses a body panel is put back
//! outside, at the hit point plus `wake::CROSSING_OFFSET_FRACTION` √area along the normal: the rule the wings use
//! (`wake`), with the first hit over wings and body corrected.
//!
//! **Mirror symmetry.** The body mesh's mirror map through its x_b–z_b plane is found once (to 1e-9 of its size);
//! when the wings form mirrored pairs, their motions and moment points are mirror images, and the body, its motion
//! and the free stream are symmetric (each to a relative 1e-10), the step is solved as a symmetric state: the half
//! system of the representative unknowns, Γ' = −Γ for a mirrored ring (its normal is −M n) and μ' = μ for a mirrored
//! body panel (a potential is a scalar), mirrored wing loads and wakes copied from their partners, body loads summed
//! in mirror pairs. Side force, rolling and yawing moment are then exactly zero, and round-off cannot seed an
//! asymmetric wake (the panel formulas of a mirrored panel run through its nodes in another order, so a bitwise
//! check of the assembled matrix, as the wing-only solver does, cannot succeed with a body).
//!
//! **Known limit.** The put-back keeps wake *nodes* outside the body, but a wake panel between two nodes can still
//! sweep over body collocation points; its doublet potential jumps by Γ there, and dμ/dt with it. In hover this
//! happens once the inner wing's wake descends onto the body (second wingbeat of `tests/wing_body.rs`): on body
//! meshes finer than ~24 × 12 the body force then spikes (tens of mN). A near-surface treatment of the wake (push
//! nodes to a mesh-independent stand-off, or smooth the wake potential in the Dirichlet rows) is still to be done.
//!
//! Frames and units: G, SI; the body mesh in its frame b (x_b to the head, docs/FRAMES.md).

#![allow(non_snake_case)]

use crate::body::{self, BodySystem, Flow, InfluenceOptions, SurfaceGradient, SurfaceState};
use crate::body_mesh::BodyMesh;
use crate::error::{Result, UvlmError};
use crate::geometry::{Mat3, RigidMotion, Vec3};
use crate::panel_influence::Panel;
use crate::wake::{segment_triangle, CROSSING_OFFSET_FRACTION};
use rayon::prelude::*;

/// Relative tolerance of the symmetry tests on motions and points (see the module documentation).
pub const SYMMETRY_TOL: f64 = 1e-10;
/// Tolerance of the body mesh's mirror map, in units of the mesh size.
const MESH_MIRROR_TOL: f64 = 1e-9;

/// Force and moment on the body for one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyLoads {
    /// Pressure force on the body (N, G).
    pub force_g: Vec3,
    /// Its moment about the caller's point (N·m, G).
    pub moment_g: Vec3,
}

/// Reflection through the x–z plane, M = diag(1, −1, 1).
#[inline]
pub(crate) fn reflect(v: &Vec3) -> Vec3 {
    Vec3::new(v.x, -v.y, v.z)
}

/// The body's state between steps.
#[derive(Debug, Clone)]
pub(crate) struct BodyState {
    pub mesh: BodyMesh,
    /// Body-on-body Dirichlet block (body frame; invariant under rigid motion).
    pub system: BodySystem,
    pub gradient: SurfaceGradient,
    pub far: f64,
    /// Local bounding box, padded by the crossing offset.
    bbox: (Vec3, Vec3),
    /// Panel index of each panel's mirror image through x_b–z_b, if the mesh is mirror-symmetric.
    pub mirror: Option<Vec<usize>>,
    pub panels_g: Vec<Panel>,
    pub sigma: Vec<f64>,
    pub mu: Vec<f64>,
    pub p_gauge: Vec<f64>,
    /// (time, μ) of the last two steps, oldest first.
    pub history: Vec<(f64, Vec<f64>)>,
    pub pose: RigidMotion,
    pub prev_pose: Option<RigidMotion>,
}

impl BodyState {
    pub fn new(mesh: BodyMesh, far_field_ratio: f64) -> Result<Self> {
        let opts = InfluenceOptions { far_field_ratio };
        let system = body::assemble_body_system(mesh.panels_b(), &opts)?;
        if !system.doublet.iter().chain(&system.source).all(|v| v.is_finite()) {
            return Err(UvlmError::solver(
                "body influence assembly",
                "non-finite influence coefficient",
            ));
        }
        let gradient = SurfaceGradient::new(&mesh)?;
        let nodes = mesh.nodes_b();
        let (mut lo, mut hi) = (nodes[0], nodes[0]);
        for p in nodes {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let pad = mesh.panels_b().iter().fold(0.0f64, |m, p| m.max(p.area().sqrt())) * CROSSING_OFFSET_FRACTION * 2.0;
        let bbox = (lo - Vec3::repeat(pad), hi + Vec3::repeat(pad));
        let mirror = mirror_map(&mesh, (hi - lo).norm());
        let n = mesh.n_panels();
        Ok(Self {
            mesh,
            system,
            gradient,
            far: far_field_ratio,
            bbox,
            mirror,
            panels_g: Vec::new(),
            sigma: vec![0.0; n],
            mu: vec![0.0; n],
            p_gauge: vec![0.0; n],
            history: Vec::new(),
            pose: RigidMotion::identity(),
            prev_pose: None,
        })
    }

    pub fn n(&self) -> usize {
        self.mesh.n_panels()
    }

    pub fn reset(&mut self) {
        self.history.clear();
        self.prev_pose = None;
        self.mu.iter_mut().for_each(|v| *v = 0.0);
        self.p_gauge.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Move the panels to `motion` and set the sources for the free stream `v_inf_g`.
    pub fn place(&mut self, motion: &RigidMotion, v_inf_g: &Vec3, first: bool) {
        if !first {
            self.prev_pose = Some(self.pose);
        }
        self.pose = *motion;
        self.panels_g = body::panels_in_G(&self.mesh, motion);
        self.sigma = body::source_strengths(
            &self.panels_g,
            motion,
            &Flow {
                v_freestream_G: *v_inf_g,
                rho: 1.0,
            },
        );
    }

    /// Whether the body, its motion and the free stream are symmetric about the x–z plane of G.
    pub fn is_symmetric(&self, motion: &RigidMotion, v_inf_g: &Vec3) -> bool {
        if self.mirror.is_none() {
            return false;
        }
        let m = Mat3::from_diagonal(&Vec3::new(1.0, -1.0, 1.0));
        let scale = |v: &Vec3| SYMMETRY_TOL * (1.0 + v.norm());
        motion.origin_g.y.abs() <= scale(&motion.origin_g)
            && (m * motion.r_g_local * m - motion.r_g_local).abs().max() <= SYMMETRY_TOL
            && motion.v_origin_g.y.abs() <= scale(&motion.v_origin_g)
            && motion.omega_g.x.abs().max(motion.omega_g.z.abs()) <= scale(&motion.omega_g)
            && v_inf_g.y.abs() <= scale(v_inf_g)
    }

    /// Velocity induced by the body's doublets (as vortex rings) and sources at each point, added to `out`. Each
    /// point's sum runs over the panels in index order on one thread (deterministic).
    pub fn add_velocities(&self, points: &[Vec3], out: &mut [Vec3]) {
        let (panels, mu, sigma, far) = (&self.panels_g, &self.mu, &self.sigma, self.far);
        out.par_iter_mut()
            .zip(points.par_iter())
            .with_min_len(8)
            .for_each(|(o, p)| {
                let mut v = Vec3::zeros();
                for (j, pa) in panels.iter().enumerate() {
                    let (vs, vd) = pa.velocities(p, far);
                    v += vs * sigma[j] + vd * mu[j];
                }
                *o += v;
            });
    }

    /// Put back a wake node whose path `old_g → new_g` (previous pose → current pose, in the body frame) crosses
    /// the body surface: returns the path parameter of the first hit and the corrected position.
    pub fn uncross(&self, old_g: &Vec3, new_g: &Vec3) -> Option<(f64, Vec3)> {
        let prev = self.prev_pose.as_ref()?;
        let p = prev.point_to_local(old_g);
        let q = self.pose.point_to_local(new_g);
        let (lo, hi) = &self.bbox;
        let (plo, phi) = (p.inf(&q), p.sup(&q));
        if (0..3).any(|k| phi[k] < lo[k] || plo[k] > hi[k]) {
            return None;
        }
        let mut best: Option<(f64, usize)> = None;
        for (k, pa) in self.mesh.panels_b().iter().enumerate() {
            let x = pa.nodes();
            for (a, b, c) in [(x[0], x[1], x[2]), (x[0], x[2], x[3])] {
                if (b - a).cross(&(c - a)).norm_squared() == 0.0 {
                    continue;
                }
                if let Some(t) = segment_triangle(&p, &q, &a, &b, &c) {
                    if best.is_none_or(|(tb, _)| t < tb) {
                        best = Some((t, k));
                    }
                }
            }
        }
        let (t, k) = best?;
        let pa = &self.mesh.panels_b()[k];
        let n = pa.normal();
        let hit = p + t * (q - p);
        let side = if (p - hit).dot(&n) >= 0.0 { 1.0 } else { -1.0 };
        let offset = CROSSING_OFFSET_FRACTION * pa.area().sqrt();
        Some((t, self.pose.point_to_g(&(hit + side * offset * n))))
    }

    /// Pressures (unsteady Bernoulli), force and moment about `r_ref` at time `t`; the step's μ joins the history.
    /// With `symmetric`, pressures are taken from the representative panel of each mirror pair and the force and
    /// moment summed pair by pair, so that side force, rolling and yawing moment are exactly zero.
    pub fn loads(&mut self, t: f64, flow: &Flow, r_ref: &Vec3, symmetric: bool) -> Result<BodyLoads> {
        let dmu_dt = body::backward_derivative(t, &self.mu, &self.history);
        let state = SurfaceState {
            panels_G: &self.panels_g,
            mu: &self.mu,
            dmu_dt: &dmu_dt,
            sigma: &self.sigma,
            v_extra_G: None,
        };
        let sl = body::surface_loads(&state, &self.gradient, &self.pose, flow, r_ref)?;
        let mut out = BodyLoads {
            force_g: sl.force_G,
            moment_g: sl.moment_G,
        };
        self.p_gauge = sl.p_gauge;
        if let (true, Some(mirror)) = (symmetric, &self.mirror) {
            let (mut f, mut m) = (Vec3::zeros(), Vec3::zeros());
            for (i, &j) in mirror.iter().enumerate() {
                if j < i {
                    continue;
                }
                let pa = &self.panels_g[i];
                let df = pa.normal() * (-self.p_gauge[i] * pa.area());
                let dm = (pa.centroid() - r_ref).cross(&df);
                if j == i {
                    f += Vec3::new(df.x, 0.0, df.z);
                    m += Vec3::new(0.0, dm.y, 0.0);
                } else {
                    // The mirror panel's force is M df and its moment −M dm (a pseudovector).
                    f += Vec3::new(df.x + df.x, 0.0, df.z + df.z);
                    m += Vec3::new(0.0, dm.y + dm.y, 0.0);
                    self.p_gauge[j] = self.p_gauge[i];
                }
            }
            out = BodyLoads {
                force_g: f,
                moment_g: m,
            };
        }
        self.history.push((t, self.mu.clone()));
        if self.history.len() > 2 {
            self.history.remove(0);
        }
        Ok(out)
    }
}

/// The mirror map of a body mesh through its x_b–z_b plane: panel j is the image of panel i when its centroid and
/// normal are those of i reflected, within `MESH_MIRROR_TOL` of the mesh size. `None` if some panel has no image.
fn mirror_map(mesh: &BodyMesh, size: f64) -> Option<Vec<usize>> {
    let panels = mesh.panels_b();
    let tol = MESH_MIRROR_TOL * size;
    let mut order: Vec<usize> = (0..panels.len()).collect();
    order.sort_by(|&a, &b| panels[a].centroid().x.total_cmp(&panels[b].centroid().x));
    let xs: Vec<f64> = order.iter().map(|&k| panels[k].centroid().x).collect();
    let mut map = vec![usize::MAX; panels.len()];
    for (i, pa) in panels.iter().enumerate() {
        let c = reflect(&pa.centroid());
        let n = reflect(&pa.normal());
        let start = xs.partition_point(|&x| x < c.x - tol);
        let found = order[start..]
            .iter()
            .take_while(|&&k| panels[k].centroid().x <= c.x + tol)
            .find(|&&k| (panels[k].centroid() - c).norm() <= tol && (panels[k].normal() - n).norm() <= 1e-6)?;
        map[i] = *found;
    }
    // An involution, or it is not a mirror map.
    map.iter().enumerate().all(|(i, &j)| map[j] == i).then_some(map)
}

/// Unit-circulation ring panels of a wing: ring (i, j) on the ring lattice and, for the trailing-edge rings, the
/// attached wake ring (its columns add both). A degenerate ring (zero area) is `None` and contributes nothing.
pub(crate) fn wing_ring_panels(
    rings: &[Vec3],
    n_chord: usize,
    n_span: usize,
    attached: Option<&[Vec3]>,
) -> Vec<(Option<Panel>, Option<Panel>)> {
    let ns1 = n_span + 1;
    let quad = |a: Vec3, b: Vec3, c: Vec3, d: Vec3| Panel::new([a, b, c, d]).ok();
    let mut out = Vec::with_capacity(n_chord * n_span);
    for i in 0..n_chord {
        for j in 0..n_span {
            let r = |ii: usize, jj: usize| rings[ii * ns1 + jj];
            let ring = quad(r(i, j), r(i, j + 1), r(i + 1, j + 1), r(i + 1, j));
            let wake = match (i + 1 == n_chord, attached) {
                (true, Some(l0)) => quad(r(n_chord, j), r(n_chord, j + 1), l0[j + 1], l0[j]),
                _ => None,
            };
            out.push((ring, wake));
        }
    }
    out
}

/// Ring panels of a free wake lattice with their circulations (`lines` newest first, ring r between lines r and
/// r + 1).
pub(crate) fn wake_ring_panels(lines: &[&[Vec3]], gammas: &[&[f64]], out: &mut Vec<(Panel, f64)>) {
    for (r, g) in gammas.iter().enumerate() {
        let (a, b) = (lines[r], lines[r + 1]);
        for (j, &gj) in g.iter().enumerate() {
            if gj == 0.0 {
                continue;
            }
            if let Ok(p) = Panel::new([a[j], a[j + 1], b[j + 1], b[j]]) {
                out.push((p, gj));
            }
        }
    }
}

/// The coupled matrix (row-major, `n + n_b` square) and right-hand side from the wing-only block `a_wing`
/// (n × n, wing rows and columns) and `rhs_wing`. `colloc` are the wing collocation points and normals,
/// `ring_panels` the ring panels of every wing unknown ([`wing_ring_panels`], in unknown order), `wake_rings` the
/// free wake rings with their circulations. Parallel over rows, each entry by one thread in a fixed order.
pub(crate) fn coupled_system(
    body: &BodyState,
    a_wing: &[f64],
    rhs_wing: &[f64],
    colloc: &[(Vec3, Vec3)],
    ring_panels: &[(Option<Panel>, Option<Panel>)],
    wake_rings: &[(Panel, f64)],
) -> (Vec<f64>, Vec<f64>) {
    let n = rhs_wing.len();
    let nb = body.n();
    let nt = n + nb;
    let far = body.far;
    let mut a = vec![0.0; nt * nt];
    let mut rhs = vec![0.0; nt];
    let (wing_rows, body_rows) = a.split_at_mut(n * nt);
    let (rhs_w, rhs_b) = rhs.split_at_mut(n);
    // Wing Neumann rows: own block, body doublets as rings (columns), body sources (right-hand side).
    wing_rows
        .par_chunks_mut(nt.max(1))
        .zip(rhs_w.par_iter_mut())
        .enumerate()
        .for_each(|(i, (row, r))| {
            row[..n].copy_from_slice(&a_wing[i * n..(i + 1) * n]);
            let (c, nrm) = colloc[i];
            let mut u_src = Vec3::zeros();
            for (j, pa) in body.panels_g.iter().enumerate() {
                let (vs, vd) = pa.velocities(&c, far);
                row[n + j] = nrm.dot(&vd);
                u_src += vs * body.sigma[j];
            }
            *r = rhs_wing[i] - nrm.dot(&u_src);
        });
    // Body Dirichlet rows: wing rings (+ attached wake rings) as doublets μ = −Γ, the body block, sources and the
    // free wake's potential.
    body_rows
        .par_chunks_mut(nt.max(1))
        .zip(rhs_b.par_iter_mut())
        .enumerate()
        .for_each(|(i, (row, r))| {
            let x = body.panels_g[i].centroid();
            for (k, (ring, attached)) in ring_panels.iter().enumerate() {
                let mut v = ring.as_ref().map_or(0.0, |p| p.vortex_ring_influence(&x, far).0);
                if let Some(p) = attached {
                    v += p.vortex_ring_influence(&x, far).0;
                }
                row[k] = v;
            }
            row[n..].copy_from_slice(&body.system.doublet[i * nb..(i + 1) * nb]);
            let src: f64 = body.system.source[i * nb..(i + 1) * nb]
                .iter()
                .zip(&body.sigma)
                .map(|(b, s)| b * s)
                .sum();
            let phi_wake: f64 = wake_rings
                .iter()
                .map(|(p, g)| g * p.vortex_ring_influence(&x, far).0)
                .sum();
            *r = -src - phi_wake;
        });
    (a, rhs)
}

/// Solve `a x = b` (row-major, `n` square) for a state with the symmetry x[perm[j]] = sign[j] x[j] (perm an
/// involution): the half system of the representatives j ≤ perm[j], with column j folded onto its image, then the
/// images set exactly from their representatives.
pub(crate) fn symmetric_solve(a: &[f64], b: &[f64], perm: &[usize], sign: &[f64]) -> Vec<f64> {
    use faer::linalg::solvers::Solve;
    let n = b.len();
    let reps: Vec<usize> = (0..n).filter(|&j| j <= perm[j]).collect();
    let m = reps.len();
    let c = faer::Mat::<f64>::from_fn(m, m, |r, q| {
        let (i, j) = (reps[r], reps[q]);
        if perm[j] == j {
            a[i * n + j]
        } else {
            a[i * n + j] + sign[j] * a[i * n + perm[j]]
        }
    });
    let rhs = faer::Mat::<f64>::from_fn(m, 1, |r, _| b[reps[r]]);
    let x = c.partial_piv_lu().solve(&rhs);
    let mut out = vec![0.0; n];
    for (r, &j) in reps.iter().enumerate() {
        out[j] = x[(r, 0)];
        if perm[j] != j {
            out[perm[j]] = sign[j] * x[(r, 0)];
        }
    }
    out
}
