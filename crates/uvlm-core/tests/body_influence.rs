//! Panel influence routines: solid-angle identities of a closed body, consistency of velocities with potential
//! gradients, on-panel limits, near/far-field agreement, the vortex-ring equivalence, and mesh error checks.

use nalgebra::Vector3;
use uvlm_core::body::{influence_at_points, InfluenceOptions};
use uvlm_core::body_mesh::BodyMesh;
use uvlm_core::panel_influence::{Panel, Side, DEFAULT_FAR_FIELD_RATIO};
use uvlm_core::ErrorKind;

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

fn square() -> Panel {
    Panel::new([v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(1.0, 1.0, 0.0), v(0.0, 1.0, 0.0)]).unwrap()
}

fn triangle() -> Panel {
    Panel::new([v(0.0, 0.0, 0.0), v(1.0, 0.2, 0.0), v(0.3, 0.9, 0.1), v(0.3, 0.9, 0.1)]).unwrap()
}

/// A skewed, slightly non-planar quad.
fn skew_quad() -> Panel {
    Panel::new([
        v(0.0, 0.0, 0.0),
        v(1.2, 0.1, 0.05),
        v(1.0, 0.8, -0.03),
        v(-0.1, 0.7, 0.02),
    ])
    .unwrap()
}

const EXACT: InfluenceOptions = InfluenceOptions {
    far_field_ratio: f64::INFINITY,
};

fn sum_doublet(mesh: &BodyMesh, p: Vector3<f64>, opts: &InfluenceOptions) -> f64 {
    let inf = influence_at_points(mesh.panels_b(), &[p], opts).unwrap();
    inf.phi_doublet.iter().sum()
}

#[test]
fn closed_body_doublet_sums_are_minus_one_inside_and_zero_outside() {
    let bodies = [
        ("sphere", BodyMesh::sphere(1.0, 8, 12).unwrap(), 1.0),
        (
            "hawkmoth",
            BodyMesh::hawkmoth_body(0.045, 0.010, 12, 12).unwrap(),
            0.005,
        ),
    ];
    for (name, mesh, r) in bodies.iter() {
        // r = the largest radius, at x = 0 for both bodies (the hawkmoth body reaches x = −6.5 r).
        let inside = [
            v(0.0, 0.0, 0.0),
            v(0.2 * r, 0.3 * r, -0.25 * r),
            v(-0.1 * r, -0.4 * r, 0.1 * r),
        ];
        let outside = [
            v(8.0 * r, 0.5 * r, 0.0),
            v(0.0, 1.3 * r, 0.2 * r),
            v(-20.0 * r, 5.0 * r, 7.0 * r),
        ];
        for p in inside {
            let s = sum_doublet(mesh, p, &EXACT);
            assert!((s + 1.0).abs() < 1e-12, "{name}: interior sum {s} at {p:?}");
            let s = sum_doublet(mesh, p, &InfluenceOptions::default());
            assert!(
                (s + 1.0).abs() < 1e-3,
                "{name}: interior sum with far field {s} at {p:?}"
            );
        }
        for p in outside {
            let s = sum_doublet(mesh, p, &EXACT);
            assert!(s.abs() < 1e-12, "{name}: exterior sum {s} at {p:?}");
            let s = sum_doublet(mesh, p, &InfluenceOptions::default());
            assert!(s.abs() < 1e-3, "{name}: exterior sum with far field {s} at {p:?}");
        }
    }
}

