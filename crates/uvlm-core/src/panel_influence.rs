//! Influence of constant-strength quadrilateral source and doublet panels: potential and velocity at a point.
//!
//! **Owns.** The [`Panel`] geometry record (nodes, centroid, unit normal, area, size, local frame) and the unit
//! influences of a constant source (σ = 1) and a constant doublet (μ = 1) spread over it, in the near field (exact
//! formulas), in the far field (point source / point doublet) and on the panel itself (self-influence limits).
//! Any frame may be used as long as panel and field point are in the same one; all quantities are SI (m, m², m/s
//! per unit strength).
//!
//! **Node order and normal.** Nodes 0→1→2→3 go counter-clockwise when seen from the side the normal points to:
//! `n = (x2 − x0) × (x3 − x1) / |…|`. A triangle is a quad with two consecutive nodes equal (e.g. `[a, b, c, c]`);
//! the zero-length edge contributes nothing, so pole panels of bodies of revolution are valid panels.
//!
//! **Sign conventions (used by the whole body solver).**
//! - Source of strength σ (volume outflow per unit area, positive = outflow):
//!   φ_σ(P) = −σ/(4π) ∫_S dS/|P − Q|, velocity ∇φ_σ = σ/(4π) ∫_S (P − Q)/|P − Q|³ dS.
//! - Doublet of strength μ with axis n: φ_μ(P) = μ/(4π) ∫_S n·(P − Q)/|P − Q|³ dS = μ Ω(P)/(4π), with Ω the solid
//!   angle of the panel's boundary loop, positive seen from the +n side. The potential jumps by +μ crossing the
//!   panel along +n: it tends to +μ/2 on the outer (+n) side and to **−μ/2 on the inner (−n) side** of the panel.
//!   For a closed body with outward normals and μ = 1 on every panel, the sum is −1 at interior points and 0 at
//!   exterior points (solid-angle identity).
//! - Doublet ≡ vortex ring: the velocity of a doublet panel of strength μ equals that of a vortex ring through the
//!   same nodes with circulation Γ = −μ counted along the node order 0→1→2→3 (right-handed about n). Conversely, a
//!   wing vortex ring of circulation Γ (right-handed about its normal) acts as a doublet panel with μ = −Γ on the
//!   same nodes, for potential and velocity alike: see [`Panel::vortex_ring_influence`].
//!
//! **Formulas.** Near field after Hess & Smith (1967) and Katz & Plotkin, *Low-Speed Aerodynamics*, 2nd ed.,
//! §10.4.1–10.4.2 (eqs 10.89–10.105), written edge by edge with the in-plane outward edge normal ν_k so that no
//! slope m_k = Δη/Δξ (singular for edges parallel to η) appears:
//! - ∫_S dS/R = Σ_k a_k L_k − z Ω_p, with L_k = ln[(r_k + r_{k+1} + d_k)/(r_k + r_{k+1} − d_k)], a_k the in-plane
//!   distance from the projected field point to edge k (positive inside), z the height above the panel plane and
//!   Ω_p the solid angle of the (projected, planar) panel;
//! - source velocity: σ/(4π) [Σ_k ν_k L_k + Ω_p n] (in-plane part by the divergence theorem on the panel plane);
//! - doublet potential: μ Ω/(4π) with Ω the exact solid angle of the loop through the four actual (possibly
//!   non-planar) nodes, two triangles by Van Oosterom & Strackee (1983), IEEE Trans. Biomed. Eng. 30(2):125. Using
//!   the real nodes makes the doublet sheet of a closed mesh watertight, so the solid-angle identity holds to
//!   round-off. The source integral uses the panel projected onto its mean plane (K&P §10.4), as usual.
//! - doublet velocity: Biot–Savart of the equivalent ring (K&P eq. 10.115 ff.; segment formula eq. 2.72).
//!
//! **Far field.** Beyond `far_field_ratio × diameter` from the centroid (diameter = the longest of the diagonals
//! and edges) the panel is replaced by a point source σA / point doublet μA n at the centroid (K&P eqs 10.94,
//! 10.102 use 5 panel sizes). The neglected quadrupole term is O((d/R)²) relative: the tests in
//! `tests/body_influence.rs` measure below 0.1 % for the source and below 0.5 % for the doublet at the default ratio
//! [`DEFAULT_FAR_FIELD_RATIO`] = 5. Use `f64::INFINITY` to disable.
//!
//! **On the panel.** [`Panel::self_influence`] gives the limits at the centroid from a named side: doublet potential
//! ∓1/2 (inner −1/2, outer +1/2), source potential −(1/4π) Σ a_k L_k (finite), source velocity
//! (1/4π)[Σ ν_k L_k ± 2π n] (normal part ±1/2), doublet velocity the ring's principal value (continuous).
//! Off-panel calls with the point exactly in the panel plane use principal values (no ±1/2 jump).

