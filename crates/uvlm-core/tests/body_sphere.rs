//! Sphere validation of the Morino body solver: steady surface pressure against potential-flow theory with mesh
//! refinement, d'Alembert's zero force, added mass of an accelerating sphere via unsteady Bernoulli, and
//! bit-identical results for 1 and 2 threads.

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;
use uvlm_core::body::{assemble_body_system, BodyExtra, BodySolver, Flow, InfluenceOptions, RigidMotion};
use uvlm_core::body_mesh::BodyMesh;

const RHO: f64 = 1.225;

/// RMS of (C_p − (1 − 9/4 sin²θ)) over the panels, max |force| / (q π R²), and max C_p error, for a sphere of
/// radius 1 in a uniform stream along `dir` (θ measured from `dir` at each collocation point).
fn steady_sphere(n_along: usize, n_around: usize, dir: Vector3<f64>) -> (f64, f64, f64) {
    let mesh = BodyMesh::sphere(1.0, n_along, n_around).unwrap();
    let mut solver = BodySolver::new(mesh, InfluenceOptions::default()).unwrap();
    let u = 3.0;
    let dir = dir.normalize();
    let flow = Flow {
        v_freestream_G: dir * u,
        rho: RHO,
    };
    let r = solver
        .step(
            0.0,
            &RigidMotion::identity(),
            &flow,
            &Vector3::zeros(),
            BodyExtra::default(),
        )
        .unwrap();
    let q = 0.5 * RHO * u * u;
    let mut se = 0.0;
    let mut emax = 0.0f64;
    for (c, p) in r.centroids_G.iter().zip(&r.loads.p_gauge) {
        let sin2 = 1.0 - (c.dot(&dir) / c.norm()).powi(2);
        let e = p / q - (1.0 - 2.25 * sin2);
        se += e * e;
        emax = emax.max(e.abs());
    }
    let rms = (se / r.mu.len() as f64).sqrt();
    let force = r.loads.force_G.norm() / (q * PI);
    (rms, force, emax)
}

#[test]
fn sphere_in_uniform_flow_pressure_converges_and_force_vanishes() {
    let meshes = [(8, 16), (12, 24), (16, 32), (24, 48)];
    let mut prev: Option<(f64, f64)> = None;
    for (na, nr) in meshes {
        let (rms, force, emax) = steady_sphere(na, nr, Vector3::x());
        let h = PI / na as f64;
        print!("sphere {na:2} x {nr:2}: C_p RMS error {rms:.4} (max {emax:.4}), |F|/(q pi R^2) {force:.1e}");
        if let Some((h0, e0)) = prev {
            print!(", observed order {:.2}", (e0 / rms).ln() / (h0 / h).ln());
            assert!(rms < e0, "error must fall with refinement: {e0} -> {rms}");
        }
        println!();
        // Symmetric mesh and flow: any force is discretisation asymmetry and round-off.
        assert!(force < 1e-3, "d'Alembert: force coefficient {force}");
        prev = Some((h, rms));
    }
    // Measured: 0.0497, 0.0211, 0.0114, ... (second order in the panel size).
    let (rms, _, _) = steady_sphere(16, 32, Vector3::x());
    assert!(rms < 0.02, "C_p RMS error {rms} at 16 x 32 must be below 2 % of q");
    // Oblique stream: the stagnation points leave the poles, so the triangle bands and their one-sided gradient
    // stencils are exercised. (The force still cancels exactly: the mesh is point-symmetric about the centre; the
    // hawkmoth test in body_spheroid.rs is the force residual without symmetry.)
    let mut prev = f64::INFINITY;
    for (na, nr) in [(8, 16), (16, 32), (24, 48)] {
        let (rms, force, _) = steady_sphere(na, nr, Vector3::new(1.0, 0.4, 0.3));
        println!("sphere {na:2} x {nr:2}, oblique stream: C_p RMS error {rms:.4}, |F|/(q pi R^2) {force:.1e}");
        assert!(
            force < 1e-3 && rms < prev,
            "oblique: force {force}, rms {prev} -> {rms}"
        );
        prev = rms;
    }
    assert!(prev < 0.02, "oblique C_p RMS error {prev} at 24 x 48");
}