#[test]
fn uniform_source_on_sphere_matches_the_continuous_sheet() {
    // A unit source sheet on a sphere of radius R: φ = −R inside, φ = −R²/r outside; the velocity is zero inside
    // and R²/r² radially outside. Tolerance 2 %: the panelled sphere (12 × 24) has 1.1 % less area.
    let mesh = BodyMesh::sphere(1.0, 12, 24).unwrap();
    let pts = [v(0.1, 0.2, -0.1), v(2.0, 1.0, 0.5)];
    let inf = influence_at_points(mesh.panels_b(), &pts, &EXACT).unwrap();
    let n = mesh.n_panels();
    let phi_in: f64 = inf.phi_source[..n].iter().sum();
    let phi_out: f64 = inf.phi_source[n..].iter().sum();
    let v_in: Vector3<f64> = inf.v_source[..n].iter().sum();
    let v_out: Vector3<f64> = inf.v_source[n..].iter().sum();
    let r_out = pts[1].norm();
    assert!((phi_in + 1.0).abs() < 0.02, "inside potential {phi_in}");
    assert!(
        (phi_out + 1.0 / r_out).abs() < 0.02 / r_out,
        "outside potential {phi_out}"
    );
    assert!(v_in.norm() < 0.02, "inside velocity {v_in:?}");
    let v_exact = pts[1] / r_out.powi(3);
    assert!(
        (v_out - v_exact).norm() < 0.02 * v_exact.norm(),
        "outside velocity {v_out:?} vs {v_exact:?}"
    );
}

#[test]
fn velocities_are_the_gradients_of_the_potentials() {
    // Central differences of the exact potentials against the exact velocities, near the panel (the doublet
    // velocity comes from the vortex ring with Γ = −μ, so this also checks the ring's sign).
    let h = 1e-5;
    for panel in [square(), triangle(), skew_quad()] {
        let c = panel.centroid();
        let pts = [
            c + v(0.1, 0.2, 0.3),
            c + v(-0.7, 0.4, -0.2),
            c + v(1.5, -1.0, 0.8),
            c + v(0.2, 0.1, -0.05),
        ];
        for p in pts {
            let f = panel.influence_near(&p);
            let mut gs = Vector3::zeros();
            let mut gd = Vector3::zeros();
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = h;
                gs[k] = (panel.source_potential_near(&(p + e)) - panel.source_potential_near(&(p - e))) / (2.0 * h);
                gd[k] = (panel.doublet_potential_near(&(p + e)) - panel.doublet_potential_near(&(p - e))) / (2.0 * h);
            }
            assert!(
                (gs - f.v_source).norm() < 1e-7 * (1.0 + gs.norm()),
                "source {gs:?} vs {:?}",
                f.v_source
            );
            assert!(
                (gd - f.v_doublet).norm() < 1e-6 * (1.0 + gd.norm()),
                "doublet {gd:?} vs {:?}",
                f.v_doublet
            );
        }
    }
}

#[test]
fn on_panel_limits_match_points_just_off_the_panel() {
    for panel in [square(), triangle()] {
        let c = panel.centroid();
        let n = panel.normal();
        let eps = 1e-9;
        let inner = panel.self_influence(Side::Inner);
        let outer = panel.self_influence(Side::Outer);
        assert_eq!(inner.phi_doublet, -0.5);
        assert_eq!(outer.phi_doublet, 0.5);
        let below = panel.influence_near(&(c - n * eps));
        let above = panel.influence_near(&(c + n * eps));
        assert!((below.phi_doublet - inner.phi_doublet).abs() < 1e-7);
        assert!((above.phi_doublet - outer.phi_doublet).abs() < 1e-7);
        assert!((below.phi_source - inner.phi_source).abs() < 1e-7);
        assert!((above.v_source - outer.v_source).norm() < 1e-6);
        assert!((below.v_source - inner.v_source).norm() < 1e-6);
        assert!((above.v_doublet - outer.v_doublet).norm() < 1e-6);
        assert!((n.dot(&outer.v_source) - 0.5).abs() < 1e-12);
    }
    // Unit square, source potential at its centre: −(1/4π) · 4 ln(1 + √2) (closed form of ∫ dS/r).
    let s = square().self_influence(Side::Inner).phi_source;
    let exact = -4.0 * (1.0 + 2f64.sqrt()).ln() / (4.0 * std::f64::consts::PI);
    assert!((s - exact).abs() < 1e-14, "{s} vs {exact}");
}