use crate::error::{Result, UvlmError};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

const FOUR_PI: f64 = 4.0 * PI;

/// Default far-field switch distance, in panel diameters from the centroid: errors ≤ 0.25 % of the panel's
/// influence (see the module documentation). For a body alone almost every pair is near at this ratio; the switch
/// pays off for distant wake panels.
pub const DEFAULT_FAR_FIELD_RATIO: f64 = 10.0;

/// Relative tolerance below which an edge is treated as collapsed (triangle panel), in units of the diameter.
const EDGE_COLLAPSE_REL: f64 = 1e-10;
/// Relative tolerance below which a panel's area counts as zero, in units of diameter².
const AREA_ZERO_REL: f64 = 1e-12;

/// Which side of a panel a limiting value is taken on: `Outer` is the side the normal points to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The +n side (outside of a body with outward normals).
    Outer,
    /// The −n side (inside of a body with outward normals).
    Inner,
}

/// Potentials and velocities induced at one point by unit strengths (σ = 1, μ = 1) on one panel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitInfluence {
    /// Potential of a unit source (m).
    pub phi_source: f64,
    /// Potential of a unit doublet (dimensionless).
    pub phi_doublet: f64,
    /// Velocity of a unit source (dimensionless).
    pub v_source: Vector3<f64>,
    /// Velocity of a unit doublet (1/m).
    pub v_doublet: Vector3<f64>,
}

/// A quadrilateral (or degenerate-to-triangle) panel with its precomputed geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    nodes: [Vector3<f64>; 4],
    centroid: Vector3<f64>,
    normal: Vector3<f64>,
    area: f64,
    diameter: f64,
    /// In-plane unit vectors of the local frame (l, m, n right-handed).
    l: Vector3<f64>,
    m: Vector3<f64>,
    /// Nodes projected on the mean plane, coordinates (ξ, η) along (l, m) relative to the centroid.
    local: [[f64; 2]; 4],
}

