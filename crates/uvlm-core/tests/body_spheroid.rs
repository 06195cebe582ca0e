//! Prolate spheroid added mass (axial and lateral) against Lamb's closed forms, and a hawkmoth-like body smoke
//! test (finite loads, zero side force and roll/yaw moment in a symmetric stream).
//!
//! Lamb, *Hydrodynamics* (6th ed., 1932) §373: for a prolate spheroid of semi-axes a > b = c and eccentricity
//! e = sqrt(1 − b²/a²),
//!   α0 = 2 (1 − e²)/e³ · (½ ln((1 + e)/(1 − e)) − e),   β0 = 1/e² − (1 − e²)/(2 e³) · ln((1 + e)/(1 − e)),
//!   k1 = α0 / (2 − α0) (axial),   k2 = β0 / (2 − β0) (lateral),   added mass = k ρ V, V = 4/3 π a b².

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;
use uvlm_core::body::{BodyExtra, BodySolver, Flow, InfluenceOptions, RigidMotion};
use uvlm_core::body_mesh::BodyMesh;

const RHO: f64 = 1.225;

fn lamb_k(a: f64, b: f64) -> (f64, f64) {
    let e = (1.0 - (b / a).powi(2)).sqrt();
    let l = ((1.0 + e) / (1.0 - e)).ln();
    let alpha0 = 2.0 * (1.0 - e * e) / e.powi(3) * (0.5 * l - e);
    let beta0 = 1.0 / (e * e) - (1.0 - e * e) / (2.0 * e.powi(3)) * l;
    (alpha0 / (2.0 - alpha0), beta0 / (2.0 - beta0))
}

/// Added mass along `dir` from a uniform acceleration from rest (force at the fourth step, BDF2 in time, exact for
/// a velocity linear in time).
fn added_mass(mesh: &BodyMesh, dir: Vector3<f64>) -> f64 {
    let mut solver = BodySolver::new(mesh.clone(), InfluenceOptions::default()).unwrap();
    let (acc, dt) = (3.0, 1e-3);
    let flow = Flow {
        v_freestream_G: Vector3::zeros(),
        rho: RHO,
    };
    let mut f = 0.0;
    for k in 0..4 {
        let t = k as f64 * dt;
        let motion = RigidMotion {
            origin_g: dir * (0.5 * acc * t * t),
            v_origin_g: dir * (acc * t),
            ..RigidMotion::identity()
        };
        f = solver
            .step(t, &motion, &flow, &motion.origin_g, BodyExtra::default())
            .unwrap()
            .loads
            .force_G
            .dot(&dir);
    }
    -f / acc
}

#[test]
fn prolate_spheroid_added_mass_matches_lamb() {
    // Check of the closed form: the sphere limit is 1/2; a/b = 2 gives k1 = 0.2101, k2 = 0.7042 (Lamb's table).
    let (k1s, k2s) = lamb_k(1.0, 0.999_999);
    assert!((k1s - 0.5).abs() < 1e-4 && (k2s - 0.5).abs() < 1e-4);
    // The axial coefficient is set by the panels around (polygonal sections): a/b = 2 gives −4.1 % at 16 × 16,
    // −4.0 % at 24 × 16 and −1.8 % at 32 × 24; the tested meshes are the 32 × 24 ones.
    for (a, b, na, nr) in [(0.02, 0.01, 16, 16), (0.02, 0.01, 32, 24), (0.03, 0.005, 32, 24)] {
        let (k1, k2) = lamb_k(a, b);
        let mesh = BodyMesh::prolate_spheroid(a, b, na, nr).unwrap();
        let rho_v = RHO * 4.0 / 3.0 * PI * a * b * b;
        let m1 = added_mass(&mesh, Vector3::x()) / rho_v;
        let m2 = added_mass(&mesh, Vector3::y()) / rho_v;
        let (e1, e2) = (m1 / k1 - 1.0, m2 / k2 - 1.0);
        println!(
            "spheroid a/b = {:.0} ({na} x {nr}): k1 {m1:.4} vs Lamb {k1:.4} ({e1:+.4}); k2 {m2:.4} vs {k2:.4} ({e2:+.4})",
            a / b
        );
        if nr == 24 {
            assert!(e1.abs() < 0.05 && e2.abs() < 0.05, "added mass errors {e1}, {e2}");
        }
    }
}

#[test]
fn hawkmoth_body_in_a_symmetric_stream_has_no_lateral_loads() {
    // 45 mm long, 10 mm wide body at 30° nose-up incidence in a 3 m/s stream along −x_G (flying along +x_G).
    // The x–z plane is a symmetry plane: side force, rolling and yawing moments vanish to round-off; lift and
    // pitching moment are those of a body in potential flow (no lift on a closed body in steady potential flow:
    // the force vanishes; the moment is the Munk moment).
    let mesh = BodyMesh::hawkmoth_body(0.045, 0.010, 16, 16).unwrap();
    let mut solver = BodySolver::new(mesh, InfluenceOptions::default()).unwrap();
    let pitch = 30f64.to_radians();
    // Nose-up is a negative rotation about y (y to the left with x forward and z up).
    let rot = Matrix3::new(
        pitch.cos(),
        0.0,
        -pitch.sin(),
        0.0,
        1.0,
        0.0,
        pitch.sin(),
        0.0,
        pitch.cos(),
    );
    let motion = RigidMotion {
        r_g_local: rot,
        ..RigidMotion::identity()
    };
    let u = 3.0;
    let flow = Flow {
        v_freestream_G: Vector3::new(-u, 0.0, 0.0),
        rho: RHO,
    };
    let r = solver
        .step(0.0, &motion, &flow, &Vector3::zeros(), BodyExtra::default())
        .unwrap();
    let q = 0.5 * RHO * u * u;
    let s = PI * 0.005f64.powi(2);
    let (f, m) = (r.loads.force_G / (q * s), r.loads.moment_G / (q * s * 0.045));
    println!("hawkmoth body at 30 deg: C_F = {f:?}, C_M = {m:?} (ref. area pi r^2, length 45 mm)");
    assert!(
        f.y.abs() < 1e-10 && m.x.abs() < 1e-10 && m.z.abs() < 1e-10,
        "lateral loads {f:?} {m:?}"
    );
    assert!(f.norm() < 0.05, "steady potential flow force {f:?}");
    // Munk moment on a slender body at incidence is nose-up-destabilising: M_y < 0 (nose-up about −y).
    assert!(m.y < 0.0, "Munk moment sign {m:?}");
}
