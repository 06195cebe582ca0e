//! Shared helpers of the integration tests: wings, motions and a steady solve.
#![allow(dead_code)]

use uvlm_core::geometry::{rot_y, RigidMotion, Vec3};
use uvlm_core::lattice::{Planform, Spacing, SurfaceMesh};
use uvlm_core::solver::{SolverOptions, UvlmSolver};
use uvlm_core::wake::WakeModel;

/// Full elliptic wing of aspect ratio `ar`, span 2 (y from −1 to 1), straight quarter-chord line.
pub fn elliptic_wing(ar: f64, n_chord: usize, n_span: usize) -> SurfaceMesh {
    let s = 1.0;
    let c0 = 8.0 * s / (std::f64::consts::PI * ar);
    let n = 2001;
    let y: Vec<f64> = (0..n)
        .map(|k| -s * (std::f64::consts::PI * k as f64 / (n - 1) as f64).cos())
        .collect();
    let c: Vec<f64> = y.iter().map(|y| c0 * (1.0 - (y / s).powi(2)).max(0.0).sqrt()).collect();
    Planform::from_chord(y, &c, 0.25)
        .unwrap()
        .mesh(n_chord, n_span, Spacing::Uniform, Spacing::Cosine)
        .unwrap()
}

/// Rectangular plate of span `span` (y from −span/2 to span/2) and chord `chord`.
pub fn rect_plate(span: f64, chord: f64, n_chord: usize, n_span: usize, span_spacing: Spacing) -> SurfaceMesh {
    Planform::from_chord(vec![-0.5 * span, 0.5 * span], &[chord, chord], 0.25)
        .unwrap()
        .mesh(n_chord, n_span, Spacing::Uniform, span_spacing)
        .unwrap()
}

/// Pose of a wing pitched nose-up by `alpha` (rad) about its local origin.
pub fn pitched(alpha: f64) -> RigidMotion {
    RigidMotion {
        r_g_local: rot_y(-alpha),
        ..RigidMotion::identity()
    }
}

/// Steady solve by two steps, the second with a very long step, so that the attached wake ring is a horseshoe
/// `wake_length` long: returns the solver after the second step and its loads.
pub fn steady(mesh: SurfaceMesh, alpha: f64, u: f64, wake_length: f64) -> (UvlmSolver, uvlm_core::loads::StepLoads) {
    let opts = SolverOptions {
        freestream_g: Vec3::new(-u, 0.0, 0.0),
        wake: WakeModel::Prescribed,
        wake_max_rows: None,
        core_radius_m: 1e-4,
        ..SolverOptions::default()
    };
    let mut s = UvlmSolver::new(vec![mesh], opts).unwrap();
    let m = [pitched(alpha)];
    let p = [Vec3::zeros()];
    let dt = 2.0 * wake_length / u;
    s.step(&m, dt, &p).unwrap();
    let l = s.step(&m, dt, &p).unwrap();
    (s, l)
}