/// Signed solid angle of triangle (a, b, c) given as vectors from the field point to the vertices; positive when
/// the point lies on the side of the right-handed normal of a→b→c. Van Oosterom & Strackee (1983).
#[inline]
fn solid_angle_triangle(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> f64 {
    let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
    let num = a.dot(&b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    // num < 0 when the point is on the +normal side with vectors pointing from the point to the vertices.
    -2.0 * num.atan2(den)
}

impl Panel {
    /// Build a panel from its four nodes (counter-clockwise about the intended normal; two consecutive nodes may
    /// coincide to make a triangle). Errors on non-finite coordinates and zero area.
    pub fn new(nodes: [Vector3<f64>; 4]) -> Result<Panel> {
        for (k, x) in nodes.iter().enumerate() {
            if !x.iter().all(|v| v.is_finite()) {
                return Err(UvlmError::input(
                    format!("panel node {k}"),
                    format!("({}, {}, {})", x.x, x.y, x.z),
                    "finite coordinates",
                ));
            }
        }
        let d1 = nodes[2] - nodes[0];
        let d2 = nodes[3] - nodes[1];
        let cr = d1.cross(&d2);
        let area = 0.5 * cr.norm();
        let mut diameter = d1.norm().max(d2.norm());
        for k in 0..4 {
            diameter = diameter.max((nodes[(k + 1) % 4] - nodes[k]).norm());
        }
        if diameter.is_nan() || diameter <= 0.0 || area.is_nan() || area <= AREA_ZERO_REL * diameter * diameter {
            return Err(UvlmError::geometry(
                "panel",
                format!("zero area ({area:e} m² for size {diameter:e} m): nodes coincide or are collinear"),
            ));
        }
        let normal = cr / (2.0 * area);
        // Area-weighted centroid of the two triangles (0,1,2) and (0,2,3); a collapsed triangle weighs nothing.
        let w1 = 0.5 * (nodes[1] - nodes[0]).cross(&(nodes[2] - nodes[0])).norm();
        let w2 = 0.5 * (nodes[2] - nodes[0]).cross(&(nodes[3] - nodes[0])).norm();
        let c1 = (nodes[0] + nodes[1] + nodes[2]) / 3.0;
        let c2 = (nodes[0] + nodes[2] + nodes[3]) / 3.0;
        let centroid = if w1 + w2 > 0.0 {
            (c1 * w1 + c2 * w2) / (w1 + w2)
        } else {
            (nodes[0] + nodes[1] + nodes[2] + nodes[3]) / 4.0
        };
        // d1 is perpendicular to n by construction.
        let l = d1.normalize();
        let m = normal.cross(&l);
        let mut local = [[0.0; 2]; 4];
        for k in 0..4 {
            let r = nodes[k] - centroid;
            local[k] = [r.dot(&l), r.dot(&m)];
        }
        Ok(Panel {
            nodes,
            centroid,
            normal,
            area,
            diameter,
            l,
            m,
            local,
        })
    }

    /// The panel after the rigid map x ↦ rotation·x + translation (rotation proper orthogonal; not checked here).
    pub fn transformed(&self, rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Panel {
        let map = |x: &Vector3<f64>| rotation * x + translation;
        Panel {
            nodes: [
                map(&self.nodes[0]),
                map(&self.nodes[1]),
                map(&self.nodes[2]),
                map(&self.nodes[3]),
            ],
            centroid: map(&self.centroid),
            normal: rotation * self.normal,
            area: self.area,
            diameter: self.diameter,
            l: rotation * self.l,
            m: rotation * self.m,
            local: self.local,
        }
    }

    /// The four nodes, in the order given.
    pub fn nodes(&self) -> &[Vector3<f64>; 4] {
        &self.nodes
    }
    /// Area-weighted centroid (the collocation point of the body solver).
    pub fn centroid(&self) -> Vector3<f64> {
        self.centroid
    }
    /// Unit normal (x2 − x0) × (x3 − x1), normalised.
    pub fn normal(&self) -> Vector3<f64> {
        self.normal
    }
    /// Area |(x2 − x0) × (x3 − x1)| / 2 (exact for planar panels; the vector area of the loop otherwise), m².
    pub fn area(&self) -> f64 {
        self.area
    }
    /// Longest diagonal or edge, m (the size used by the far-field switch).
    pub fn diameter(&self) -> f64 {
        self.diameter
    }

    /// Field point in the panel's local frame (ξ, η, z) relative to the centroid.
    #[inline]
    fn to_local(&self, p: &Vector3<f64>) -> [f64; 3] {
        let r = p - self.centroid;
        [r.dot(&self.l), r.dot(&self.m), r.dot(&self.normal)]
    }

    /// Edge sums of the projected panel at local point (x, y, z): (Σ a_k L_k, Σ ν_k L_k in local (ξ, η)).
    #[inline]
    fn edge_sums(&self, x: f64, y: f64, z: f64) -> (f64, [f64; 2]) {
        let z2 = z * z;
        let r = |k: usize| {
            let dx = x - self.local[k][0];
            let dy = y - self.local[k][1];
            (dx * dx + dy * dy + z2).sqrt()
        };
        let mut sum_a = 0.0;
        let mut sum_nu = [0.0; 2];
        let mut rk = r(0);
        for k in 0..4 {
            let k1 = (k + 1) % 4;
            let rk1 = r(k1);
            let ex = self.local[k1][0] - self.local[k][0];
            let ey = self.local[k1][1] - self.local[k][1];
            let d = (ex * ex + ey * ey).sqrt();
            if d > EDGE_COLLAPSE_REL * self.diameter {
                // Outward in-plane normal ν = t × n = (t_η, −t_ξ) for counter-clockwise nodes.
                let nu = [ey / d, -ex / d];
                let s = rk + rk1;
                // On the edge itself s − d → 0: keep the log finite (the field point sits on a panel edge).
                let den = (s - d).max(1e-14 * (s + d));
                let lk = ((s + d) / den).ln();
                let a = -((x - self.local[k][0]) * nu[0] + (y - self.local[k][1]) * nu[1]);
                sum_a += a * lk;
                sum_nu[0] += nu[0] * lk;
                sum_nu[1] += nu[1] * lk;
            }
            rk = rk1;
        }
        (sum_a, sum_nu)
    }

    /// Solid angle of the projected (planar) panel seen from local point (x, y, z).
    #[inline]
    fn projected_solid_angle(&self, x: f64, y: f64, z: f64) -> f64 {
        let v = |k: usize| Vector3::new(self.local[k][0] - x, self.local[k][1] - y, -z);
        let (a, b, c, d) = (v(0), v(1), v(2), v(3));
        solid_angle_triangle(&a, &b, &c) + solid_angle_triangle(&a, &c, &d)
    }

    /// Exact solid angle of the loop through the actual nodes, seen from `p` (positive from the +n side).
    #[inline]
    pub fn solid_angle(&self, p: &Vector3<f64>) -> f64 {
        let a = self.nodes[0] - p;
        let b = self.nodes[1] - p;
        let c = self.nodes[2] - p;
        let d = self.nodes[3] - p;
        solid_angle_triangle(&a, &b, &c) + solid_angle_triangle(&a, &c, &d)
    }

    /// Exact potential of a unit source at `p` (off the panel; on it, the principal value).
    pub fn source_potential_near(&self, p: &Vector3<f64>) -> f64 {
        let [x, y, z] = self.to_local(p);
        let (sum_a, _) = self.edge_sums(x, y, z);
        let omega = if z == 0.0 {
            0.0
        } else {
            self.projected_solid_angle(x, y, z)
        };
        -(sum_a - z * omega) / FOUR_PI
    }

    /// Exact velocity of a unit source at `p` (principal value if `p` lies exactly in the panel plane).
    pub fn source_velocity_near(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let [x, y, z] = self.to_local(p);
        let (_, nu) = self.edge_sums(x, y, z);
        let omega = if z == 0.0 {
            0.0
        } else {
            self.projected_solid_angle(x, y, z)
        };
        (self.l * nu[0] + self.m * nu[1] + self.normal * omega) / FOUR_PI
    }

    /// Exact potential of a unit doublet at `p`: Ω/(4π) of the actual node loop.
    pub fn doublet_potential_near(&self, p: &Vector3<f64>) -> f64 {
        self.solid_angle(p) / FOUR_PI
    }

    /// Exact velocity of a unit doublet at `p`: the vortex ring through the nodes with Γ = −1 along the node order.
    /// Points within 1e-9 panel sizes of an edge line get no contribution from that edge (the ring is singular
    /// there).
    pub fn doublet_velocity_near(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        for k in 0..4 {
            let a = self.nodes[k];
            let b = self.nodes[(k + 1) % 4];
            v += segment_velocity(&a, &b, p, 1e-9 * self.diameter);
        }
        // Γ = −μ = −1.
        -v / FOUR_PI
    }

    /// Point-source and point-doublet (far-field) unit influences at `p`.
    pub fn influence_far(&self, p: &Vector3<f64>) -> UnitInfluence {
        let r = p - self.centroid;
        let r2 = r.norm_squared();
        let rn = r2.sqrt();
        let r3 = r2 * rn;
        let nr = self.normal.dot(&r);
        let a4 = self.area / FOUR_PI;
        UnitInfluence {
            phi_source: -a4 / rn,
            phi_doublet: a4 * nr / r3,
            v_source: r * (a4 / r3),
            v_doublet: (self.normal / r3 - r * (3.0 * nr / (r3 * r2))) * a4,
        }
    }

    /// Exact (near-field) unit influences at `p`.
    pub fn influence_near(&self, p: &Vector3<f64>) -> UnitInfluence {
        UnitInfluence {
            phi_source: self.source_potential_near(p),
            phi_doublet: self.doublet_potential_near(p),
            v_source: self.source_velocity_near(p),
            v_doublet: self.doublet_velocity_near(p),
        }
    }

    /// Whether `p` is beyond `far_field_ratio` diameters from the centroid.
    #[inline]
    pub fn is_far(&self, p: &Vector3<f64>, far_field_ratio: f64) -> bool {
        let lim = far_field_ratio * self.diameter;
        (p - self.centroid).norm_squared() > lim * lim
    }

    /// Unit influences at `p`, far-field expansion beyond `far_field_ratio` diameters, exact formulas inside.
    pub fn influence(&self, p: &Vector3<f64>, far_field_ratio: f64) -> UnitInfluence {
        if self.is_far(p, far_field_ratio) {
            self.influence_far(p)
        } else {
            self.influence_near(p)
        }
    }

    /// Unit potentials only (source, doublet) at `p`, with the far-field switch: the cheap call for assembling
    /// Dirichlet rows.
    #[inline]
    pub fn potentials(&self, p: &Vector3<f64>, far_field_ratio: f64) -> (f64, f64) {
        if self.is_far(p, far_field_ratio) {
            let r = p - self.centroid;
            let rn = r.norm();
            let a4 = self.area / FOUR_PI;
            (-a4 / rn, a4 * self.normal.dot(&r) / (rn * rn * rn))
        } else {
            (self.source_potential_near(p), self.doublet_potential_near(p))
        }
    }

    /// Unit velocities only (source, doublet) at `p`, with the far-field switch: for Neumann rows.
    #[inline]
    pub fn velocities(&self, p: &Vector3<f64>, far_field_ratio: f64) -> (Vector3<f64>, Vector3<f64>) {
        if self.is_far(p, far_field_ratio) {
            let f = self.influence_far(p);
            (f.v_source, f.v_doublet)
        } else {
            (self.source_velocity_near(p), self.doublet_velocity_near(p))
        }
    }

    /// Limits at the panel's own centroid, approached from `side`.
    ///
    /// Doublet potential: −1/2 (inner) or +1/2 (outer). Source potential: −(1/4π) Σ a_k L_k, the same on both
    /// sides. Source velocity: in-plane part (1/4π) Σ ν_k L_k plus ±n/2. Doublet velocity: the ring's value at
    /// the centroid (continuous across a constant-strength sheet).
    pub fn self_influence(&self, side: Side) -> UnitInfluence {
        let (sum_a, nu) = self.edge_sums(0.0, 0.0, 0.0);
        let s = match side {
            Side::Outer => 1.0,
            Side::Inner => -1.0,
        };
        UnitInfluence {
            phi_source: -sum_a / FOUR_PI,
            phi_doublet: 0.5 * s,
            v_source: (self.l * nu[0] + self.m * nu[1]) / FOUR_PI + self.normal * (0.5 * s),
            v_doublet: self.doublet_velocity_near(&self.centroid),
        }
    }

    /// Influence of this panel seen as a wing **vortex ring** of unit circulation (right-handed about the normal,
    /// along the node order): the doublet influence with μ = −Γ, i.e. the negated unit-doublet potential and
    /// velocity. Returned as (potential, velocity) per unit Γ.
    pub fn vortex_ring_influence(&self, p: &Vector3<f64>, far_field_ratio: f64) -> (f64, Vector3<f64>) {
        if self.is_far(p, far_field_ratio) {
            let f = self.influence_far(p);
            (-f.phi_doublet, -f.v_doublet)
        } else {
            (-self.doublet_potential_near(p), -self.doublet_velocity_near(p))
        }
    }
}

/// Velocity (without the 1/(4π) factor, unit circulation a→b) of a straight vortex segment at `p`; zero within
/// `cutoff` of the segment's line.
#[inline]
fn segment_velocity(a: &Vector3<f64>, b: &Vector3<f64>, p: &Vector3<f64>, cutoff: f64) -> Vector3<f64> {
    let r0 = b - a;
    let l0 = r0.norm();
    if l0 <= cutoff {
        return Vector3::zeros();
    }
    let r1 = p - a;
    let r2 = p - b;
    let c = r1.cross(&r2);
    let c2 = c.norm_squared();
    if c2 <= (cutoff * l0) * (cutoff * l0) {
        return Vector3::zeros();
    }
    let (n1, n2) = (r1.norm(), r2.norm());
    c * (r0.dot(&(r1 / n1 - r2 / n2)) / c2)
}
