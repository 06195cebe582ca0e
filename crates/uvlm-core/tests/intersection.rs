//! Lifting surfaces that pass through each other are refused with an error naming the surfaces, the step and the
//! penetration depth (`uvlm_core::intersection`); surfaces apart, or touching along an edge, are not.
mod common;
use common::*;
use uvlm_core::geometry::{rot_x, rot_y, rot_z, RigidMotion, Vec3};
use uvlm_core::intersection::{find_intersection, IntersectionCheck, PosedLattice, DEPTH_SAMPLE};
use uvlm_core::lattice::{Planform, Spacing, SurfaceMesh};
use uvlm_core::loads::StepLoads;
use uvlm_core::solver::{SolverOptions, UvlmSolver};
use uvlm_core::{ErrorKind, UvlmError};

/// Unit plate: x_w from 0.25 (leading edge) to −0.75 (trailing edge), y_w from 0 to 1, z_w = 0.
fn plate(n_chord: usize, n_span: usize) -> SurfaceMesh {
    Planform::rectangular(1.0, 1.0)
        .unwrap()
        .mesh(n_chord, n_span, Spacing::Uniform, Spacing::Uniform)
        .unwrap()
}

/// The plate rolled by `angle` about x_G, its root edge (y_w = 0) at y_G = 0.3 and z_G = `z_root`.
fn rolled(angle: f64, z_root: f64) -> RigidMotion {
    RigidMotion::translating(Vec3::new(0.0, 0.3, z_root), rot_x(angle), Vec3::zeros())
}

fn posed(mesh: &SurfaceMesh, m: &RigidMotion) -> Vec<Vec3> {
    mesh.nodes_local.iter().map(|p| m.point_to_g(p)).collect()
}

fn options() -> SolverOptions {
    SolverOptions {
        intersection_check: IntersectionCheck::Error,
        ..prescribed_options(1.0)
    }
}

