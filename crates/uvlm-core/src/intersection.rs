//! Interpenetration of lifting surfaces: do two lattices, as posed at a step, pass through each other?
//!
//! Why a check: a vortex lattice cannot represent two surfaces that cross. Where one wing passes through the other,
//! its collocation points lie on or next to the other's bound vortex lines and the solved circulations are not an
//! aerodynamic result, whether they look plausible or not, and nothing else in the step notices. Measured on the
//! hawkmoth pair (the Python `UVLMModel`, 8 × 16 panels, 40 steps per wingbeat, check off): tethered at a 25 deg
//! aft sweep bias, the root trailing edges 5.8 mm across the plane of symmetry, the wingbeat peaks at 1.7 weights in
//! hover and 4.7 at 3 m/s; at the 3 m/s cruise trim's larger bias single-step forces of 4e4 weights are reported
//! (`UVLMModel._wing_overlap`). The solver runs [`find_intersection`] on every pair of surfaces each step, before the
//! solve ([`crate::solver::SolverOptions::intersection_check`]).
//!
//! **The surfaces tested.** Each surface is the quadrilateral panels of its mesh nodes as posed this step (the panel
//! corners; the ring lattice lies on them), every quad split along its (i, j)–(i+1, j+1) diagonal into two flat
//! triangles, so that a warped quad is two triangles. Two surfaces meet where a triangle of one meets a triangle of
//! the other: for non-coplanar triangles the common segment (each triangle cut by the other's plane, the two cuts
//! overlapped on the planes' common line; Möller 1997, *J. Graphics Tools* 2(2):25, "A fast triangle-triangle
//! intersection test"), for coplanar ones the common polygon (one clipped by the other). The tests are closed, within
//! [`GEOMETRY_TOL`] of the pair's size, so that round-off cannot let a crossing slip through along a shared edge: in an
//! exactly mirror-symmetric pair (the solver's symmetric shortcut) every crossing point lies on an edge of both
//! lattices.
//!
//! **Touching is not intersecting.** A common piece that lies along the outer boundary of either surface (within the
//! tolerance) is a contact and is ignored: two wings hinged on one root chord, a surface whose edge rests on another,
//! two edges that cross at a point. Every other common piece means the surfaces pass through each other, or lie on
//! each other in one plane (coplanar pieces).
//!
//! **The distance reported**, the penetration depth: over the common points x of the two surfaces, the largest
//! min(dist(x, ∂A), dist(x, ∂B)), where ∂ is a surface's outer boundary (leading and trailing edge, root and tip
//! polylines through its nodes) and distances are 3-D. It says how far inside both surfaces the line along which
//! they cross reaches: zero for a contact at an edge; for two plates crossing along a line, the distance of the
//! line's deepest point from the nearer edge of either plate; for a corner of one surface poked through the other
//! (the crossing line cutting the corner off), about half the length of the cut-off corner's edges. It is sampled
//! along each common piece every [`DEPTH_SAMPLE`] of the pair's size: the distance to a polyline is 1-Lipschitz, so
//! the sampled maximum is low by at most half a sample spacing.
//!
//! **Cost.** Axis-aligned boxes, padded by the tolerance, of each surface, of each chordwise strip of panels and of
//! each panel prune the triangle pairs: wings apart cost one box test per pair, wings whose boxes overlap a few
//! strip and panel box tests, and only panels whose boxes overlap get triangle tests (`benches/kernels.rs`,
//! group `intersection_check`, times the check against a step). The depth is sampled only on common pieces that are
//! not contacts, i.e. when there is an error to report.
//!
//! Frames and units: whatever frame the nodes are given in (the solver passes G), metres.

use crate::error::{Result, UvlmError};
use crate::geometry::Vec3;

/// Tolerance of the geometric tests, as a fraction of the pair's size (the diagonal of the box around both
/// surfaces): 1e-10 m for a 0.1 m wing pair. ASSUMED: about 1e7 times the round-off of posed node coordinates (a
/// rotation and a translation of O(size) values, relative error ~1e-16), so that mirror images and shared edges,
/// equal only to round-off, count as touching, and far below any physical gap between wings.
pub const GEOMETRY_TOL: f64 = 1e-9;