/// Added mass from a uniform acceleration from rest: v(t) = a t along `dir`; the force at the fourth step.
fn accelerated_added_mass(mesh: BodyMesh, dir: Vector3<f64>, rotation: Matrix3<f64>) -> f64 {
    let mut solver = BodySolver::new(mesh, InfluenceOptions::default()).unwrap();
    let a = 2.0;
    let dt = 1e-3;
    let flow = Flow {
        v_freestream_G: Vector3::zeros(),
        rho: RHO,
    };
    let mut f = 0.0;
    for k in 0..4 {
        let t = k as f64 * dt;
        let motion = RigidMotion {
            origin_g: dir * (0.5 * a * t * t),
            r_g_local: rotation,
            v_origin_g: dir * (a * t),
            omega_g: Vector3::zeros(),
        };
        let r = solver
            .step(t, &motion, &flow, &motion.origin_g, BodyExtra::default())
            .unwrap();
        f = r.loads.force_G.dot(&dir);
    }
    -f / a
}

#[test]
fn accelerating_sphere_added_mass_is_half_the_displaced_mass() {
    let radius: f64 = 0.01;
    let exact = 0.5 * RHO * 4.0 / 3.0 * PI * radius.powi(3);
    for (na, nr) in [(8, 16), (12, 24)] {
        let m = accelerated_added_mass(
            BodyMesh::sphere(radius, na, nr).unwrap(),
            Vector3::x(),
            Matrix3::identity(),
        );
        let err = m / exact - 1.0;
        println!("sphere {na} x {nr}: added mass / (rho V / 2) - 1 = {err:+.4}");
        if na == 12 {
            assert!(err.abs() < 0.03, "added mass error {err}");
        }
    }
    // Sideways, with the body frame rotated: the same answer (sphere), exercising frames and rotation.
    let (c, s) = (0.6f64, 0.8f64);
    let rot = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    let dir = Vector3::new(0.3, -0.5, 0.8).normalize();
    let m = accelerated_added_mass(BodyMesh::sphere(radius, 12, 24).unwrap(), dir, rot);
    assert!((m / exact - 1.0).abs() < 0.03, "rotated, oblique: {}", m / exact - 1.0);
}

#[test]
fn uniformly_moving_sphere_in_still_air_equals_the_sphere_in_a_stream() {
    // Galilean invariance: body moving at −U in still air vs. body at rest in a stream +U (pressures equal once
    // the start-up transient is past: the second step has dμ/dt = 0 for constant velocity).
    let mesh = BodyMesh::sphere(1.0, 8, 16).unwrap();
    let mut s1 = BodySolver::new(mesh.clone(), InfluenceOptions::default()).unwrap();
    let mut s2 = BodySolver::new(mesh, InfluenceOptions::default()).unwrap();
    let u = Vector3::new(2.0, 0.5, -0.3);
    let still = Flow {
        v_freestream_G: Vector3::zeros(),
        rho: RHO,
    };
    let stream = Flow {
        v_freestream_G: u,
        rho: RHO,
    };
    let mut p1 = Vec::new();
    let mut p2 = Vec::new();
    for k in 0..2 {
        let t = k as f64 * 0.01;
        let moving = RigidMotion {
            origin_g: -u * t,
            v_origin_g: -u,
            ..RigidMotion::identity()
        };
        p1 = s1
            .step(t, &moving, &still, &moving.origin_g, BodyExtra::default())
            .unwrap()
            .loads
            .p_gauge;
        p2 = s2
            .step(
                t,
                &RigidMotion::identity(),
                &stream,
                &Vector3::zeros(),
                BodyExtra::default(),
            )
            .unwrap()
            .loads
            .p_gauge;
    }
    let q = 0.5 * RHO * u.norm_squared();
    for (a, b) in p1.iter().zip(&p2) {
        assert!((a - b).abs() < 1e-9 * q, "{a} vs {b}");
    }
}