/// Plate A level at z = 0, plate B rolled 30° with its root edge at `z_root`: B crosses z = 0 at its local
/// y_w = −z_root / sin 30°, which is y_G = 0.3 − z_root cos 30° / sin 30° on A. Their common line then runs over the
/// whole chord of both; its points lie min(1 − y_G, y_G) from A's root and tip and y_w, 1 − y_w from B's, and the
/// middle of the line is 0.5 from both leading and trailing edges. So the depth is the smallest of these.
fn crossing_depth(z_root: f64) -> f64 {
    let s = 30f64.to_radians();
    let yw = -z_root / s.sin();
    let yg = 0.3 + yw * s.cos();
    [yg, 1.0 - yg, yw, 1.0 - yw, 0.5]
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn plates_crossing_at_a_known_angle_are_refused_at_the_step_they_cross_with_the_depth() {
    let a = plate(3, 4);
    // 5 spanwise panels put B's node row y_w = 0.4 exactly on A's plane at the crossing step (the grid-aligned
    // case), 3 keep the crossing between nodes.
    for n_span_b in [5, 3] {
        let b = plate(3, n_span_b);
        let mut s = UvlmSolver::new(vec![a.clone(), b.clone()], options()).unwrap();
        let pts = [Vec3::zeros(); 2];
        let dt = 0.05;
        // B comes down 0.2 m a step: above A at steps 0 and 1, resting its root edge on A at step 2 (a contact,
        // not an intersection), through A at step 3.
        let mut err = None;
        for n in 0..5 {
            let z_root = 0.4 - 0.2 * n as f64;
            match s.step(&[RigidMotion::identity(), rolled(30f64.to_radians(), z_root)], dt, &pts) {
                Ok(_) => assert!(n < 3, "step {n} must be refused"),
                Err(e) => {
                    err = Some((n, e));
                    break;
                }
            }
        }
        let (n, e) = err.expect("the plates cross at step 3");
        assert_eq!(n, 3);
        assert_eq!(e.kind(), ErrorKind::Geometry);
        let UvlmError::Intersection(ref hit) = e else {
            panic!("an intersection error, got {e}");
        };
        assert_eq!(hit.step, 3);
        assert!(!hit.coplanar);
        assert_eq!((hit.first.as_str(), hit.second.as_str()), ("surface 0", "surface 1"));
        let depth_m = hit.depth_m;
        // z_root = −0.2: B crosses at y_w = 0.4, y_G = 0.6464; A's tip is the nearer edge, 0.7 − 0.4 cos 30°.
        let expected = 0.7 - 0.4 * 30f64.to_radians().cos();
        assert!((crossing_depth(-0.2) - expected).abs() < 1e-15);
        assert!((depth_m - expected).abs() < 1e-9, "depth {depth_m} against {expected}");
        let msg = e.to_string();
        for part in [
            "surface 0",
            "surface 1",
            "at step 3",
            "353.590 mm",
            "pass through each other",
            "expected",
        ] {
            assert!(msg.contains(part), "{part:?} not in {msg}");
        }
        // The solver refused the step before changing its state: the step count is still 3.
        assert_eq!(s.step_count(), 3);
    }
}

#[test]
fn the_depth_of_a_shallow_crossing_and_plates_a_known_gap_apart() {
    let (a, b) = (plate(3, 4), plate(4, 6));
    let la_nodes = posed(&a, &RigidMotion::identity());
    let la = PosedLattice::new(&la_nodes, 3, 4).unwrap();
    // B's root edge 1 mm above A, on A, and 1 mm below A: apart, touching, through by 2 mm (B's root edge is the
    // nearer edge: 1 mm / sin 30°).
    for (z_root, expected) in [
        (1e-3, None),
        (0.0, None),
        (-1e-3, Some(2e-3)),
        (-0.25, Some(crossing_depth(-0.25))),
    ] {
        let nodes = posed(&b, &rolled(30f64.to_radians(), z_root));
        let lb = PosedLattice::new(&nodes, 4, 6).unwrap();
        let hit = find_intersection(&la, &lb);
        let back = find_intersection(&lb, &la);
        match expected {
            None => assert_eq!((hit, back), (None, None), "z_root {z_root}"),
            Some(d) => {
                let (hit, back) = (hit.expect("crossing"), back.expect("crossing"));
                assert!(
                    (hit.depth_m - d).abs() < 1e-9,
                    "z_root {z_root}: {} against {d}",
                    hit.depth_m
                );
                assert!(
                    (back.depth_m - d).abs() < 1e-9,
                    "the depth does not depend on the order"
                );
                assert!((hit.point.z).abs() < 1e-12, "the deepest point lies on A");
            }
        }
    }
    // Parallel plates 1 mm apart overlap in every box but not in space; 1e-12 m apart they still do not touch
    // (the tolerance is 1e-9 of the pair's size, 1.7e-9 m here).
    for gap in [1e-3, 1e-12] {
        let nodes = posed(
            &a,
            &RigidMotion::translating(Vec3::new(0.1, 0.2, gap), rot_z(0.3), Vec3::zeros()),
        );
        let lb = PosedLattice::new(&nodes, 3, 4).unwrap();
        let lying = find_intersection(&la, &lb);
        if gap > 1e-9 {
            assert_eq!(lying, None);
        } else {
            // Closer than the tolerance: the plates lie on each other.
            assert!(lying.is_some_and(|h| h.coplanar), "{lying:?}");
        }
    }
}

/// Left wing 0.05 m to 1.05 m from its root, chord 0.3 (leading edge at x_w = 0.075, trailing edge at −0.225),
/// pitched by `alpha` about its span axis and swept aft by `psi` about z_G; the right wing is its mirror image.
fn swept_pair(psi: f64, alpha: f64) -> [RigidMotion; 2] {
    let left = RigidMotion::translating(Vec3::zeros(), rot_z(psi) * rot_y(alpha), Vec3::zeros());
    [left, mirrored(&left)]
}

fn half_wing() -> SurfaceMesh {
    Planform::from_chord(vec![0.05, 1.05], &[0.3, 0.3], 0.25)
        .unwrap()
        .mesh(3, 6, Spacing::Uniform, Spacing::Uniform)
        .unwrap()
}

#[test]
fn a_mirror_pair_swept_across_its_plane_of_symmetry_is_refused_also_on_the_symmetric_shortcut() {
    let mesh = half_wing();
    let mut s = UvlmSolver::new(vec![mesh.clone(), mesh.mirrored()], options()).unwrap();
    s.set_surface_names(vec!["left wing".into(), "right wing".into()])
        .unwrap();
    let alpha = 20f64.to_radians();
    let pts = [Vec3::zeros(); 2];
    let mut loads: Vec<StepLoads> = Vec::new();
    // Sweep 0, 10, 20 deg: the root trailing-edge corner crosses y_G = 0 from a sweep of 13.3 deg.
    let mut refused = None;
    for n in 0..3 {
        match s.step(&swept_pair((10.0 * n as f64).to_radians(), alpha), 0.05, &pts) {
            Ok(l) => loads.push(l),
            Err(e) => {
                refused = Some(e);
                break;
            }
        }
    }
    // Steps 0 and 1 took the symmetric shortcut: the right wing's loads are the exact mirror image of the left's.
    assert_eq!(loads.len(), 2);
    for l in &loads {
        let (fl, fr) = (l.surfaces[0].force_g, l.surfaces[1].force_g);
        assert!(
            fl.z != 0.0 && fl.x == fr.x && fl.y == -fr.y && fl.z == fr.z,
            "{fl} {fr}"
        );
    }
    let e = refused.expect("step 2 is refused");
    let UvlmError::Intersection(ref hit) = e else {
        panic!("an intersection error, got {e}");
    };
    assert_eq!(
        (hit.step, hit.first.as_str(), hit.second.as_str()),
        (2, "left wing (surface 0)", "right wing (surface 1)")
    );
    let (depth_m, point_g) = (hit.depth_m, hit.point_g);
    // The plane y_G = 0 cuts the left wing along y_w = −k x_w, k = cos α tan ψ, cutting off its root trailing-edge
    // corner; the right wing is cut along the same line. The depth is where the line is as far from the root edge
    // (y_w − 0.05) as from the trailing edge (x_w + 0.225): (0.225 k − 0.05) / (1 + k) = 20.1 mm at ψ = 20°.
    let k = alpha.cos() * 20f64.to_radians().tan();
    let expected = (0.225 * k - 0.05) / (1.0 + k);
    let size = 2.2; // the pair's box diagonal is below this
    assert!(
        depth_m <= expected + 1e-9 && depth_m > expected - DEPTH_SAMPLE * size,
        "depth {depth_m} against {expected}"
    );
    assert!(
        point_g[1].abs() < 1e-9,
        "the deepest point lies in the plane of symmetry: {point_g:?}"
    );
    assert!(e
        .to_string()
        .contains("left wing (surface 0) and right wing (surface 1) pass through each other"));
}

#[test]
fn a_mirror_pair_hinged_on_a_common_root_chord_only_touches() {
    // The wings' root chords coincide on y_G = 0 (wings from y_w = 0), at every pitch and dihedral. (Pitch applied
    // after the dihedral, about y_G: a dihedral roll about x_G applied after a pitch would tilt the root chord out of
    // y_G = 0 and one end of it across, a real intersection.)
    let mesh = Planform::from_chord(vec![0.0, 1.0], &[0.3, 0.3], 0.25)
        .unwrap()
        .mesh(3, 6, Spacing::Uniform, Spacing::Cosine)
        .unwrap();
    let mut s = UvlmSolver::new(vec![mesh.clone(), mesh.mirrored()], options()).unwrap();
    let pts = [Vec3::zeros(); 2];
    for n in 0..6 {
        let left = RigidMotion::translating(
            Vec3::zeros(),
            rot_y(0.15 * n as f64) * rot_x(0.1 * n as f64 - 0.2),
            Vec3::zeros(),
        );
        s.step(&[left, mirrored(&left)], 0.05, &pts)
            .expect("touching is not intersecting");
    }
    // Level and coplanar, sharing the root edge: still a contact.
    let nodes_l = posed(&mesh, &RigidMotion::identity());
    let m = mirrored(&RigidMotion::identity());
    let nodes_r = posed(&mesh.mirrored(), &m);
    let (l, r) = (
        PosedLattice::new(&nodes_l, 3, 6).unwrap(),
        PosedLattice::new(&nodes_r, 3, 6).unwrap(),
    );
    assert_eq!(find_intersection(&l, &r), None);
}

#[test]
fn the_check_leaves_results_unchanged_and_can_be_switched_off() {
    let mesh = half_wing();
    let run = |check: IntersectionCheck, psi_max: f64| {
        let opts = SolverOptions {
            intersection_check: check,
            ..options()
        };
        let mut s = UvlmSolver::new(vec![mesh.clone(), mesh.mirrored()], opts).unwrap();
        (0..4)
            .map(|n| s.step(&swept_pair(psi_max * n as f64 / 3.0, 0.3), 0.05, &[Vec3::zeros(); 2]))
            .collect::<Vec<_>>()
    };
    // Apart (sweep up to 10 deg): bitwise the same loads with and without the check.
    let on = run(IntersectionCheck::Error, 10f64.to_radians());
    let off = run(IntersectionCheck::Off, 10f64.to_radians());
    assert!(on.iter().all(|r| r.is_ok()));
    assert_eq!(
        on.into_iter().map(|r| r.unwrap()).collect::<Vec<_>>(),
        off.into_iter().map(|r| r.unwrap()).collect::<Vec<_>>()
    );
    // Crossing (sweep to 40 deg): refused with the check, solved (whatever the loads) without it.
    assert!(run(IntersectionCheck::Error, 40f64.to_radians())
        .iter()
        .any(|r| r.is_err()));
    assert!(run(IntersectionCheck::Off, 40f64.to_radians())
        .iter()
        .all(|r| r.is_ok()));
}

#[test]
fn surface_names_are_checked() {
    let mesh = half_wing();
    let mut s = UvlmSolver::new(vec![mesh.clone(), mesh.mirrored()], options()).unwrap();
    assert!(matches!(
        s.set_surface_names(vec!["left wing".into()]),
        Err(UvlmError::InvalidInput { .. })
    ));
    assert!(matches!(
        s.set_surface_names(vec!["left wing".into(), " ".into()]),
        Err(UvlmError::InvalidInput { .. })
    ));
}