/// Spacing of the penetration-depth samples along a common piece, as a fraction of the pair's size (10 µm for a
/// 50 mm wing pair). ASSUMED: the depth is reported to a few hundredths of a millimetre on insect-scale wings, well
/// below what distinguishes a grazing contact from a wing passing through its partner.
pub const DEPTH_SAMPLE: f64 = 2e-4;

/// Smallest penetration depth reported, as a fraction of the pair's size (1e-7 m for a 0.1 m wing pair). ASSUMED: a
/// common piece whose sampled depth stays below it is a contact at a corner or along a shared edge whose sections
/// carry the round-off of the posed nodes (measured: 4.0 x GEOMETRY_TOL for two coplanar wing halves sharing their
/// root chord, just above the contact tolerance), far below any depth by which wings pass through each other.
pub const REPORT_DEPTH: f64 = 1e-6;

/// Most depth samples along one common segment. ASSUMED: bounds the cost of the error path on a coarse mesh over a
/// small pair (a common segment is at most a panel diagonal long, and 256 samples of a 5 mm diagonal are 20 µm apart).
const MAX_SEGMENT_SAMPLES: usize = 256;

/// Most depth samples per side of a triangle of a coplanar common polygon (45 points per triangle). ASSUMED: coplanar
/// overlaps are rare and coarse sampling still reports their depth to a tenth of a panel.
const MAX_POLYGON_SAMPLES: usize = 8;

/// What the solver does when two lifting surfaces intersect at a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IntersectionCheck {
    /// Refuse the step with [`UvlmError::Intersection`] naming the surfaces, the step and the depth (the default).
    #[default]
    Error,
    /// No check: the step is solved whatever the surfaces' placement (studies of the check itself, or surfaces
    /// known to be apart; interpenetrating lattices then return meaningless loads).
    Off,
}

/// A surface's mesh nodes as posed at one step, in the node order of [`crate::lattice::SurfaceMesh`]:
/// (n_chord + 1) × (n_span + 1), node (i, j) at `i * (n_span + 1) + j`.
#[derive(Debug, Clone, Copy)]
pub struct PosedLattice<'a> {
    nodes: &'a [Vec3],
    n_chord: usize,
    n_span: usize,
}

impl<'a> PosedLattice<'a> {
    /// Check the counts (≥ 1 panel each way, `nodes.len() == (n_chord + 1)(n_span + 1)`) and that every coordinate
    /// is finite.
    pub fn new(nodes: &'a [Vec3], n_chord: usize, n_span: usize) -> Result<Self> {
        let expected = (n_chord + 1) * (n_span + 1);
        if n_chord == 0 || n_span == 0 || nodes.len() != expected {
            return Err(UvlmError::input(
                "posed lattice nodes",
                format!("{} nodes for {n_chord} × {n_span} panels", nodes.len()),
                "at least 1 × 1 panels and (n_chord+1)×(n_span+1) nodes",
            ));
        }
        if let Some(k) = nodes.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(UvlmError::input(
                format!("posed lattice nodes[{k}]"),
                format!("{:?}", nodes[k].as_slice()),
                "finite coordinates",
            ));
        }
        Ok(Self { nodes, n_chord, n_span })
    }

    fn node(&self, i: usize, j: usize) -> Vec3 {
        self.nodes[i * (self.n_span + 1) + j]
    }
}

/// Where and how deep two surfaces intersect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intersection {
    /// Penetration depth (m): see the module documentation. > 0.
    pub depth_m: f64,
    /// The deepest sampled common point, in the nodes' frame (m).
    pub point: Vec3,
    /// Panel (i, j) of the first surface that holds the deepest point.
    pub panel_first: (usize, usize),
    /// Panel (i, j) of the second surface that holds the deepest point.
    pub panel_second: (usize, usize),
    /// Whether the deepest point belongs to a coplanar overlap (the surfaces lie on each other) rather than to a
    /// crossing.
    pub coplanar: bool,
}

/// Axis-aligned box.
#[derive(Debug, Clone, Copy)]
struct Aabb {
    lo: Vec3,
    hi: Vec3,
}

impl Aabb {
    fn empty() -> Self {
        Self {
            lo: Vec3::repeat(f64::INFINITY),
            hi: Vec3::repeat(f64::NEG_INFINITY),
        }
    }
    fn add(&mut self, p: &Vec3) {
        self.lo = self.lo.inf(p);
        self.hi = self.hi.sup(p);
    }
    fn join(&mut self, b: &Aabb) {
        self.lo = self.lo.inf(&b.lo);
        self.hi = self.hi.sup(&b.hi);
    }
    /// Whether the boxes overlap or come within `pad` of each other.
    fn meets(&self, b: &Aabb, pad: f64) -> bool {
        (0..3).all(|k| self.lo[k] <= b.hi[k] + pad && b.lo[k] <= self.hi[k] + pad)
    }
}