#[test]
fn assembly_is_bit_identical_for_one_and_two_threads() {
    let mesh = BodyMesh::hawkmoth_body(0.045, 0.010, 12, 12).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let sys = assemble_body_system(mesh.panels_b(), &InfluenceOptions::default()).unwrap();
            let mut solver = BodySolver::new(mesh.clone(), InfluenceOptions::default()).unwrap();
            let flow = Flow {
                v_freestream_G: Vector3::new(3.0, 0.0, -0.5),
                rho: RHO,
            };
            let motion = RigidMotion {
                omega_g: Vector3::new(0.0, 5.0, 1.0),
                ..RigidMotion::identity()
            };
            let r = solver
                .step(0.0, &motion, &flow, &Vector3::zeros(), BodyExtra::default())
                .unwrap();
            (sys, r)
        })
    };
    let (sys1, r1) = run(1);
    let (sys2, r2) = run(2);
    assert!(sys1
        .doublet
        .iter()
        .zip(&sys2.doublet)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(sys1
        .source
        .iter()
        .zip(&sys2.source)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(r1, r2);
}

#[test]
fn bad_step_inputs_are_errors() {
    let mesh = BodyMesh::sphere(1.0, 6, 8).unwrap();
    let mut solver = BodySolver::new(mesh, InfluenceOptions::default()).unwrap();
    let flow = Flow {
        v_freestream_G: Vector3::new(1.0, 0.0, 0.0),
        rho: RHO,
    };
    let z = Vector3::zeros();
    let mut bad = RigidMotion::identity();
    bad.r_g_local[(0, 0)] = -1.0; // a reflection
    assert!(solver.step(0.0, &bad, &flow, &z, BodyExtra::default()).is_err());
    let bad_flow = Flow { rho: 0.0, ..flow };
    assert!(solver
        .step(0.0, &RigidMotion::identity(), &bad_flow, &z, BodyExtra::default())
        .is_err());
    let short = [0.0; 3];
    let extra = BodyExtra {
        phi_G: Some(&short),
        v_G: None,
    };
    assert!(solver.step(0.0, &RigidMotion::identity(), &flow, &z, extra).is_err());
    solver
        .step(1.0, &RigidMotion::identity(), &flow, &z, BodyExtra::default())
        .unwrap();
    assert!(
        solver
            .step(1.0, &RigidMotion::identity(), &flow, &z, BodyExtra::default())
            .is_err(),
        "time must increase"
    );
}

#[test]
fn extra_potential_of_a_uniform_stream_reproduces_the_stream_solution() {
    // The coupling path: a known perturbation potential φ_extra = U·x at the collocation points (what a distant
    // wing would supply) around a sphere at rest in still air must give the total surface potential of the sphere
    // in a stream, φ = (3/2) U·x on the surface, and surface speeds (3/2) U sinθ, i.e. C_p + 1 of the stream case
    // (the reference pressure is now taken where the external flow already moves at U).
    let mesh = BodyMesh::sphere(1.0, 16, 32).unwrap();
    let mut solver = BodySolver::new(mesh, InfluenceOptions::default()).unwrap();
    let u = Vector3::new(2.0, 0.0, 0.0);
    let still = Flow {
        v_freestream_G: Vector3::zeros(),
        rho: RHO,
    };
    let centroids: Vec<Vector3<f64>> = solver.mesh().panels_b().iter().map(|p| p.centroid()).collect();
    let phi_extra: Vec<f64> = centroids.iter().map(|c| u.dot(c)).collect();
    let extra = BodyExtra {
        phi_G: Some(&phi_extra),
        v_G: None,
    };
    let r = solver
        .step(0.0, &RigidMotion::identity(), &still, &Vector3::zeros(), extra)
        .unwrap();
    let q = 0.5 * RHO * u.norm_squared();
    let (mut e_phi, mut e_cp) = (0.0f64, 0.0f64);
    for (i, c) in r.centroids_G.iter().enumerate() {
        let radial = c.norm();
        e_phi = e_phi.max((r.mu[i] - 1.5 * u.dot(c) / radial).abs() / u.norm());
        let sin2 = 1.0 - (c.x / radial).powi(2);
        e_cp = e_cp.max((r.loads.p_gauge[i] / q + 2.25 * sin2).abs());
    }
    println!("extra-potential stream: max |mu - 1.5 U x| / (U R) = {e_phi:.4}, max C_p error {e_cp:.4}");
    assert!(e_phi < 0.01 && e_cp < 0.05, "{e_phi} {e_cp}");
    // An extra surface velocity is added to the perturbation velocity as given.
    let v_extra = vec![Vector3::new(0.0, 0.0, 0.1); centroids.len()];
    let extra = BodyExtra {
        phi_G: Some(&phi_extra),
        v_G: Some(&v_extra),
    };
    let r2 = solver
        .step(1.0, &RigidMotion::identity(), &still, &Vector3::zeros(), extra)
        .unwrap();
    let d = r2.loads.v_perturbation_G[7] - r.loads.v_perturbation_G[7];
    assert!((d - v_extra[7]).norm() < 1e-12, "{d:?}");
}