/// Largest relative far-field error over directions at distance `ratio` diameters.
fn far_errors(panel: &Panel, ratio: f64) -> [f64; 4] {
    let c = panel.centroid();
    let mut e = [0.0f64; 4];
    let dirs = [
        v(0.0, 0.0, 1.0),
        v(1.0, 0.0, 0.0),
        v(0.6, 0.64, 0.48),
        v(-0.3, 0.5, -0.81),
        v(0.7, -0.7, 0.1),
    ];
    for d in dirs {
        let p = c + d.normalize() * (ratio * panel.diameter());
        let near = panel.influence_near(&p);
        let far = panel.influence_far(&p);
        // Doublet potential vanishes in-plane: scale its error by the on-axis magnitude at that distance.
        let scale_pd = panel.area() / (4.0 * std::f64::consts::PI * (p - c).norm_squared());
        let scale_vd = 2.0 * scale_pd / (p - c).norm();
        e[0] = e[0].max(((near.phi_source - far.phi_source) / near.phi_source).abs());
        e[1] = e[1].max((near.phi_doublet - far.phi_doublet).abs() / scale_pd);
        e[2] = e[2].max((near.v_source - far.v_source).norm() / near.v_source.norm());
        e[3] = e[3].max((near.v_doublet - far.v_doublet).norm() / scale_vd);
    }
    e
}

#[test]
fn far_field_expansion_agrees_with_near_field_at_distance() {
    // Measured (this test prints the table): planar panels fall as (D/R)², e.g. at R/D = 10 the square has
    // phi_s 4.2e-4, phi_d 1.3e-3, v_s 1.3e-3, v_d 2.5e-3. The strongly twisted quad (non-planarity 5 % of its size)
    // keeps an O(D/R) doublet term (its centroid is not the loop's dipole centre).
    assert_eq!(DEFAULT_FAR_FIELD_RATIO, 10.0);
    for (name, panel, planar) in [
        ("square", square(), true),
        ("triangle", triangle(), true),
        ("skew quad", skew_quad(), false),
    ] {
        let mut prev: Option<[f64; 4]> = None;
        for ratio in [2.0, 5.0, 10.0, 20.0, 40.0] {
            let e = far_errors(&panel, ratio);
            println!(
                "{name}: R/D = {ratio:4}: rel. errors phi_s {:.2e} phi_d {:.2e} v_s {:.2e} v_d {:.2e}",
                e[0], e[1], e[2], e[3]
            );
            if ratio == DEFAULT_FAR_FIELD_RATIO {
                assert!(e[0] < 5e-4 && e[2] < 1.5e-3, "{name}: source far field {e:?}");
                assert!(e[1] < 2.5e-3 && e[3] < 4e-3, "{name}: doublet far field {e:?}");
            }
            if let Some(p) = prev {
                let order_factor = if planar { 3.5 } else { 1.8 };
                assert!(
                    e.iter().zip(p.iter()).all(|(a, b)| a * order_factor < *b),
                    "{name}: decay {p:?} -> {e:?}"
                );
            }
            prev = Some(e);
        }
    }
}

#[test]
fn vortex_ring_is_the_negated_unit_doublet() {
    let panel = skew_quad();
    let p = v(0.3, 0.4, 0.5);
    let (phi, vel) = panel.vortex_ring_influence(&p, f64::INFINITY);
    let f = panel.influence_near(&p);
    assert_eq!(phi, -f.phi_doublet);
    assert_eq!(vel, -f.v_doublet);
    // A ring counter-clockwise about +z drives the flow through its middle along +z (right-hand rule).
    let (_, vel) = square().vortex_ring_influence(&v(0.5, 0.5, 0.1), f64::INFINITY);
    assert!(vel.z > 0.0, "{vel:?}");
}

fn sphere_arrays() -> (Vec<Vector3<f64>>, Vec<[usize; 4]>) {
    let m = BodyMesh::sphere(1.0, 6, 8).unwrap();
    (m.nodes_b().to_vec(), m.quads().to_vec())
}