/// A flat triangle with its unit normal (`None` for a degenerate one, which has no interior and whose edges belong
/// to its panel's other triangle).
#[derive(Debug, Clone, Copy)]
struct Tri {
    v: [Vec3; 3],
    n: Option<Vec3>,
}

impl Tri {
    fn new(a: Vec3, b: Vec3, c: Vec3, tol: f64) -> Self {
        let nv = (b - a).cross(&(c - a));
        let len = nv.norm();
        // Twice the area against the squared tolerance: a sliver thinner than the tolerance has no interior.
        let n = (len > tol * (b - a).norm().max((c - a).norm()) && len > 0.0).then(|| nv / len);
        Self { v: [a, b, c], n }
    }
}

/// A surface prepared for the pair tests: triangles (two per panel, index 2·p + t), boxes and outer boundary.
struct Prepared {
    n_span: usize,
    tris: Vec<Tri>,
    panel_box: Vec<Aabb>,
    /// Box of chordwise strip j (panels (0..n_chord, j)).
    strip_box: Vec<Aabb>,
    /// Outer boundary segments: leading edge, trailing edge, root and tip.
    boundary: Vec<(Vec3, Vec3)>,
}

impl Prepared {
    fn new(s: &PosedLattice, tol: f64) -> Self {
        let (nc, ns) = (s.n_chord, s.n_span);
        let mut tris = Vec::with_capacity(2 * nc * ns);
        let mut panel_box = Vec::with_capacity(nc * ns);
        let mut strip_box = vec![Aabb::empty(); ns];
        for i in 0..nc {
            for (j, strip) in strip_box.iter_mut().enumerate() {
                let (p00, p01, p11, p10) = (s.node(i, j), s.node(i, j + 1), s.node(i + 1, j + 1), s.node(i + 1, j));
                tris.push(Tri::new(p00, p01, p11, tol));
                tris.push(Tri::new(p00, p11, p10, tol));
                let mut b = Aabb::empty();
                for p in [p00, p01, p11, p10] {
                    b.add(&p);
                }
                strip.join(&b);
                panel_box.push(b);
            }
        }
        let mut boundary = Vec::with_capacity(2 * (nc + ns));
        for j in 0..ns {
            boundary.push((s.node(0, j), s.node(0, j + 1)));
            boundary.push((s.node(nc, j), s.node(nc, j + 1)));
        }
        for i in 0..nc {
            boundary.push((s.node(i, 0), s.node(i + 1, 0)));
            boundary.push((s.node(i, ns), s.node(i + 1, ns)));
        }
        Self {
            n_span: ns,
            tris,
            panel_box,
            strip_box,
            boundary,
        }
    }

    /// Distance from `x` to the outer boundary.
    fn boundary_distance(&self, x: &Vec3) -> f64 {
        self.boundary
            .iter()
            .map(|(p, q)| point_segment_distance(x, p, q))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether every point lies within `tol` of one and the same boundary segment.
    fn holds_on_boundary(&self, pts: &[Vec3], tol: f64) -> bool {
        self.boundary
            .iter()
            .any(|(p, q)| pts.iter().all(|x| point_segment_distance(x, p, q) <= tol))
    }
}

fn point_segment_distance(x: &Vec3, p: &Vec3, q: &Vec3) -> f64 {
    let d = q - p;
    let dd = d.norm_squared();
    let t = if dd > 0.0 {
        ((x - p).dot(&d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (x - (p + t * d)).norm()
}

/// The common part of two triangles: a segment (non-coplanar triangles; its ends may coincide) or a convex polygon
/// (coplanar triangles).
#[derive(Debug, Clone)]
enum Piece {
    Segment(Vec3, Vec3),
    Polygon(Vec<Vec3>),
}

impl Piece {
    fn points(&self) -> Vec<Vec3> {
        match self {
            Piece::Segment(p, q) => vec![*p, *q],
            Piece::Polygon(v) => v.clone(),
        }
    }

    /// Depth samples (see [`DEPTH_SAMPLE`]); `h` is the sample spacing (m).
    fn samples(&self, h: f64) -> Vec<Vec3> {
        let count = |len: f64, cap: usize| ((len / h).ceil() as usize).clamp(1, cap);
        match self {
            Piece::Segment(p, q) => {
                let n = count((q - p).norm(), MAX_SEGMENT_SAMPLES);
                (0..=n).map(|k| p + (k as f64 / n as f64) * (q - p)).collect()
            }
            Piece::Polygon(v) if v.len() < 3 => v.clone(),
            Piece::Polygon(v) => {
                let mut out = Vec::new();
                for k in 1..v.len() - 1 {
                    let (a, b, c) = (v[0], v[k], v[k + 1]);
                    let longest = (b - a).norm().max((c - a).norm()).max((c - b).norm());
                    let m = count(longest, MAX_POLYGON_SAMPLES);
                    for i in 0..=m {
                        for j in 0..=m - i {
                            let (s, t) = (i as f64 / m as f64, j as f64 / m as f64);
                            out.push(a + s * (b - a) + t * (c - a));
                        }
                    }
                }
                out
            }
        }
    }
}

/// All of d strictly of one sign (the triangle lies on one side of the other's plane).
fn one_side(d: &[f64; 3]) -> bool {
    d.iter().all(|&x| x > 0.0) || d.iter().all(|&x| x < 0.0)
}

/// The section of triangle `v` by a plane, given the vertices' signed distances `d` (snapped: 0 within the
/// tolerance): the two farthest apart of its vertices on the plane and its edges' crossings.
fn plane_section(v: &[Vec3; 3], d: &[f64; 3]) -> Option<(Vec3, Vec3)> {
    let mut pts: Vec<Vec3> = Vec::with_capacity(3);
    for k in 0..3 {
        let l = (k + 1) % 3;
        if d[k] == 0.0 {
            pts.push(v[k]);
        }
        if d[k] * d[l] < 0.0 {
            pts.push(v[k] + (d[k] / (d[k] - d[l])) * (v[l] - v[k]));
        }
    }
    let first = *pts.first()?;
    let mut best = (first, first, 0.0);
    for a in 0..pts.len() {
        for b in a + 1..pts.len() {
            let dist = (pts[b] - pts[a]).norm_squared();
            if dist > best.2 {
                best = (pts[a], pts[b], dist);
            }
        }
    }
    Some((best.0, best.1))
}

/// The point of segment (p, q) whose projection on the unit direction `u` is `s` (clamped to the segment).
fn at_projection(p: &Vec3, q: &Vec3, u: &Vec3, s: f64) -> Vec3 {
    let span = u.dot(&(q - p));
    if span.abs() > 0.0 {
        p + ((s - u.dot(p)) / span).clamp(0.0, 1.0) * (q - p)
    } else {
        *p
    }
}

/// The common part of two triangles, closed within `tol` (m), if any.
fn triangle_pair(a: &Tri, b: &Tri, tol: f64) -> Option<Piece> {
    let (na, nb) = (a.n?, b.n?);
    let snap = |x: f64| if x.abs() <= tol { 0.0 } else { x };
    let da = a.v.map(|p| snap(nb.dot(&(p - b.v[0]))));
    if one_side(&da) {
        return None;
    }
    let db = b.v.map(|p| snap(na.dot(&(p - a.v[0]))));
    if one_side(&db) {
        return None;
    }
    if da.iter().all(|&x| x == 0.0) || db.iter().all(|&x| x == 0.0) {
        return coplanar_overlap(a, &nb, b, tol).map(Piece::Polygon);
    }
    let (pa, qa) = plane_section(&a.v, &da)?;
    let (pb, qb) = plane_section(&b.v, &db)?;
    // Both sections lie on the planes' common line (to the tolerance): overlap them along it. For nearly parallel
    // planes that line is ill-conditioned, and the longer section gives its direction instead.
    let cross = na.cross(&nb);
    let u = if cross.norm() > 1e-6 {
        cross.normalize()
    } else {
        let (ea, eb) = (qa - pa, qb - pb);
        let e = if ea.norm() >= eb.norm() { ea } else { eb };
        if e.norm() == 0.0 {
            return ((pa - pb).norm() <= tol).then_some(Piece::Segment(pa, pa));
        }
        e.normalize()
    };
    let interval = |p: &Vec3, q: &Vec3| {
        let (s, t) = (u.dot(p), u.dot(q));
        (s.min(t), s.max(t))
    };
    let ((a0, a1), (b0, b1)) = (interval(&pa, &qa), interval(&pb, &qb));
    let (lo, hi) = (a0.max(b0), a1.min(b1));
    if lo > hi + tol {
        return None;
    }
    let hi = hi.max(lo);
    // The points of the two sections at the same place on the line agree to the tolerance; take their mean so that
    // the piece does not depend on which surface is called first.
    let end = |s: f64| 0.5 * (at_projection(&pa, &qa, &u, s) + at_projection(&pb, &qb, &u, s));
    Some(Piece::Segment(end(lo), end(hi)))
}

/// Triangle `a` clipped by triangle `b` (normal `nb`) when the two are coplanar: the common convex polygon, closed
/// within `tol` (Sutherland–Hodgman against b's three edges).
fn coplanar_overlap(a: &Tri, nb: &Vec3, b: &Tri, tol: f64) -> Option<Vec<Vec3>> {
    let mut poly: Vec<Vec3> = a.v.to_vec();
    for k in 0..3 {
        let (e0, e1) = (b.v[k], b.v[(k + 1) % 3]);
        // nb × edge points into b for b's vertices ordered about nb.
        let m = nb.cross(&(e1 - e0));
        let mn = m.norm();
        if mn == 0.0 {
            continue;
        }
        let m = m / mn;
        let side = |p: &Vec3| m.dot(&(p - e0)) + tol;
        let mut out = Vec::with_capacity(poly.len() + 1);
        for idx in 0..poly.len() {
            let (p, q) = (poly[idx], poly[(idx + 1) % poly.len()]);
            let (sp, sq) = (side(&p), side(&q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                out.push(p + (sp / (sp - sq)) * (q - p));
            }
        }
        poly = out;
        if poly.is_empty() {
            return None;
        }
    }
    Some(poly)
}

/// Whether and where two posed surfaces intersect (see the module documentation): `None` when they are apart or
/// only touch along an edge, otherwise the deepest common point and the penetration depth.
pub fn find_intersection(first: &PosedLattice, second: &PosedLattice) -> Option<Intersection> {
    let bbox = |s: &PosedLattice| {
        let mut b = Aabb::empty();
        s.nodes.iter().for_each(|p| b.add(p));
        b
    };
    let (box_a, box_b) = (bbox(first), bbox(second));
    let mut both = box_a;
    both.join(&box_b);
    let size = (both.hi - both.lo).norm();
    let tol = GEOMETRY_TOL * size;
    if !box_a.meets(&box_b, tol) {
        return None;
    }
    let (a, b) = (Prepared::new(first, tol), Prepared::new(second, tol));
    // Common pieces that are not contacts: (piece, panel of a, panel of b).
    let mut pieces: Vec<(Piece, usize, usize)> = Vec::new();
    // A contact's points lie on the boundary to the tolerance of the sections and of their mean (a few `tol`).
    let contact_tol = 4.0 * tol;
    for (ja, sa) in a.strip_box.iter().enumerate() {
        if !sa.meets(&box_b, tol) {
            continue;
        }
        for (jb, sb) in b.strip_box.iter().enumerate() {
            if !sa.meets(sb, tol) {
                continue;
            }
            for pa in (ja..a.panel_box.len()).step_by(a.n_span) {
                if !a.panel_box[pa].meets(sb, tol) {
                    continue;
                }
                for pb in (jb..b.panel_box.len()).step_by(b.n_span) {
                    if !a.panel_box[pa].meets(&b.panel_box[pb], tol) {
                        continue;
                    }
                    for ta in &a.tris[2 * pa..2 * pa + 2] {
                        for tb in &b.tris[2 * pb..2 * pb + 2] {
                            let Some(piece) = triangle_pair(ta, tb, tol) else {
                                continue;
                            };
                            let pts = piece.points();
                            if a.holds_on_boundary(&pts, contact_tol) || b.holds_on_boundary(&pts, contact_tol) {
                                continue;
                            }
                            pieces.push((piece, pa, pb));
                        }
                    }
                }
            }
        }
    }
    let h = DEPTH_SAMPLE * size;
    let mut best: Option<Intersection> = None;
    for (piece, pa, pb) in &pieces {
        for x in piece.samples(h) {
            let depth = a.boundary_distance(&x).min(b.boundary_distance(&x));
            if best.is_none_or(|b| depth > b.depth_m) {
                best = Some(Intersection {
                    depth_m: depth,
                    point: x,
                    panel_first: (pa / a.n_span, pa % a.n_span),
                    panel_second: (pb / b.n_span, pb % b.n_span),
                    coplanar: matches!(piece, Piece::Polygon(_)),
                });
            }
        }
    }
    // A piece that is not a contact reaches past the tolerance somewhere; one whose sampled depth is still within
    // REPORT_DEPTH is a contact at a corner that the boundary test could not see (points on two boundary segments).
    best.filter(|i| i.depth_m > contact_tol.max(REPORT_DEPTH * size))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat n_chord × n_span grid spanned by `u` (chordwise, i) and `v` (spanwise, j) from `o`.
    fn grid(o: Vec3, u: Vec3, v: Vec3, nc: usize, ns: usize) -> Vec<Vec3> {
        let mut out = Vec::new();
        for i in 0..=nc {
            for j in 0..=ns {
                out.push(o + (i as f64 / nc as f64) * u + (j as f64 / ns as f64) * v);
            }
        }
        out
    }

    #[test]
    fn triangles_crossing_give_their_common_segment() {
        let tol = 1e-12;
        let a = Tri::new(
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            tol,
        );
        let b = Tri::new(
            Vec3::new(0.5, -1.0, -1.0),
            Vec3::new(0.5, 3.0, -1.0),
            Vec3::new(0.5, 0.5, 1.0),
            tol,
        );
        let Some(Piece::Segment(p, q)) = triangle_pair(&a, &b, tol) else {
            panic!("the triangles cross");
        };
        // The plane x = 0.5 cuts a along y in [0, 1.5]; b meets z = 0 along y in [-0.25, 1.75]: in common [0, 1.5].
        let (lo, hi) = (p.y.min(q.y), p.y.max(q.y));
        assert!((lo - 0.0).abs() < 1e-12 && (hi - 1.5).abs() < 1e-12, "{p} {q}");
        assert!(p.z.abs() < 1e-12 && (p.x - 0.5).abs() < 1e-12);
        // Moved apart along x: nothing in common.
        let c = Tri::new(
            b.v[0] + Vec3::new(5.0, 0.0, 0.0),
            b.v[1] + Vec3::new(5.0, 0.0, 0.0),
            b.v[2],
            tol,
        );
        assert!(triangle_pair(&a, &c, tol).is_none());
    }

    #[test]
    fn coplanar_triangles_give_their_common_polygon_and_an_edge_contact_is_ignored() {
        let ex = Vec3::new(1.0, 0.0, 0.0);
        let ey = Vec3::new(0.0, 1.0, 0.0);
        let a = grid(Vec3::zeros(), ex, ey, 2, 2);
        // Shifted by half a plate in x: overlapping in one plane.
        let b = grid(Vec3::new(0.5, 0.0, 0.0), ex, ey, 2, 2);
        let la = PosedLattice::new(&a, 2, 2).unwrap();
        let lb = PosedLattice::new(&b, 2, 2).unwrap();
        let hit = find_intersection(&la, &lb).expect("coplanar overlap");
        assert!(hit.coplanar);
        // The overlap is [0.5, 1] × [0, 1]; its centre (0.75, 0.5) is 0.25 from both plates' edges.
        assert!((hit.depth_m - 0.25).abs() < 1e-3, "{hit:?}");
        // Shifted by a whole plate: the two share the edge x = 1 only.
        let c = grid(Vec3::new(1.0, 0.0, 0.0), ex, ey, 2, 2);
        let lc = PosedLattice::new(&c, 2, 2).unwrap();
        assert_eq!(find_intersection(&la, &lc), None);
    }

    #[test]
    fn bad_lattices_are_input_errors() {
        let a = grid(Vec3::zeros(), Vec3::x(), Vec3::y(), 2, 2);
        assert!(matches!(
            PosedLattice::new(&a, 2, 3),
            Err(UvlmError::InvalidInput { .. })
        ));
        let mut nan = a.clone();
        nan[4].z = f64::NAN;
        assert!(matches!(
            PosedLattice::new(&nan, 2, 2),
            Err(UvlmError::InvalidInput { .. })
        ));
    }
}