#[test]
fn general_quad_mesh_round_trips_and_welds_duplicated_nodes() {
    let (nodes, quads) = sphere_arrays();
    let m = BodyMesh::from_quads(&nodes, &quads).unwrap();
    assert_eq!(m.n_panels(), 48);
    // Duplicate every node per panel (a "soup" of quads): welding must restore the closed mesh.
    let mut soup = Vec::new();
    let mut q2 = Vec::new();
    for q in &quads {
        let base = soup.len();
        for &k in q {
            soup.push(nodes[k]);
        }
        q2.push([base, base + 1, base + 2, base + 3]);
    }
    let m2 = BodyMesh::from_quads(&soup, &q2).unwrap();
    assert_eq!(m2.nodes_b().len(), m.nodes_b().len());
    assert!((m2.volume() - m.volume()).abs() < 1e-14);
}

#[test]
fn bad_meshes_are_errors_not_panics() {
    let (nodes, quads) = sphere_arrays();

    let open = &quads[1..];
    let e = BodyMesh::from_quads(&nodes, open).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Geometry);
    assert!(e.to_string().contains("open mesh"), "{e}");

    let mut flipped = quads.clone();
    flipped[20].reverse();
    let e = BodyMesh::from_quads(&nodes, &flipped).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Geometry);
    assert!(e.to_string().contains("inconsistently oriented"), "{e}");

    let all_flipped: Vec<[usize; 4]> = quads.iter().map(|q| [q[3], q[2], q[1], q[0]]).collect();
    let e = BodyMesh::from_quads(&nodes, &all_flipped).unwrap_err();
    assert!(e.to_string().contains("point into the body"), "{e}");

    let mut nan = nodes.clone();
    nan[5].y = f64::NAN;
    let e = BodyMesh::from_quads(&nan, &quads).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Input);
    assert!(e.to_string().contains("node 5"), "{e}");

    // Collapse one panel: move a node onto its neighbour along the ring (two panels lose their area).
    // Collapse one panel onto a segment: nodes 2, 3 onto nodes 1, 0 (after welding it has two distinct nodes).
    let mut zero = nodes.clone();
    let q = quads[20];
    zero[q[2]] = zero[q[1]];
    zero[q[3]] = zero[q[0]];
    let e = BodyMesh::from_quads(&zero, &quads).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Geometry);
    assert!(
        e.to_string().contains("zero area") || e.to_string().contains("do not form"),
        "{e}"
    );

    let e = Panel::new([v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(2.0, 0.0, 0.0), v(3.0, 0.0, 0.0)]).unwrap_err();
    assert!(e.to_string().contains("zero area"), "{e}");

    let mut out_of_range = quads.clone();
    out_of_range[0][2] = nodes.len();
    assert_eq!(
        BodyMesh::from_quads(&nodes, &out_of_range).unwrap_err().kind(),
        ErrorKind::Input
    );

    assert!(BodyMesh::from_profile(&[0.0, 1.0, 2.0], &[0.1, 0.5, 0.0], 8).is_err());
    assert!(BodyMesh::from_profile(&[0.0, 1.0, 1.0, 2.0], &[0.0, 0.5, 0.5, 0.0], 8).is_err());
}

#[test]
fn built_bodies_have_the_right_volume() {
    // Inscribed polyhedra converge to the exact volume from below at O(h²).
    let s = BodyMesh::sphere(1.0, 16, 32).unwrap();
    let v_exact = 4.0 / 3.0 * std::f64::consts::PI;
    assert!(s.volume() < v_exact && s.volume() > 0.98 * v_exact, "{}", s.volume());
    let e = BodyMesh::prolate_spheroid(2.0, 0.5, 16, 24).unwrap();
    let ve = 4.0 / 3.0 * std::f64::consts::PI * 2.0 * 0.25;
    assert!((e.volume() / ve - 1.0).abs() < 0.03, "{}", e.volume());
    let h = BodyMesh::hawkmoth_body(0.045, 0.010, 16, 16).unwrap();
    // Two half-ellipsoids of revolution: (2/3)π r² (front + rear) = (2/3)π (0.005)² 0.045.
    let vh = 2.0 / 3.0 * std::f64::consts::PI * 0.005f64.powi(2) * 0.045;
    assert!((h.volume() / vh - 1.0).abs() < 0.04, "{} vs {vh}", h.volume());
    assert_eq!(h.n_panels(), 256);
}
